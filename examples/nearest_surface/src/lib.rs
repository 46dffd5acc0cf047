//! A complete garvey search planner in its own crate: inspect the nearest surface not
//! yet looked at; when no surface is known, look around the nearest room to find some.
//! It depends on garvey-core only; the search runner does the rest (target belief,
//! routes, driving, the pan-tilt view).
use garvey_core::prelude::*;

/// Settings from the mission file's `[plugins.planner.policy]` table.
#[derive(serde::Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields, default)]
pub struct NearestSurfaceConfig {
    /// Inspect each surface up to this many times.
    pub inspections: u32,
}

impl Default for NearestSurfaceConfig {
    fn default() -> Self {
        Self { inspections: 1 }
    }
}

/// Nearest unseen surface first.
pub struct NearestSurface(pub NearestSurfaceConfig);

impl SearchPolicy for NearestSurface {
    fn name(&self) -> &str {
        "nearest_surface"
    }

    fn offer(&self) -> ActionOffer {
        ActionOffer {
            inspections_per_surface: self.0.inspections.max(1),
            ..ActionOffer::ONCE_EACH
        }
    }

    fn choose(&mut self, view: &PolicyView) -> Option<usize> {
        let nearest = |inspect: bool| {
            (0..view.candidates.len())
                .filter(|&i| {
                    matches!(view.candidates[i].kind, ActionKind::Inspect { .. }) == inspect
                })
                .min_by(|&a, &b| {
                    view.candidates[a]
                        .travel_m
                        .total_cmp(&view.candidates[b].travel_m)
                })
        };
        nearest(true).or_else(|| nearest(false))
    }
}

/// Makes `[plugins] planner = "nearest_surface"` work in mission files and suites.
pub fn register(registry: &mut PluginRegistry) {
    registry.register_policy("nearest_surface", |s| {
        Ok(Box::new(NearestSurface(s.section("policy").parse()?)))
    });
}
