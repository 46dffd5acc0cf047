//! The [`App`]: a bevy_ecs `World` plus one `Schedule` whose system sets run in the
//! fixed stage order `Sense -> Perceive -> Understand -> Decide -> Act -> Record`.
//!
//! One [`App::update`] is one tick. Nothing runs in the background, so tests and the
//! simulator step a mission deterministically.

use crate::ecs::{
    FrameCaptured, LatestFrame, MissionClock, MissionEnded, MissionStatus, NavFeedback, NavRequest,
    NavigationGoal, ObjectsObserved, SceneObserved, TargetFound, ViewRequest,
};
use crate::error::CoreError;
use crate::plugin::Plugin;
use crate::taxonomy::Taxonomy;
use bevy_ecs::message::{Message, MessageRegistry, message_update_system};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{IntoScheduleConfigs, ScheduleLabel, SingleThreadedExecutor};
use bevy_ecs::system::ScheduleSystem;

/// The stages of a tick, in the order they run.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The simulator or the ROS bridge writes the frame and the pose.
    Sense,
    /// 2D detection, 3D boxes, fusion into world objects.
    Perceive,
    /// Scene beliefs per room, target beliefs.
    Understand,
    /// Next goal, next pan-tilt view, path following.
    Decide,
    /// Safety governor, then actuators (the simulator steps physics, ROS publishes).
    Act,
    /// Recording.
    Record,
}

impl Stage {
    /// Every stage in run order.
    pub const ALL: [Stage; 6] = [
        Stage::Sense,
        Stage::Perceive,
        Stage::Understand,
        Stage::Decide,
        Stage::Act,
        Stage::Record,
    ];
}

/// Between `Sense` and `Perceive`: the governor takes its inputs (the e-stop, the
/// sensors' heartbeat) as the world provider left them. Whatever a later stage writes to
/// them is undone before the governor runs, so no perception or planning plugin can
/// release an e-stop or make a silent camera look alive.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SafetyInputSet;

/// Inside `Act`, first: actuators say what they did on their own since the last tick
/// (`ActuatorStopped`: the ROS bridge forced a stop), before the governor ramps from it.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActuatorFeedbackSet;

/// Inside `Act`: the safety governor runs before every actuator.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SafetyGovernorSet;

/// Inside `Act`: actuators, after the governor. `App::add_systems(Stage::Act, ..)` puts
/// systems here.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ActuatorSet;

/// Inside `Decide`, first: viewpoint selection, which points the camera for the action
/// the planner left under way on the last tick.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ViewpointSet;

/// Inside `Decide`, after the viewpoint selector: search planners (the next action and
/// the drive towards it). Unordered, the two ran in whichever order the schedule's sort
/// gave them, and adding a read-only recording system elsewhere flipped it: the same seed
/// found the keys after 145 s in `garvey batch` and 440 s in `garvey mission`. This is
/// the order the batch ran and the planner was tuned in; the other measured worse
/// (apartments 1-100, mean path 3.82 m against 2.52 m).
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PlannerSet;

/// Inside `Decide`, after the planners: the navigation layer drives the planner's
/// [`NavRequest`](crate::ecs::NavRequest) (path following and the footprint guard) and
/// writes the one `DriveRequest` of the tick. A planner never writes that itself.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NavSet;

/// Inside `Decide`, last: planners read the navigation layer's
/// [`NavFeedback`](crate::ecs::NavFeedback) of this tick (arrived, blocked, off the route)
/// and publish what they intend next.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NavFeedbackSet;

/// Runs before `Sense`: message buffer rotation.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Housekeeping;

/// The label of the one schedule an App runs.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Tick;

/// A world, its staged schedule and the plugins built into it.
pub struct App {
    /// The ECS world. Public so tests and runners can spawn, query and inspect.
    pub world: World,
    schedule: Schedule,
    plugins: Vec<String>,
}

impl Default for App {
    fn default() -> Self {
        Self::new()
    }
}

