//! The search policy contract: what a planner decides, and nothing else.
//!
//! As in Nav2, choosing *what* to look at is apart from *how* to get there. The search
//! runner (garvey-search) keeps the target belief, lists every action the chair can do
//! now (look around a room from its vantage pose or from here, inspect a known surface)
//! with its travel distance, dwell time and, when asked, its expected gain, and turns the
//! chosen action into a navigation goal. A [`SearchPolicy`] only says which actions to
//! list and which to do next. A planner in its own crate implements it and registers it
//! with one line, [`crate::PluginRegistry::register_policy`].

use crate::ecs::{Candidate, TargetBelief};
use crate::frames::Pose2;

/// Which actions the runner offers a policy, and how it scores them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionOffer {
    /// At most this many look-arounds per room.
    pub looks_per_room: u32,
    /// At most this many inspections per surface.
    pub inspections_per_surface: u32,
    /// Estimate each action's probability of finding the target (from the target belief
    /// and the detection model) as its gain; otherwise every gain is 1.
    pub expected_gains: bool,
    /// With `expected_gains`, actions of less gain are not offered.
    pub min_gain: f32,
    /// Ask the policy again while the chair travels (every `replan_every_s`) and switch
    /// when another action is worth `switch_factor` times the current one.
    pub reconsider_while_travelling: bool,
    /// Offer a look-around from where the chair stands at later decision points too (every
    /// policy is offered one first), away from where it looked around before.
    pub look_here_again: bool,
    /// Offer [`crate::ecs::ActionKind::Explore`] actions at the edges of the floor the
    /// camera has not had in view yet (coverage frontiers), on a given map as on one being
    /// built: what a geometry-only explorer drives to instead of rooms.
    pub explore_unseen_floor: bool,
}

impl ActionOffer {
    /// Every room looked around once and every surface inspected once, gains all 1, and
    /// no second thoughts on the way: what a baseline needs.
    pub const ONCE_EACH: Self = Self {
        looks_per_room: 1,
        inspections_per_surface: 1,
        expected_gains: false,
        min_gain: 0.0,
        reconsider_while_travelling: false,
        look_here_again: false,
        explore_unseen_floor: false,
    };
}

/// What a policy sees at a decision point.
#[derive(Debug, Clone, Copy)]
pub struct PolicyView<'a> {
    /// Mission time, seconds.
    pub now_s: f64,
    /// The robot, map frame.
    pub robot: Pose2,
    /// Every action the chair can do now (each one's pose reachable), never empty.
    pub candidates: &'a [Candidate],
    /// Where the target is believed to be, per room and per known surface.
    pub belief: &'a TargetBelief,
    /// Average travel speed the runner costs travel at, m/s.
    pub travel_mps: f32,
    /// Seconds the runner adds per action for turning and settling.
    pub overhead_s: f32,
}

impl PolicyView<'_> {
    /// Seconds to do `candidates[i]` from here: travel, dwell, overhead.
    pub fn cost_s(&self, i: usize) -> f32 {
        let c = &self.candidates[i];
        c.travel_m / self.travel_mps + c.dwell_s + self.overhead_s
    }

    /// Gain per second of `candidates[i]` alone.
    pub fn rate(&self, i: usize) -> f32 {
        self.candidates[i].gain / self.cost_s(i)
    }
}

/// A search planner: which action to do next.
pub trait SearchPolicy: Send + Sync + 'static {
    /// Its name in mission files (`planner = "..."`).
    fn name(&self) -> &str;

    /// Which actions to list and how to score them.
    fn offer(&self) -> ActionOffer {
        ActionOffer::ONCE_EACH
    }

    /// Called once when the mission starts, with its seed (for policies that draw random
    /// numbers: the same seed gives the same episode).
    fn start(&mut self, _mission_seed: u64) {}

    /// The next action: an index into `view.candidates`, or `None` when none is worth
    /// doing (the runner then searches again with its negative evidence halved, or ends).
    fn choose(&mut self, view: &PolicyView) -> Option<usize>;

    /// What doing `view.candidates[i]` first is worth, gain per second. With
    /// [`ActionOffer::reconsider_while_travelling`], the runner compares the action under
    /// way with a new choice by it.
    fn value_of_starting_with(&self, view: &PolicyView, i: usize) -> f32 {
        view.rate(i)
    }
}
