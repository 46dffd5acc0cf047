//! The planners garvey ships, each a [`SearchPolicy`] in its own module. They share the
//! runner's candidates, navigation and perception, so comparing them measures the choice
//! alone.
//!
//! - [`indirect`]: Garvey's indirect search, gain per second over a short horizon.
//! - [`exhaustive`]: nearest first, every room and every discovered surface once.
//! - [`frontier`]: nearest first, the edges of the floor not yet in view and every
//!   discovered surface once, with no rooms.
//! - [`random`]: a random remaining room or surface.

pub mod exhaustive;
pub mod frontier;
pub mod indirect;
pub mod random;

pub use exhaustive::ExhaustivePolicy;
pub use frontier::FrontierPolicy;
pub use indirect::IndirectPolicy;
pub use random::RandomPolicy;

use crate::plugin::SearchConfig;
use garvey_core::PluginRegistry;
use garvey_core::SearchPolicy;

/// Registers `indirect`, `exhaustive`, `frontier` and `random` as search policies. Each reads what it
/// needs of the planner slot's settings (`horizon`, `planning`, `seed`).
pub fn register(registry: &mut PluginRegistry) {
    registry.register_policy(IndirectPolicy::NAME, |s| {
        let config = SearchConfig::from_settings(s)?;
        Ok(Box::new(IndirectPolicy::new(config.planning)) as Box<dyn SearchPolicy>)
    });
    registry.register_policy(ExhaustivePolicy::NAME, |_| Ok(Box::new(ExhaustivePolicy)));
    registry.register_policy(FrontierPolicy::NAME, |_| Ok(Box::new(FrontierPolicy)));
    registry.register_policy(RandomPolicy::NAME, |s| {
        let config = SearchConfig::from_settings(s)?;
        Ok(Box::new(RandomPolicy::new(config.seed)) as Box<dyn SearchPolicy>)
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{PlannerConfig, cost_s};
    use garvey_core::PolicyView;
    use garvey_core::ecs::{ActionKind, Candidate, ObjectId, RoomId, TargetBelief};
    use garvey_core::frames::Pose2;

    fn cand(room: u16, x: f32, gain: f32, travel_m: f32) -> Candidate {
        Candidate {
            kind: ActionKind::LookAround { room: RoomId(room) },
            pose: Pose2::new(x, 0.0, 0.0),
            gain,
            travel_m,
            dwell_s: 5.0,
        }
    }

    fn view<'a>(
        cands: &'a [Candidate],
        cfg: &PlannerConfig,
        belief: &'a TargetBelief,
    ) -> PolicyView<'a> {
        PolicyView {
            now_s: 0.0,
            robot: Pose2::new(0.0, 0.0, 0.0),
            candidates: cands,
            belief,
            travel_mps: cfg.travel_mps,
            overhead_s: cfg.overhead_s,
        }
    }

    fn choose(
        policy: &mut dyn SearchPolicy,
        cands: &[Candidate],
        cfg: &PlannerConfig,
    ) -> Option<usize> {
        let belief = TargetBelief::default();
        policy.choose(&view(cands, cfg, &belief))
    }

    fn value(policy: &dyn SearchPolicy, cands: &[Candidate], cfg: &PlannerConfig, i: usize) -> f32 {
        let belief = TargetBelief::default();
        policy.value_of_starting_with(&view(cands, cfg, &belief), i)
    }

    #[test]
    fn indirect_prefers_probability_per_second_and_exhaustive_the_nearest() {
        let cfg = PlannerConfig {
            horizon: 1,
            ..Default::default()
        };
        // Near but unlikely, far but very likely.
        let cands = [cand(0, 1.0, 0.05, 1.0), cand(1, 8.0, 0.8, 8.0)];
        assert_eq!(choose(&mut IndirectPolicy::new(cfg), &cands, &cfg), Some(1));
        assert_eq!(choose(&mut ExhaustivePolicy, &cands, &cfg), Some(0));
        assert_eq!(choose(&mut IndirectPolicy::new(cfg), &[], &cfg), None);
        let r = choose(&mut RandomPolicy::new(1), &cands, &cfg).unwrap();
        assert!(r < 2);
    }

    #[test]
    fn frontier_knows_no_rooms_and_takes_the_nearest_unseen_floor_or_surface() {
        let offer = FrontierPolicy.offer();
        assert_eq!(offer.looks_per_room, 0);
        assert!(offer.explore_unseen_floor && !offer.expected_gains);
        let cfg = PlannerConfig::default();
        let explore = |x: i32, travel_m: f32| Candidate {
            kind: ActionKind::Explore {
                frontier_cm: [x, 0],
            },
            ..cand(0, x as f32 / 100.0, 0.0, travel_m)
        };
        let surface = Candidate {
            kind: ActionKind::Inspect {
                surface: ObjectId(3),
                room: RoomId(0),
            },
            ..cand(0, 2.0, 1.0, 2.0)
        };
        let cands = [explore(400, 4.0), surface, explore(150, 1.5)];
        assert_eq!(choose(&mut FrontierPolicy, &cands, &cfg), Some(2));
        assert_eq!(choose(&mut FrontierPolicy, &cands[..2], &cfg), Some(1));
    }

    #[test]
    fn a_look_around_from_here_costs_no_travel_and_is_nearest_for_the_baselines() {
        let cfg = PlannerConfig::default();
        let vantage = cand(0, 3.0, 1.0, 3.0);
        let here = Candidate {
            kind: ActionKind::LookHere { room: RoomId(0) },
            travel_m: 0.0,
            ..cand(0, 0.0, 1.0, 0.0)
        };
        let cands = [vantage, here];
        assert_eq!(choose(&mut ExhaustivePolicy, &cands, &cfg), Some(1));
        // Same gain, no travel: indirect looks from here first too.
        assert_eq!(choose(&mut IndirectPolicy::new(cfg), &cands, &cfg), Some(1));
        assert!(cost_s(&here, &cfg) < cost_s(&vantage, &cfg));
    }

    #[test]
    fn horizon_prefers_a_pair_of_nearby_rooms_over_the_best_single_one() {
        // A alone has the best gain per second; B and C together, close to each other,
        // beat it, so a horizon of 2 starts with B.
        let a = Candidate {
            pose: Pose2::new(-2.0, 0.0, 0.0),
            ..cand(0, -2.0, 0.25, 2.0)
        };
        let b = cand(1, 3.0, 0.26, 3.0);
        let c = cand(2, 4.0, 0.28, 4.0);
        let cands = [a, b, c];
        let greedy = PlannerConfig {
            horizon: 1,
            ..Default::default()
        };
        assert_eq!(
            choose(&mut IndirectPolicy::new(greedy), &cands, &greedy),
            Some(0)
        );
        let h2 = PlannerConfig {
            horizon: 2,
            ..Default::default()
        };
        assert_eq!(choose(&mut IndirectPolicy::new(h2), &cands, &h2), Some(1));
    }
    #[test]
    fn an_action_is_worth_the_best_sequence_it_starts_for_indirect_and_itself_for_the_baselines() {
        // Three counters close together, the room's probability split between them, and
        // a far room: one counter alone is worth less per second than the far room, the
        // counter with its neighbours more.
        let counter = |id: u32, x: f32| Candidate {
            kind: ActionKind::Inspect {
                surface: ObjectId(id),
                room: RoomId(0),
            },
            dwell_s: 1.5,
            ..cand(0, x, 0.07, 1.3 + x)
        };
        let cands = [
            counter(1, 0.0),
            counter(2, 0.4),
            counter(3, 0.8),
            cand(1, 9.0, 0.3, 9.0),
        ];
        let cfg = PlannerConfig {
            horizon: 3,
            ..Default::default()
        };
        let alone = |i: usize| cands[i].gain / cost_s(&cands[i], &cfg);
        assert!(alone(0) < alone(3), "{} vs {}", alone(0), alone(3));
        let v = |i| value(&IndirectPolicy::new(cfg), &cands, &cfg, i);
        assert!(v(0) > v(3), "{} vs {}", v(0), v(3));
        assert!(v(0) > alone(0));
        assert_eq!(choose(&mut IndirectPolicy::new(cfg), &cands, &cfg), Some(0));
        let b = |i| value(&ExhaustivePolicy, &cands, &cfg, i);
        assert_eq!(b(0), alone(0));
        assert_eq!(b(3), alone(3));
    }
}
