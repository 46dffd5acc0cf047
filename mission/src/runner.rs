//! Ticks an App until the mission has an outcome: the planner reports found or not
//! found, or the time or distance budget runs out. The one loop behind `garvey mission`
//! and the episodes of `garvey batch`: it measures the time, the path driven and the
//! collisions of a run, and applies either budget rule ([`Budget`]). `garvey ros2` and
//! `garvey replay`, which feed their apps themselves, use it a tick at a time
//! ([`Runner`]).

use bevy_ecs::prelude::With;
use garvey_core::App;
use garvey_core::ecs::{MissionOutcome, MissionStatus, Robot, RobotPose};
use garvey_core::mission::BudgetSection;
use glam::Vec2;

/// When a run is out of budget, and what its outcome then says.
#[derive(Debug, Clone, Copy)]
pub enum Budget<'a> {
    /// A mission file's `[budget]`: mission time, or the distance the world plugin
    /// counted ([`MissionStatus::distance_m`]).
    Mission(&'a BudgetSection),
    /// A batch episode's: `time_s` of mission time and one grace second after it, as
    /// `garvey batch` has always run (its outcomes and times are compared across
    /// versions, so neither the grace second nor the wording may change).
    Episode {
        /// The suite's `budget_s`.
        time_s: f64,
    },
}

impl Budget<'_> {
    /// Why the run is over budget at mission time `time_s`, or `None` while it is not.
    fn exceeded(&self, time_s: f64, status: &MissionStatus) -> Option<String> {
        match *self {
            Budget::Mission(budget) => {
                let over_time = time_s >= budget.time_s;
                let over_distance = budget.distance_m.is_some_and(|d| status.distance_m >= d);
                if over_time {
                    Some(format!("time budget of {} s ran out", budget.time_s))
                } else if over_distance {
                    Some(format!(
                        "distance budget of {} m ran out",
                        budget.distance_m.unwrap_or_default()
                    ))
                } else {
                    None
                }
            }
            Budget::Episode { time_s: budget_s } => (time_s >= budget_s + 1.0)
                .then(|| format!("budget exhausted: {budget_s} s of mission time")),
        }
    }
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
    run_measured(app, Budget::Mission(budget), each_tick).outcome
}

/// Runs `app` to an outcome under `budget` and measures the run. Every tick: update,
/// measure the path, then the planner's outcome wins, then the budget, then `each_tick`
/// (which is not called on the tick that ends the run; `false` aborts it).
pub fn run_measured(
    app: &mut App,
    budget: Budget<'_>,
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
    budget: Budget<'a>,
    last: Option<Vec2>,
    path_m: f64,
}

impl<'a> Runner<'a> {
    /// A run that has not ticked yet.
    pub fn new(budget: Budget<'a>) -> Self {
        Self {
            budget,
            last: None,
            path_m: 0.0,
        }
    }

    /// One tick: update, measure the path, then the planner's outcome wins, then the
    /// budget. `Some` once the run is over (the outcome is in `MissionStatus` too).
    pub fn tick(&mut self, app: &mut App) -> Option<MissionRun> {
        app.update();
        self.measure_path(app);
        let status = app.world.resource::<MissionStatus>();
        if let Some(outcome) = status.outcome.clone() {
            return Some(self.measured(app, outcome));
        }
        let reason = self.budget.exceeded(app.time_s(), status)?;
        Some(self.end(app, MissionOutcome::NotFound { reason }))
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
            matches!(outcome, MissionOutcome::NotFound { ref reason } if reason.contains("time budget"))
        );
        assert!((app.time_s() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn an_episode_budget_runs_a_grace_second_over_and_measures_the_path() {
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
        let run = run_measured(&mut app, Budget::Episode { time_s: 2.0 }, |_| true);
        assert!(
            matches!(run.outcome, MissionOutcome::NotFound { ref reason } if reason == "budget exhausted: 2 s of mission time"),
            "{:?}",
            run.outcome
        );
        assert!((run.time_s - 3.0).abs() < 1e-9, "{}", run.time_s);
        // Seven ticks (mission times 0 to 3 s), the pose first read after the first: six
        // metres.
        assert!((run.path_m - 6.0).abs() < 1e-9, "{}", run.path_m);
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
