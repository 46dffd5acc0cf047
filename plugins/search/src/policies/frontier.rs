//! `frontier`: a geometry-only coverage explorer, the baseline a reviewer asks for (strong
//! on ObjectNav). It drives to the nearest edge of the floor its camera has not had in
//! view yet ([`crate::frontier::unseen_floor`]), looks around there, and inspects every
//! surface it discovers on the way, nearest first. It knows no rooms and no scenes: no
//! room is looked around as a room, and no gain is estimated.

use garvey_core::{ActionOffer, PolicyView, SearchPolicy};

use super::exhaustive::nearest;

/// Nearest unseen floor or discovered surface first.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrontierPolicy;

impl FrontierPolicy {
    /// Its name in mission files.
    pub const NAME: &'static str = "frontier";
}

impl SearchPolicy for FrontierPolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn offer(&self) -> ActionOffer {
        ActionOffer {
            looks_per_room: 0,
            explore_unseen_floor: true,
            ..ActionOffer::ONCE_EACH
        }
    }

    fn choose(&mut self, view: &PolicyView) -> Option<usize> {
        nearest(view)
    }
}