impl App {
    /// An app with the stage order, the core resources, the core messages and the safety
    /// governor installed, and the embedded taxonomy.
    pub fn new() -> Self {
        let mut world = World::new();
        let mut schedule = Schedule::new(Tick);
        // One thread: ticks are deterministic and the hot loops use rayon themselves.
        schedule.set_executor(SingleThreadedExecutor::new());
        schedule.configure_sets(
            (
                Housekeeping,
                Stage::Sense,
                SafetyInputSet,
                Stage::Perceive,
                Stage::Understand,
                Stage::Decide,
                Stage::Act,
                Stage::Record,
            )
                .chain(),
        );
        schedule.configure_sets(
            (ActuatorFeedbackSet, SafetyGovernorSet, ActuatorSet)
                .chain()
                .in_set(Stage::Act),
        );
        schedule.configure_sets(
            (ViewpointSet, PlannerSet, NavSet, NavFeedbackSet)
                .chain()
                .in_set(Stage::Decide),
        );
        schedule.add_systems(message_update_system.in_set(Housekeeping));
        world.insert_resource(Taxonomy::embedded());
        world.init_resource::<MissionClock>();
        world.init_resource::<LatestFrame>();
        world.init_resource::<MissionStatus>();
        // The planner-navigation contract (`ecs::nav`): a planner without a navigation
        // plugin, or the reverse, still runs (the chair just does not move).
        world.init_resource::<NavRequest>();
        world.init_resource::<NavFeedback>();
        crate::safety::install(&mut world, &mut schedule);
        let mut app = Self {
            world,
            schedule,
            plugins: Vec::new(),
        };
        app.add_message::<FrameCaptured>()
            .add_message::<ObjectsObserved>()
            .add_message::<SceneObserved>()
            .add_message::<ViewRequest>()
            .add_message::<NavigationGoal>()
            .add_message::<TargetFound>()
            .add_message::<MissionEnded>();
        app
    }

    /// Builds a plugin into this app. A plugin name may be added once.
    pub fn add_plugin(&mut self, plugin: impl Plugin) -> Result<&mut Self, CoreError> {
        self.add_boxed_plugin(Box::new(plugin))
    }

    /// Builds a boxed plugin (as the registry makes them) into this app.
    pub fn add_boxed_plugin(&mut self, plugin: Box<dyn Plugin>) -> Result<&mut Self, CoreError> {
        let name = plugin.name().to_string();
        if self.plugins.contains(&name) {
            return Err(CoreError::Plugin {
                plugin: name,
                message: "added twice".into(),
            });
        }
        plugin.build(self)?;
        self.plugins.push(name);
        Ok(self)
    }

    /// Names of the plugins built so far, in order.
    pub fn plugin_names(&self) -> &[String] {
        &self.plugins
    }

    /// Adds systems to a stage. Systems added to `Act` run after the safety governor.
    pub fn add_systems<M>(
        &mut self,
        stage: Stage,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
    ) -> &mut Self {
        if stage == Stage::Act {
            self.schedule.add_systems(systems.in_set(ActuatorSet));
        } else {
            self.schedule.add_systems(systems.in_set(stage));
        }
        self
    }

    /// Adds systems to one of core's sets inside a stage ([`PlannerSet`], [`ViewpointSet`],
    /// [`NavSet`], [`NavFeedbackSet`]).
    /// The set already belongs to its stage, so the systems are not put in the stage
    /// again (that edge would be redundant, and bevy warns of it on every start).
    pub fn add_systems_in_set<M>(
        &mut self,
        set: impl SystemSet,
        systems: impl IntoScheduleConfigs<ScheduleSystem, M>,
    ) -> &mut Self {
        self.schedule.add_systems(systems.in_set(set));
        self
    }

    /// Pairs of systems that touch the same data with no order between them, after
    /// building the schedule. The single-threaded executor runs such a pair in the order
    /// of a topological sort of the whole schedule, so a plugin added anywhere may flip it
    /// and change a run: a complete app should have none (order them with sets such as
    /// [`PlannerSet`] and [`ViewpointSet`], or `before`/`after` within a plugin).
    /// A redundant edge in the set hierarchy (a system put in a stage and in a set of that
    /// stage) is an error here rather than the warning a run prints.
    pub fn ambiguous_system_pairs(&mut self) -> Result<usize, CoreError> {
        let mut settings = self.schedule.get_build_settings();
        settings.hierarchy_detection = bevy_ecs::schedule::LogLevel::Error;
        self.schedule.set_build_settings(settings);
        self.schedule
            .initialize(&mut self.world)
            .map_err(|e| CoreError::Plugin {
                plugin: "app".into(),
                message: format!("the schedule does not build: {e}"),
            })?;
        Ok(self.schedule.graph().conflicting_systems().0.len())
    }

    /// Configures system sets inside the schedule (for ordering a plugin's own sets).
    pub fn configure_sets<M>(
        &mut self,
        sets: impl IntoScheduleConfigs<bevy_ecs::schedule::InternedSystemSet, M>,
    ) -> &mut Self {
        self.schedule.configure_sets(sets);
        self
    }

