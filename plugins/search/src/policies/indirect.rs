//! `indirect`: Garvey's indirect search. Each action's gain is the probability of finding
//! the target by doing it (from the target belief, which the rooms' scene beliefs and the
//! learned priors drive, and the detection model); its cost is travel plus dwell time.
//! It picks the first action of the short sequence (up to `horizon` actions) with the best
//! gain per second, is asked again whenever it travels, and switches only for a clearly
//! better action.

use crate::planner::{PlannerConfig, cost_s};
use garvey_core::ecs::Candidate;
use garvey_core::{ActionOffer, PolicyView, SearchPolicy};
use glam::Vec2;

/// Gain per second over a short horizon, with scene priors.
#[derive(Debug, Clone, Copy)]
pub struct IndirectPolicy {
    /// Horizon, beam, gain floor, per-room and per-surface limits, and the costs.
    config: PlannerConfig,
}

impl IndirectPolicy {
    /// Its name in mission files.
    pub const NAME: &'static str = "indirect";

    /// A policy with these planning settings.
    pub fn new(config: PlannerConfig) -> Self {
        Self { config }
    }
}

impl SearchPolicy for IndirectPolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn offer(&self) -> ActionOffer {
        ActionOffer {
            looks_per_room: self.config.max_looks_per_room,
            inspections_per_surface: self.config.max_inspections,
            expected_gains: true,
            min_gain: self.config.min_gain,
            reconsider_while_travelling: true,
            look_here_again: true,
            explore_unseen_floor: false,
        }
    }

    fn choose(&mut self, view: &PolicyView) -> Option<usize> {
        (!view.candidates.is_empty()).then(|| best_sequence_start(view.candidates, &self.config))
    }

    /// Of the best sequence (up to `horizon` actions) that starts with it, the measure it
    /// chooses by, not of the action alone: a surface whose room's probability was just
    /// split with two newly found neighbours is still worth the three inspections together.
    fn value_of_starting_with(&self, view: &PolicyView, i: usize) -> f32 {
        let cands = view.candidates;
        rate_from(cands, &self.config, &beam_order(cands, &self.config), i)
    }
}

/// The first action of the sequence of up to `horizon` actions with the best total gain
/// per total second. Travel between later actions is estimated from straight-line
/// distance. Only the `beam` best single actions are expanded.
fn best_sequence_start(cands: &[Candidate], cfg: &PlannerConfig) -> usize {
    let order = beam_order(cands, cfg);
    let mut best = (f32::MIN, order[0]);
    for &first in &order {
        let v = rate_from(cands, cfg, &order, first);
        if v > best.0 + 1e-9 {
            best = (v, first);
        }
    }
    best.1
}

/// The `beam` best single actions by gain per second, best first.
fn beam_order(cands: &[Candidate], cfg: &PlannerConfig) -> Vec<usize> {
    let mut order: Vec<usize> = (0..cands.len()).collect();
    let rate = |i: usize| cands[i].gain / cost_s(&cands[i], cfg);
    order.sort_by(|&a, &b| rate(b).total_cmp(&rate(a)).then(a.cmp(&b)));
    order.truncate(cfg.beam.max(1));
    order
}

/// The best gain per second of sequences that start with `first`, continued from `order`.
fn rate_from(cands: &[Candidate], cfg: &PlannerConfig, order: &[usize], first: usize) -> f32 {
    let mut used = vec![first];
    extend(
        cands,
        cfg,
        order,
        &mut used,
        cands[first].gain,
        cost_s(&cands[first], cfg),
        cfg.horizon.clamp(1, 4),
    )
}

fn extend(
    cands: &[Candidate],
    cfg: &PlannerConfig,
    order: &[usize],
    used: &mut Vec<usize>,
    gain: f32,
    time: f32,
    horizon: usize,
) -> f32 {
    let mut best = gain / time;
    if used.len() >= horizon {
        return best;
    }
    let last = cands[*used.last().unwrap()].pose;
    for &next in order {
        if used.contains(&next) {
            continue;
        }
        let c = &cands[next];
        let hop = Vec2::new(last.x, last.y).distance(Vec2::new(c.pose.x, c.pose.y)) * 1.3;
        let t = hop / cfg.travel_mps + c.dwell_s + cfg.overhead_s;
        used.push(next);
        best = best.max(extend(
            cands,
            cfg,
            order,
            used,
            gain + c.gain,
            time + t,
            horizon,
        ));
        used.pop();
    }
    best
}
