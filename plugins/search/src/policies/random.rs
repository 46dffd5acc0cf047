//! `random`: a random remaining room or surface, each once; the floor of what any policy
//! should beat.

use garvey_core::{PolicyView, SearchPolicy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random remaining action.
#[derive(Debug, Clone)]
pub struct RandomPolicy {
    /// The planner slot's `seed`, mixed with the mission's at start.
    seed: u64,
    rng: ChaCha8Rng,
}

impl RandomPolicy {
    /// Its name in mission files.
    pub const NAME: &'static str = "random";

    /// A policy whose draws depend on `seed` and the mission's seed.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl SearchPolicy for RandomPolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn start(&mut self, mission_seed: u64) {
        self.rng =
            ChaCha8Rng::seed_from_u64(self.seed ^ mission_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    }

    fn choose(&mut self, view: &PolicyView) -> Option<usize> {
        (!view.candidates.is_empty()).then(|| self.rng.random_range(0..view.candidates.len()))
    }
}
