//! Ticks an App until the mission has an outcome: the planner reports found or not
//! found, or the time or distance budget runs out. The one loop behind `garvey mission`,
//! the episodes of `garvey batch`, `garvey ros2` and `garvey replay` (the last two feed
//! their apps themselves and use it a tick at a time, [`Runner`]). Budgets, the time, the
//! path driven and the collisions of a run are measured here and nowhere else.

use bevy_ecs::prelude::With;
use garvey_core::App;
use garvey_core::ecs::{
    MissionClock, MissionEnded, MissionOutcome, MissionStatus, Robot, RobotPose, SearchIntent,
    set_aside_note,
};
use garvey_core::mission::BudgetSection;
use glam::Vec2;

/// Why a run with `budget` is over budget on a tick at mission time `time_s`, having
/// driven `distance_m` (as the world plugin counts it, [`MissionStatus::distance_m`]);
/// `None` while it is not.
pub fn over_budget(budget: &BudgetSection, time_s: f64, distance_m: f64) -> Option<String> {
    if time_s >= budget.time_s {
        return Some(format!(
            "budget exhausted: {} s of mission time",
            budget.time_s
        ));
    }
    budget
        .distance_m
        .filter(|d| distance_m >= *d)
        .map(|d| format!("budget exhausted: {d} m driven"))
}

/// What running an app to its outcome measured.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionRun {
    /// How it ended.
    pub outcome: MissionOutcome,
    /// Mission time at the end, seconds.
    pub time_s: f64,
    /// Path driven, metres: the robot's pose from tick to tick, the last tick included.
    pub path_m: f64,
    /// Collisions the world plugin counted ([`MissionStatus::collisions`]).
    pub collisions: u32,
}

/// Runs `app` to an outcome under a mission file's budget. `each_tick` sees the app after
/// every tick (progress lines, Ctrl-C checks); returning `false` from it aborts the mission.
pub fn run_to_outcome(
    app: &mut App,
    budget: &BudgetSection,
    each_tick: impl FnMut(&App) -> bool,
) -> MissionOutcome {
    run_measured(app, budget, each_tick).outcome
}

/// Runs `app` to an outcome under `budget` and measures the run, a [`Runner::tick`] at a
/// time, then `each_tick` (which is not called on the tick that ends the run; `false`
/// aborts it).
pub fn run_measured(
    app: &mut App,
    budget: &BudgetSection,
    mut each_tick: impl FnMut(&App) -> bool,
) -> MissionRun {
    let mut run = Runner::new(budget);
    loop {
        if let Some(done) = run.tick(app) {
            return done;
        }
        if !each_tick(app) {
            return run.abort(app, "interrupted");
        }
    }
}

/// The runner one tick at a time, for loops that feed the app themselves: `garvey ros2`
/// waits for the camera between ticks, `garvey replay` ticks once per frame of a bag.
/// [`run_measured`] is this in a loop. Budgets and the path are measured only here.
#[derive(Debug)]
pub struct Runner<'a> {
    budget: &'a BudgetSection,
    last: Option<Vec2>,
    path_m: f64,
}

impl<'a> Runner<'a> {
    /// A run that has not ticked yet.
    pub fn new(budget: &'a BudgetSection) -> Self {
        Self {
            budget,
            last: None,
            path_m: 0.0,
        }
    }

    /// One tick: the budget, update, measure the path. `Some` once the run is over (the
    /// outcome is in `MissionStatus` too).
    ///
    /// A budget that runs out on this tick ends the mission just before the update, so the
    /// tick still runs with every plugin seeing the mission over: the planner asks the
    /// navigation layer to stop and the chair slows under the governor, as it does when
    /// the planner ends a search itself. On a clock an external source sets during the
    /// tick (the robot's), the time checked is the last tick's.
    pub fn tick(&mut self, app: &mut App) -> Option<MissionRun> {
        self.end_if_over_budget(app);
        app.update();
        self.measure_path(app);
        let outcome = app.world.resource::<MissionStatus>().outcome.clone()?;
        Some(self.measured(app, outcome))
    }

