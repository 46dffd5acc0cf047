//! `exhaustive`: the nearest remaining action first, every room looked around and every
//! discovered surface inspected once, with no scene knowledge.

use garvey_core::{PolicyView, SearchPolicy};

/// Nearest first, everything once.
#[derive(Debug, Clone, Copy, Default)]
pub struct ExhaustivePolicy;

impl ExhaustivePolicy {
    /// Its name in mission files.
    pub const NAME: &'static str = "exhaustive";
}

impl SearchPolicy for ExhaustivePolicy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn choose(&mut self, view: &PolicyView) -> Option<usize> {
        nearest(view)
    }
}

/// The candidate with the least travel; ties by kind, so the order does not depend on how
/// the candidates were listed.
pub(crate) fn nearest(view: &PolicyView) -> Option<usize> {
    let cands = view.candidates;
    (0..cands.len()).min_by(|&a, &b| {
        cands[a]
            .travel_m
            .total_cmp(&cands[b].travel_m)
            .then(cands[a].kind.cmp(&cands[b].kind))
    })
}