    /// Registers a message type (idempotent).
    pub fn add_message<M: Message>(&mut self) -> &mut Self {
        if !self
            .world
            .contains_resource::<bevy_ecs::message::Messages<M>>()
        {
            MessageRegistry::register_message::<M>(&mut self.world);
        }
        self
    }

    /// Inserts or replaces a resource.
    pub fn insert_resource<R: Resource>(&mut self, resource: R) -> &mut Self {
        self.world.insert_resource(resource);
        self
    }

    /// Inserts a resource's default value unless one is present.
    pub fn init_resource<R: Resource + FromWorld>(&mut self) -> &mut Self {
        self.world.init_resource::<R>();
        self
    }

    /// Runs one tick: advances the clock (unless an external source owns it), then every
    /// stage in order.
    pub fn update(&mut self) {
        {
            let mut clock = self.world.resource_mut::<MissionClock>();
            clock.time_s = clock.upcoming_s();
            clock.tick += 1;
        }
        self.schedule.run(&mut self.world);
    }

    /// Mission time now, seconds.
    pub fn time_s(&self) -> f64 {
        self.world.resource::<MissionClock>().time_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Resource, Default)]
    struct Trace(Vec<&'static str>);

    #[test]
    fn conflicting_systems_of_one_stage_are_ambiguous_until_ordered_by_the_decide_sets() {
        let mut app = App::new();
        app.init_resource::<Trace>();
        app.add_systems(Stage::Decide, |mut t: ResMut<Trace>| t.0.push("view"));
        app.add_systems(Stage::Decide, |mut t: ResMut<Trace>| t.0.push("plan"));
        assert_eq!(app.ambiguous_system_pairs().unwrap(), 1);
        // Readers only: no conflict.
        let mut app = App::new();
        app.init_resource::<Trace>();
        app.add_systems(Stage::Decide, |_t: Res<Trace>| {});
        app.add_systems(Stage::Decide, |_t: Res<Trace>| {});
        assert_eq!(app.ambiguous_system_pairs().unwrap(), 0);
        // A viewpoint selector and a planner: the selector first, whatever the insertion order.
        let mut app = App::new();
        app.init_resource::<Trace>();
        app.add_systems_in_set(PlannerSet, |mut t: ResMut<Trace>| t.0.push("plan"));
        app.add_systems_in_set(ViewpointSet, |mut t: ResMut<Trace>| t.0.push("view"));
        assert_eq!(app.ambiguous_system_pairs().unwrap(), 0);
        app.update();
        assert_eq!(app.world.resource::<Trace>().0, ["view", "plan"]);
    }

    #[test]
    fn stages_run_in_order_whatever_the_insertion_order() {
        let mut app = App::new();
        app.init_resource::<Trace>();
        // Added in reverse on purpose.
        app.add_systems(Stage::Record, |mut t: ResMut<Trace>| t.0.push("record"));
        app.add_systems(Stage::Act, |mut t: ResMut<Trace>| t.0.push("act"));
        app.add_systems(Stage::Decide, |mut t: ResMut<Trace>| t.0.push("decide"));
        app.add_systems(Stage::Understand, |mut t: ResMut<Trace>| {
            t.0.push("understand")
        });
        app.add_systems(Stage::Perceive, |mut t: ResMut<Trace>| t.0.push("perceive"));
        app.add_systems(Stage::Sense, |mut t: ResMut<Trace>| t.0.push("sense"));
        app.update();
        assert_eq!(
            app.world.resource::<Trace>().0,
            ["sense", "perceive", "understand", "decide", "act", "record"]
        );
    }

    #[test]
    fn clock_advances_per_tick() {
        let mut app = App::new();
        app.insert_resource(MissionClock::with_step(0.25));
        for _ in 0..5 {
            app.update();
        }
        assert!((app.time_s() - 1.0).abs() < 1e-9);
        assert_eq!(app.world.resource::<MissionClock>().tick, 5);
    }

    #[test]
    fn messages_flow_from_sense_to_later_stages_once() {
        #[derive(Resource, Default)]
        struct Seen(Vec<f64>);
        let mut app = App::new();
        app.init_resource::<Seen>();
        app.add_systems(
            Stage::Sense,
            |clock: Res<MissionClock>, mut w: MessageWriter<FrameCaptured>| {
                if clock.tick % 2 == 1 {
                    w.write(FrameCaptured {
                        stamp_s: clock.time_s,
                    });
                }
            },
        );
        app.add_systems(
            Stage::Understand,
            |mut r: MessageReader<FrameCaptured>, mut seen: ResMut<Seen>| {
                seen.0.extend(r.read().map(|m| m.stamp_s));
            },
        );
        for _ in 0..6 {
            app.update();
        }
        // Written on ticks 1, 3, 5 (times 0.0, 0.2, 0.4); each read exactly once.
        let seen = &app.world.resource::<Seen>().0;
        assert_eq!(seen.len(), 3);
        assert!((seen[2] - 0.4).abs() < 1e-9);
    }

    #[test]
    fn actuators_run_after_the_governor() {
        use crate::safety::{DriveRequest, SafeDriveCommand, SensorHeartbeat};
        #[derive(Resource, Default)]
        struct Executed(Vec<f32>);
        let mut app = App::new();
        app.init_resource::<Executed>();
        app.add_systems(
            Stage::Sense,
            |clock: Res<MissionClock>, mut hb: ResMut<SensorHeartbeat>| {
                hb.camera_s = Some(clock.time_s);
                hb.odometry_s = Some(clock.time_s);
            },
        );
        app.add_systems(
            Stage::Decide,
            |clock: Res<MissionClock>, mut commands: Commands| {
                commands.insert_resource(DriveRequest {
                    linear_mps: 10.0,
                    angular_rps: 0.0,
                    stamp_s: clock.time_s,
                });
            },
        );
        app.add_systems(
            Stage::Act,
            |cmd: Res<SafeDriveCommand>, mut ex: ResMut<Executed>| ex.0.push(cmd.linear_mps()),
        );
        for _ in 0..40 {
            app.update();
        }
        let ex = &app.world.resource::<Executed>().0;
        // Ramps up at 0.5 m/s² with 0.1 s ticks and saturates at 0.8 m/s.
        assert!((ex[0] - 0.05).abs() < 1e-6);
        assert!((ex[39] - 0.8).abs() < 1e-6);
        assert!(ex.windows(2).all(|w| w[1] - w[0] <= 0.05 + 1e-6));
    }

    /// A plugin of a later stage that releases the e-stop or refreshes the heartbeat
    /// changes nothing: the governor goes by what `Sense` left, and the write is undone.
    #[test]
    fn no_plugin_after_sense_can_release_the_estop_or_fake_a_live_camera() {
        use crate::safety::{
            DriveRequest, EmergencyStop, SafeDriveCommand, SensorHeartbeat, StopReason,
        };
        let mut app = App::new();
        // The world provider: the e-stop pressed from tick 10 on, the camera silent from
        // tick 20 on (after the e-stop is released at tick 15).
        app.add_systems(
            Stage::Sense,
            |clock: Res<MissionClock>,
             mut hb: ResMut<SensorHeartbeat>,
             mut estop: ResMut<EmergencyStop>| {
                estop.0 = (10..15).contains(&clock.tick);
                if clock.tick < 20 {
                    hb.camera_s = Some(clock.time_s);
                }
                hb.odometry_s = Some(clock.time_s);
            },
        );
        // A rogue planner: always releases the e-stop, keeps the camera "fresh" and asks
        // for full speed.
        app.add_systems(
            Stage::Decide,
            |clock: Res<MissionClock>,
             mut commands: Commands,
             mut hb: ResMut<SensorHeartbeat>,
             mut estop: ResMut<EmergencyStop>| {
                estop.0 = false;
                hb.camera_s = Some(clock.time_s);
                commands.insert_resource(DriveRequest {
                    linear_mps: 1.0,
                    angular_rps: 0.0,
                    stamp_s: clock.time_s,
                });
            },
        );
        let mut stops = Vec::new();
        for _ in 0..40 {
            app.update();
            stops.push(app.world.resource::<SafeDriveCommand>().stop_reason());
        }
        // Ticks count from 1 in the systems: the e-stop shows on update 10..14.
        assert!(stops[5].is_none(), "{:?}", stops[5]);
        assert_eq!(stops[11], Some(StopReason::EmergencyStop));
        assert!(
            stops[16].is_none(),
            "released by the provider: {:?}",
            stops[16]
        );
        assert_eq!(stops[39], Some(StopReason::CameraSilent));
        // The provider's last frame came at tick 19, mission time 1.8 s; the rogue's later
        // writes were undone.
        let camera_s = app.world.resource::<SensorHeartbeat>().camera_s.unwrap();
        assert!((camera_s - 1.8).abs() < 1e-9, "{camera_s}");
    }
}