    fn end_if_over_budget(&mut self, app: &mut App) {
        let upcoming_s = app.world.resource::<MissionClock>().upcoming_s();
        let status = app.world.resource::<MissionStatus>();
        if status.outcome.is_some() {
            return;
        }
        if let Some(reason) = over_budget(self.budget, upcoming_s, status.distance_m) {
            let note = app
                .world
                .get_resource::<SearchIntent>()
                .map(|i| set_aside_note(&i.set_aside))
                .unwrap_or_default();
            let outcome = MissionOutcome::NotFound {
                reason: reason + &note,
            };
            tracing::info!(?outcome, "mission ended");
            app.world.resource_mut::<MissionStatus>().outcome = Some(outcome.clone());
            app.world.write_message(MissionEnded { outcome });
        }
    }

    /// Ends the run from outside (Ctrl-C, a bag that ran out): `Aborted` with `reason`.
    pub fn abort(&mut self, app: &mut App, reason: &str) -> MissionRun {
        let outcome = MissionOutcome::Aborted {
            reason: reason.into(),
        };
        self.end(app, outcome)
    }

    /// What the run measured so far, with `outcome`, without ending it.
    pub fn measured(&self, app: &App, outcome: MissionOutcome) -> MissionRun {
        MissionRun {
            outcome,
            time_s: app.time_s(),
            path_m: self.path_m,
            collisions: app.world.resource::<MissionStatus>().collisions,
        }
    }

    /// Path driven so far, metres.
    pub fn path_m(&self) -> f64 {
        self.path_m
    }

    fn end(&mut self, app: &mut App, outcome: MissionOutcome) -> MissionRun {
        app.world.resource_mut::<MissionStatus>().outcome = Some(outcome.clone());
        self.measured(app, outcome)
    }

    fn measure_path(&mut self, app: &mut App) {
        let pose = {
            let mut q = app.world.query_filtered::<&RobotPose, With<Robot>>();
            q.iter(&app.world).next().map(|p| Vec2::new(p.0.x, p.0.y))
        };
        if let (Some(a), Some(b)) = (self.last, pose) {
            self.path_m += a.distance(b) as f64;
        }
        if pose.is_some() {
            self.last = pose;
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
            matches!(outcome, MissionOutcome::NotFound { ref reason } if reason == "budget exhausted: 3 s of mission time"),
            "{outcome:?}"
        );
        assert!((app.time_s() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn the_budget_ends_the_run_on_its_tick_and_the_path_is_measured() {
        let mut app = App::new();
        app.insert_resource(MissionClock::with_step(0.5));
        // A robot that moves 1 m along x every tick.
        app.world.spawn((Robot::default(), RobotPose::default()));
        app.add_systems(
            garvey_core::Stage::Act,
            |mut q: bevy_ecs::prelude::Query<&mut RobotPose, With<Robot>>| {
                for mut p in &mut q {
                    p.0.x += 1.0;
                }
            },
        );
        let budget = BudgetSection {
            time_s: 2.0,
            distance_m: None,
        };
        let run = run_measured(&mut app, &budget, |_| true);
        assert!(
            matches!(run.outcome, MissionOutcome::NotFound { ref reason } if reason == "budget exhausted: 2 s of mission time"),
            "{:?}",
            run.outcome
        );
        assert!((run.time_s - 2.0).abs() < 1e-9, "{}", run.time_s);
        // Five ticks (mission times 0 to 2 s), the pose first read after the first: four
        // metres.
        assert!((run.path_m - 4.0).abs() < 1e-9, "{}", run.path_m);
    }

    #[test]
    fn a_distance_budget_ends_the_run_and_every_plugin_sees_it_over_on_the_last_tick() {
        let mut app = App::new();
        app.insert_resource(MissionClock::with_step(0.5));
        // A world plugin that counts 1 m per tick, and a planner that records whether the
        // mission was over when it ran.
        app.add_systems(
            garvey_core::Stage::Act,
            |mut s: bevy_ecs::prelude::ResMut<MissionStatus>| s.distance_m += 1.0,
        );
        app.add_systems(
            garvey_core::Stage::Decide,
            |s: bevy_ecs::prelude::Res<MissionStatus>, mut t: bevy_ecs::prelude::Local<u32>| {
                *t += 1;
                assert_eq!(s.is_over(), *t == 4, "tick {}", *t);
            },
        );
        let budget = BudgetSection {
            time_s: 100.0,
            distance_m: Some(3.0),
        };
        let run = run_measured(&mut app, &budget, |_| true);
        assert!(
            matches!(run.outcome, MissionOutcome::NotFound { ref reason } if reason == "budget exhausted: 3 m driven"),
            "{:?}",
            run.outcome
        );
        assert_eq!(app.world.resource::<MissionClock>().tick, 4);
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
