//! Ticks an App until the mission has an outcome: the planner reports found or not
//! found, or the time or distance budget runs out.

use garvey_core::App;
use garvey_core::ecs::{MissionOutcome, MissionStatus};
use garvey_core::mission::BudgetSection;

/// Runs `app` to an outcome. `each_tick` sees the app after every tick (progress lines,
/// Ctrl-C checks); returning `false` from it aborts the mission.
pub fn run_to_outcome(
    app: &mut App,
    budget: &BudgetSection,
    mut each_tick: impl FnMut(&App) -> bool,
) -> MissionOutcome {
    loop {
        app.update();
        let time_s = app.time_s();
        let mut status = app.world.resource_mut::<MissionStatus>();
        if let Some(outcome) = status.outcome.clone() {
            return outcome;
        }
        let over_time = time_s >= budget.time_s;
        let over_distance = budget.distance_m.is_some_and(|d| status.distance_m >= d);
        if over_time || over_distance {
            let reason = if over_time {
                format!("time budget of {} s ran out", budget.time_s)
            } else {
                format!(
                    "distance budget of {} m ran out",
                    budget.distance_m.unwrap_or_default()
                )
            };
            let outcome = MissionOutcome::NotFound { reason };
            status.outcome = Some(outcome.clone());
            return outcome;
        }
        if !each_tick(app) {
            let outcome = MissionOutcome::Aborted {
                reason: "interrupted".into(),
            };
            app.world.resource_mut::<MissionStatus>().outcome = Some(outcome.clone());
            return outcome;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::ecs::MissionClock;

    #[test]
    fn time_budget_ends_the_mission() {
        let mut app = App::new();
        app.insert_resource(MissionClock::with_step(0.5));
        let outcome = run_to_outcome(
            &mut app,
            &BudgetSection {
                time_s: 3.0,
                distance_m: None,
            },
            |_| true,
        );
        assert!(
            matches!(outcome, MissionOutcome::NotFound { ref reason } if reason.contains("time budget"))
        );
        assert!((app.time_s() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn planner_outcome_wins() {
        let mut app = App::new();
        app.add_systems(
            garvey_core::Stage::Decide,
            |clock: bevy_ecs::prelude::Res<MissionClock>,
             mut s: bevy_ecs::prelude::ResMut<MissionStatus>| {
                if clock.tick == 4 {
                    s.outcome = Some(MissionOutcome::Found {
                        time_s: clock.time_s,
                    });
                }
            },
        );
        let outcome = run_to_outcome(
            &mut app,
            &BudgetSection {
                time_s: 100.0,
                distance_m: None,
            },
            |_| true,
        );
        assert!(matches!(outcome, MissionOutcome::Found { .. }));
        assert_eq!(app.world.resource::<MissionClock>().tick, 4);
    }
}
