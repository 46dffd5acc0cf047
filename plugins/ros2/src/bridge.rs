//! The DDS side of the bridge: one ROS 2 node on its own threads.
//!
//! A spinner thread runs ros2-client's discovery; an I/O thread takes messages off the
//! subscriptions, checks and decodes them, pairs RGB with depth, and keeps the newest
//! pose and the sensor freshness in an [`Inbox`] the ECS side reads each tick. The same
//! thread publishes what the ECS side leaves in the [`Outbox`].
//!
//! Safety does not depend on the main loop: the I/O thread itself publishes a zero
//! `cmd_vel` when the camera or odometry has been silent longer than the timeout, when
//! the e-stop is latched (or, with `estop_heartbeat_s`, silent), when a stop was asked for
//! (a signal), or when the main loop has not handed it a command within the timeout (a
//! stalled loop). Otherwise it repeats the governor's last `SafeDriveCommand` — the only
//! velocity it ever publishes — clamped and ramped again from what it last published
//! ([`crate::output_guard`]). Each cycle takes the e-stop and the pose and publishes
//! before it decodes any image, and decodes only the newest images of each topic.

use crate::config::{PanTiltMessage, PoseSource, Ros2Config};
use crate::map_topic::grid_of_message;
use crate::nav2_client::{Nav2Goals, create_client, goal_frame};
use crate::output_guard::{OutputLimiter, StopInputs, forced_stop, newest};
use garvey_core::ecs::{ExternalNavProgress, OccupancyGrid};
use garvey_core::frames::Pose2;
use garvey_core::safety::SafetyLimits;
use garvey_core::shutdown::stop_requested;
use garvey_ros_msgs::image::{FrameError, decode_depth, decode_rgb, intrinsics};
use garvey_ros_msgs::msgs::RosMessage;
use garvey_ros_msgs::msgs::{
    self, Bool, CameraInfo, Float64MultiArray, Image, JointTrajectory, JointTrajectoryPoint,
    MarkerArray, MultiArrayDimension, MultiArrayLayout, OccupancyGrid as OccupancyGridMessage,
    Odometry, StringMsg, TFMessage, Twist,
};
use garvey_ros_msgs::pairing::{FramePairer, PairedFrame};
use garvey_ros_msgs::tf::TfTree;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, Subscription,
};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Why the bridge could not start.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// A setting is wrong.
    #[error("ros2 bridge settings: {0}")]
    Config(String),
    /// DDS refused to create something.
    #[error("ros2 bridge: cannot create {what}: {message}")]
    Dds {
        /// What (participant, node, topic `/x`).
        what: String,
        /// The DDS error.
        message: String,
    },
}

/// A setting in seconds as a Duration, never panicking: validation bounds the settings,
/// but a NaN, negative or huge value reaching here is a zero or the longest Duration.
fn seconds(s: f64) -> Duration {
    Duration::try_from_secs_f64(s.max(0.0)).unwrap_or(Duration::MAX)
}

fn dds_err(what: impl Into<String>) -> impl FnOnce(String) -> BridgeError {
    let what = what.into();
    move |message| BridgeError::Dds { what, message }
}

/// A frame as received, with its receive time.
#[derive(Debug, Clone)]
pub struct ReceivedFrame {
    /// Paired RGB-D with intrinsics; `stamp_s` is ROS time (seconds since the epoch).
    pub frame: PairedFrame,
    /// When the second of its two images arrived.
    pub received: Instant,
}

/// The newest pose.
#[derive(Debug, Clone, Copy)]
pub struct PoseSample {
    /// Pose of base_link.
    pub pose: Pose2,
    /// Forward speed and turn rate from odometry (zero from TF).
    pub velocity: (f32, f32),
    /// When it arrived.
    pub received: Instant,
}

/// What the bridge counted.
#[derive(Debug, Clone, Default, Serialize)]
pub struct BridgeCounters {
    /// RGB-D frames handed to the main loop.
    pub frames: u64,
    /// Frames dropped because the main loop was behind.
    pub frames_dropped_queue: u64,
    /// Images that never found their RGB or depth partner.
    pub images_unpaired: u64,
    /// Bad input by `topic kind` (encoding, size, empty, intrinsics, cdr, mismatch).
    pub bad_input: BTreeMap<String, u64>,
    /// cmd_vel messages published.
    pub cmd_vel_published: u64,
    /// Times the bridge's own timer forced zero velocity.
    pub forced_stops: u64,
    /// Images dropped undecoded because newer ones of their topic were waiting.
    pub images_stale: u64,
    /// `/map` messages taken (with `map_topic`).
    pub maps_received: u64,
    /// `/map` messages after the first that replaced the floor map (the newest waiting
    /// one, each time segmenting finished).
    pub map_updates_applied: u64,
    /// `NavigateToPose` goals sent (with `navigate_to_pose`).
    pub nav2_goals_sent: u64,
    /// `NavigateToPose` goals cancelled: withdrawn, replaced or stopped.
    pub nav2_goals_canceled: u64,
}

/// Written by the I/O thread, read by the ECS side.
#[derive(Debug, Default)]
pub struct Inbox {
    /// Frames waiting for the main loop, oldest first.
    pub frames: VecDeque<ReceivedFrame>,
    /// The newest pose.
    pub pose: Option<PoseSample>,
    /// When the last paired camera frame arrived.
    pub last_camera: Option<Instant>,
    /// When the last pose arrived.
    pub last_odometry: Option<Instant>,
    /// The e-stop is latched (`/garvey/estop` true until a false arrives).
    pub estop: bool,
    /// Counters.
    pub counters: BridgeCounters,
    /// Why the bridge is forcing a stop right now, if it is.
    pub forced_stop: Option<&'static str>,
    /// The e-stop's heartbeat is configured and silent: the base is stopped as if the
    /// e-stop were pressed.
    pub estop_heartbeat_silent: bool,
    /// The newest `/map` not yet taken by the main loop (with `map_topic`).
    pub map: Option<OccupancyGrid>,
    /// What Nav2 last said of the goal (with `navigate_to_pose`).
    pub nav2: Option<ExternalNavProgress>,
    /// Nav2's newest velocity command (forward, turn) and when it arrived.
    pub nav2_velocity: Option<((f32, f32), Instant)>,
}

/// Written by the ECS side, published by the I/O thread.
#[derive(Debug, Default)]
pub struct Outbox {
    /// The governor's command and when the main loop handed it over.
    pub command: Option<((f32, f32), Instant)>,
    /// A pan-tilt target (pan, tilt) radians, to publish once.
    pub pan_tilt: Option<(f32, f32)>,
    /// Markers to publish once.
    pub markers: Option<MarkerArray>,
    /// Status JSON to publish once.
    pub status: Option<String>,
    /// The goal Nav2 should be navigating to now, with its id (with `navigate_to_pose`;
    /// `None` cancels the one under way).
    pub nav_goal: Option<(u64, Pose2)>,
}

/// State shared between the ECS side and the I/O thread.
#[derive(Debug)]
pub struct Shared {
    /// Received data.
    pub inbox: Mutex<Inbox>,
    /// Data to publish.
    pub outbox: Mutex<Outbox>,
    /// Signalled when a frame arrives.
    pub frame_ready: Condvar,
    /// Set to stop the threads.
    pub stop: AtomicBool,
    /// Process start, for mission time.
    pub start: Instant,
    /// ROS time at `start`, seconds since the epoch.
    pub epoch_s: f64,
    /// Set when the I/O thread left its loop without being asked to (a panic): nothing
    /// publishes cmd_vel any more.
    io_dead: AtomicBool,
    /// Fault injection for the bridge's fault tests: the I/O thread panics at its next
    /// cycle.
    fault_kill_io: AtomicBool,
}

impl Shared {
    /// The inbox, even if a thread panicked holding it (its data stays consistent: every
    /// write is a plain field store).
    pub fn lock_inbox(&self) -> std::sync::MutexGuard<'_, Inbox> {
        self.inbox.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The outbox, as [`Shared::lock_inbox`].
    pub fn lock_outbox(&self) -> std::sync::MutexGuard<'_, Outbox> {
        self.outbox.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// True once the I/O thread has died: the main loop must end the mission and the
    /// process publish zero from a fresh node ([`publish_zero_from_a_fresh_node`]).
    pub fn io_dead(&self) -> bool {
        self.io_dead.load(Ordering::SeqCst)
    }

    /// Makes the I/O thread panic at its next cycle, as a bug in it would (fault tests).
    pub fn kill_io_thread_for_fault_test(&self) {
        self.fault_kill_io.store(true, Ordering::SeqCst);
    }

    /// Blocks until a frame is waiting or `timeout` passes; true if one is.
    pub fn wait_for_frame(&self, timeout: Duration) -> bool {
        let inbox = self.lock_inbox();
        let (inbox, _) = self
            .frame_ready
            .wait_timeout_while(inbox, timeout, |i| i.frames.is_empty())
            .unwrap_or_else(|p| p.into_inner());
        !inbox.frames.is_empty()
    }
}

/// A running bridge. Dropping it stops its threads (and publishes a last zero command).
pub struct Bridge {
    /// The shared state.
    pub shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
}

impl Drop for Bridge {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// Counts bad input and warns at most once per interval per kind.
struct BadInputLog {
    interval: Duration,
    last_warn: HashMap<String, Instant>,
}

impl BadInputLog {
    fn report(&mut self, inbox: &mut Inbox, topic: &str, kind: &str, detail: &str) {
        let key = format!("{topic} {kind}");
        let n = {
            let c = inbox.counters.bad_input.entry(key.clone()).or_default();
            *c += 1;
            *c
        };
        let now = Instant::now();
        let due = self
            .last_warn
            .get(&key)
            .is_none_or(|t| now.duration_since(*t) >= self.interval);
        if due {
            self.last_warn.insert(key, now);
            tracing::warn!(topic, kind, count = n, "dropping bad input: {detail}");
        }
    }
}

struct Subscriptions {
    rgb: Vec<(String, Subscription<Image>)>,
    depth: Vec<(String, Subscription<Image>)>,
    camera_info: Vec<(String, Subscription<CameraInfo>)>,
    odom: Option<(String, Subscription<Odometry>)>,
    tf: Option<(String, Subscription<TFMessage>)>,
    estop: (String, Subscription<Bool>),
    map: Option<(String, Subscription<OccupancyGridMessage>)>,
    cmd_vel_nav: Option<(String, Subscription<Twist>)>,
}

struct Publishers {
    cmd_vel: Publisher<Twist>,
    pan_tilt_trajectory: Option<Publisher<JointTrajectory>>,
    pan_tilt_array: Option<Publisher<Float64MultiArray>>,
    markers: Publisher<MarkerArray>,
    status: Publisher<StringMsg>,
}

fn type_name<T: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(T::package(), T::short_name())
}

fn topic_name(full: &str) -> Result<Name, BridgeError> {
    Name::parse(full).map_err(|e| BridgeError::Config(format!("topic `{full}`: {e:?}")))
}

fn subscribe<T: RosMessage + 'static>(
    node: &mut Node,
    config: &Ros2Config,
    key: &str,
    name: &str,
) -> Result<(String, Subscription<T>), BridgeError> {
    let full = config.topics.expand(name);
    let qos = config.qos_of(key);
    let topic = node
        .create_topic(&topic_name(&full)?, type_name::<T>(), &qos)
        .map_err(|e| dds_err(format!("topic {full}"))(format!("{e:?}")))?;
    let sub = node
        .create_subscription::<T>(&topic, None)
        .map_err(|e| dds_err(format!("subscription {full}"))(format!("{e:?}")))?;
    Ok((full, sub))
}

fn advertise<T: RosMessage>(
    node: &mut Node,
    config: &Ros2Config,
    key: &str,
    name: &str,
) -> Result<Publisher<T>, BridgeError> {
    let full = config.topics.expand(name);
    let qos = config.qos_of(key);
    let topic = node
        .create_topic(&topic_name(&full)?, type_name::<T>(), &qos)
        .map_err(|e| dds_err(format!("topic {full}"))(format!("{e:?}")))?;
    node.create_publisher::<T>(&topic, None)
        .map_err(|e| dds_err(format!("publisher {full}"))(format!("{e:?}")))
}

fn now_epoch_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// A node named `name` on a participant of its own, on the configured domain and networks.
fn new_node(config: &Ros2Config, name: &str) -> Result<Node, BridgeError> {
    let mut builder = ros2_client::dds::rustdds::DomainParticipantBuilder::new(config.domain_id);
    if !config.networks.is_empty() {
        builder = builder.with_only_networks(config.networks.iter().copied());
    }
    let participant = builder
        .build()
        .map_err(|e| dds_err("DDS participant")(format!("{e:?}")))?;
    let context = Context::from_domain_participant(participant)
        .map_err(|e| dds_err("ROS 2 context")(format!("{e:?}")))?;
    let node_name = NodeName::new(&config.namespace, name)
        .map_err(|e| BridgeError::Config(format!("node name: {e:?}")))?;
    context
        .new_node(node_name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| dds_err("node")(format!("{e:?}")))
}

impl Bridge {
    /// Creates the participant, node, subscriptions and publishers and starts the threads;
    /// `limits` are the mission's, which the I/O thread's own clamp and ramp apply (held
    /// to the hard ceilings).
    pub fn start(config: &Ros2Config, limits: &SafetyLimits) -> Result<Self, BridgeError> {
        config.validate().map_err(BridgeError::Config)?;
        let mut node = new_node(config, &config.node_name)?;

        let t = &config.topics;
        let mut subs = Subscriptions {
            rgb: Vec::new(),
            depth: Vec::new(),
            camera_info: Vec::new(),
            odom: None,
            tf: None,
            estop: subscribe::<Bool>(&mut node, config, "estop", &t.estop)?,
            map: None,
            cmd_vel_nav: None,
        };
        let nav2 = if config.navigate_to_pose {
            subs.cmd_vel_nav = Some(subscribe(&mut node, config, "cmd_vel_nav", &t.cmd_vel_nav)?);
            let client = create_client(&mut node, config).map_err(|m| BridgeError::Dds {
                what: "the NavigateToPose client".into(),
                message: m,
            })?;
            Some(Nav2Goals::new(client, goal_frame(config)))
        } else {
            None
        };
        if config.map_topic {
            subs.map = Some(subscribe(&mut node, config, "map", &t.map)?);
        }
        for n in &t.rgb {
            subs.rgb
                .push(subscribe::<Image>(&mut node, config, "rgb", n)?);
        }
        for n in &t.depth {
            subs.depth
                .push(subscribe::<Image>(&mut node, config, "depth", n)?);
        }
        for n in &t.camera_info {
            subs.camera_info.push(subscribe::<CameraInfo>(
                &mut node,
                config,
                "camera_info",
                n,
            )?);
        }
        match config.pose_source {
            PoseSource::Odometry => {
                subs.odom = Some(subscribe::<Odometry>(&mut node, config, "odom", &t.odom)?)
            }
            PoseSource::Tf => {
                subs.tf = Some(subscribe::<TFMessage>(&mut node, config, "tf", &t.tf)?)
            }
        }
        let pubs = Publishers {
            cmd_vel: advertise::<Twist>(&mut node, config, "cmd_vel", &t.cmd_vel)?,
            pan_tilt_trajectory: match config.pan_tilt_message {
                PanTiltMessage::JointTrajectory => {
                    Some(advertise(&mut node, config, "pan_tilt", &t.pan_tilt)?)
                }
                PanTiltMessage::Float64MultiArray => None,
            },
            pan_tilt_array: match config.pan_tilt_message {
                PanTiltMessage::Float64MultiArray => {
                    Some(advertise(&mut node, config, "pan_tilt", &t.pan_tilt)?)
                }
                PanTiltMessage::JointTrajectory => None,
            },
            markers: advertise::<MarkerArray>(&mut node, config, "markers", &t.markers)?,
            status: advertise::<StringMsg>(&mut node, config, "status", &t.status)?,
        };
        let spinner = node
            .spinner()
            .map_err(|e| dds_err("spinner")(format!("{e:?}")))?;

        let shared = Arc::new(Shared {
            inbox: Mutex::new(Inbox::default()),
            outbox: Mutex::new(Outbox::default()),
            frame_ready: Condvar::new(),
            stop: AtomicBool::new(false),
            start: Instant::now(),
            epoch_s: now_epoch_s(),
            io_dead: AtomicBool::new(false),
            fault_kill_io: AtomicBool::new(false),
        });
        let mut threads = Vec::new();
        // The spinner runs discovery for as long as the process lives; it is detached,
        // and the node it serves lives in the I/O thread.
        std::thread::Builder::new()
            .name("garvey-ros2-spin".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    tracing::error!("ros2 spinner stopped: {e:?}");
                }
            })
            .map_err(|e| dds_err("spinner thread")(e.to_string()))?;
        let io_shared = shared.clone();
        let io_config = config.clone();
        let limits = *limits;
        threads.push(
            std::thread::Builder::new()
                .name("garvey-ros2-io".into())
                .spawn(move || io_loop(node, subs, pubs, nav2, io_shared, io_config, limits))
                .map_err(|e| dds_err("I/O thread")(e.to_string()))?,
        );
        Ok(Self { shared, threads })
    }
}

/// Takes what is waiting on a subscription (at most 64 messages a cycle, so a flood cannot
/// hold the thread), counting the ones that do not deserialize.
fn take_all<T: DeserializeOwned + 'static>(
    sub: &Subscription<T>,
    topic: &str,
    log: &mut BadInputLog,
    shared: &Shared,
) -> Vec<T> {
    let mut taken = Vec::new();
    for _ in 0..64 {
        match sub.take() {
            Ok(Some((msg, _info))) => taken.push(msg),
            Ok(None) => break,
            Err(e) => {
                let mut inbox = shared.lock_inbox();
                log.report(&mut inbox, topic, "cdr", &format!("{e:?}"));
            }
        }
    }
    taken
}

/// Takes everything waiting on a subscription and hands each message to `each`; what it
/// refuses is counted as bad input.
fn drain<T: DeserializeOwned + 'static>(
    sub: &Subscription<T>,
    topic: &str,
    log: &mut BadInputLog,
    shared: &Shared,
    mut each: impl FnMut(T) -> Result<(), Refusal>,
) {
    for msg in take_all(sub, topic, log, shared) {
        if let Err((kind, detail)) = each(msg) {
            let mut inbox = shared.lock_inbox();
            log.report(&mut inbox, topic, kind, &detail);
        }
    }
}

/// Why a message is dropped: the kind of bad input (counted per topic) and a detail.
type Refusal = (&'static str, String);

/// The pose and (forward speed, turn rate) of an odometry message, or why it is refused:
/// a NaN or infinite pose (or one that overflows f32) is "pose", such a twist is "twist".
/// Either way the message is dropped whole, so nothing non-finite reaches the pose the
/// governor and the planner read.
fn pose_of_odometry(o: &Odometry) -> Result<(Pose2, (f32, f32)), Refusal> {
    let p = &o.pose.pose;
    let pose = Pose2::new(
        p.position.x as f32,
        p.position.y as f32,
        p.orientation.yaw() as f32,
    );
    if !pose.is_finite() {
        return Err((
            "pose",
            format!(
                "non-finite pose (x {}, y {}, yaw {})",
                p.position.x,
                p.position.y,
                p.orientation.yaw()
            ),
        ));
    }
    let t = &o.twist.twist;
    let v = (t.linear.x as f32, t.angular.z as f32);
    if !(v.0.is_finite() && v.1.is_finite()) {
        return Err((
            "twist",
            format!(
                "non-finite twist (linear.x {}, angular.z {})",
                t.linear.x, t.angular.z
            ),
        ));
    }
    Ok((pose, v))
}

/// Images of one topic decoded per cycle at most: the newest RGB and depth pair, and one
/// more in case the newest of the other topic has not arrived yet.
const IMAGES_DECODED_PER_CYCLE: usize = 2;

/// How often, and how far apart, the I/O thread publishes its last zero when it stops.
const FINAL_ZERO_REPEATS: u32 = 10;
const FINAL_ZERO_SPACING: Duration = Duration::from_millis(20);

/// What the I/O thread keeps from one cycle to the next.
struct IoState {
    log: BadInputLog,
    pairer: FramePairer,
    tf_tree: TfTree,
    timeout: Duration,
    repeat: Duration,
    estop_heartbeat: Option<Duration>,
    last_estop_message: Option<Instant>,
    limiter: OutputLimiter,
    /// The governor's command and whether it was forced to zero, as last published.
    last_want: Option<((f32, f32), bool)>,
    last_published: Option<Instant>,
    was_forcing: bool,
}

/// Marks the I/O thread dead if it leaves its loop for any reason but a requested stop
/// (a panic included: this runs while unwinding).
struct IoExitGuard(Arc<Shared>);

impl Drop for IoExitGuard {
    fn drop(&mut self) {
        if !self.0.stop.load(Ordering::SeqCst) {
            self.0.io_dead.store(true, Ordering::SeqCst);
            tracing::error!("the ROS 2 bridge's I/O thread died: cmd_vel is no longer published");
        }
    }
}

fn io_loop(
    node: Node,
    subs: Subscriptions,
    pubs: Publishers,
    mut nav2: Option<Nav2Goals>,
    shared: Arc<Shared>,
    config: Ros2Config,
    limits: SafetyLimits,
) {
    let _node = node; // keeps the node (and its entities) alive
    let _guard = IoExitGuard(shared.clone());
    let mut st = IoState {
        log: BadInputLog {
            interval: seconds(config.warn_interval_s),
            last_warn: HashMap::new(),
        },
        pairer: FramePairer::new(config.pair_tolerance_s, 8),
        tf_tree: TfTree::default(),
        timeout: seconds(config.sensor_timeout_s),
        repeat: seconds(1.0 / config.cmd_vel_rate_hz),
        estop_heartbeat: config.estop_heartbeat_s.map(seconds),
        last_estop_message: None,
        limiter: OutputLimiter::new(&limits),
        last_want: None,
        last_published: None,
        was_forcing: false,
    };
    while !shared.stop.load(Ordering::SeqCst) {
        if shared.fault_kill_io.load(Ordering::SeqCst) {
            panic!("fault injection: the I/O thread was killed");
        }
        // Stops first: the e-stop and the pose are small; images wait their turn.
        take_estop(&subs, &shared, &mut st);
        take_poses(&subs, &shared, &mut st, &config);
        let now = Instant::now();
        let forced = decide_stop(&shared, &mut st, &config, now);
        publish_cmd_vel(&pubs, &shared, &mut st, forced, now);
        if let Some(nav2) = nav2.as_mut() {
            // A forced stop cancels Nav2's goal in the same cycle as the zero.
            nav2_cycle(nav2, &subs, &shared, &mut st, forced.is_some());
        }
        if take_frames(&subs, &shared, &mut st, &config) {
            shared.frame_ready.notify_all();
        }
        take_map(&subs, &shared, &mut st);
        publish_extras(&pubs, &shared, &config);
        std::thread::sleep(Duration::from_millis(2));
    }
    // Leaving: zero, a few times, so the base does not keep the last command even if one
    // sample is lost.
    for _ in 0..FINAL_ZERO_REPEATS {
        let _ = pubs.cmd_vel.publish(Twist::default());
        std::thread::sleep(FINAL_ZERO_SPACING);
    }
}

/// The e-stop messages of this cycle: the newest decides, and any message is a heartbeat.
fn take_estop(subs: &Subscriptions, shared: &Shared, st: &mut IoState) {
    let (topic, sub) = &subs.estop;
    let Some(latest) = take_all(sub, topic, &mut st.log, shared)
        .last()
        .map(|b: &Bool| b.data)
    else {
        return;
    };
    st.last_estop_message = Some(Instant::now());
    let mut inbox = shared.lock_inbox();
    if latest && !inbox.estop {
        tracing::warn!("emergency stop latched by {topic}");
    } else if !latest && inbox.estop {
        tracing::info!("emergency stop released");
    }
    inbox.estop = latest;
}

/// Odometry or TF of this cycle: the newest pose goes to the inbox.
fn take_poses(subs: &Subscriptions, shared: &Shared, st: &mut IoState, config: &Ros2Config) {
    let mut poses = Vec::new();
    if let Some((topic, sub)) = &subs.odom {
        drain(sub, topic, &mut st.log, shared, |o: Odometry| {
            poses.push(pose_of_odometry(&o)?);
            Ok(())
        });
    }
    if let Some((topic, sub)) = &subs.tf {
        let mut updated = false;
        let tf_tree = &mut st.tf_tree;
        drain(sub, topic, &mut st.log, shared, |tf: TFMessage| {
            updated = true;
            match tf_tree.insert_message(&tf) {
                0 => Ok(()),
                n => Err((
                    "pose",
                    format!("{n} non-finite or self-referencing transforms"),
                )),
            }
        });
        // The pose along the chain (map -> odom -> base_link with AMCL), once per batch of
        // messages; a chain that does not connect yet gives none.
        let looked_up = updated
            .then(|| st.tf_tree.lookup(&config.tf_parent, &config.tf_child))
            .flatten();
        if let Some(pose) = looked_up {
            poses.push((pose, (0.0, 0.0)));
        }
    }
    if let Some((pose, velocity)) = poses.last().copied() {
        let now = Instant::now();
        let mut inbox = shared.lock_inbox();
        inbox.pose = Some(PoseSample {
            pose,
            velocity,
            received: now,
        });
        inbox.last_odometry = Some(now);
    }
}

/// Whether the bridge must force zero now, and why; noted in the inbox and the log.
fn decide_stop(
    shared: &Shared,
    st: &mut IoState,
    config: &Ros2Config,
    now: Instant,
) -> Option<&'static str> {
    let command_age = shared
        .lock_outbox()
        .command
        .map(|(_, t)| now.saturating_duration_since(t));
    let age = |t: Option<Instant>| t.map(|t| now.saturating_duration_since(t));
    let mut inbox = shared.lock_inbox();
    let forced = forced_stop(&StopInputs {
        shutdown: stop_requested(),
        estop_latched: inbox.estop,
        estop_age: age(st.last_estop_message),
        estop_heartbeat: st.estop_heartbeat,
        camera_age: age(inbox.last_camera),
        odometry_age: age(inbox.last_odometry),
        command_age,
        timeout: st.timeout,
    });
    inbox.forced_stop = forced;
    inbox.estop_heartbeat_silent = forced == Some("estop_heartbeat_silent");
    if forced.is_some() && !st.was_forcing {
        inbox.counters.forced_stops += 1;
        drop(inbox);
        warn_forced(forced.unwrap_or_default(), st, config);
    }
    st.was_forcing = forced.is_some();
    forced
}

fn warn_forced(reason: &str, st: &IoState, config: &Ros2Config) {
    tracing::warn!(reason, "bridge forcing zero velocity");
    if reason == "odometry_silent" && config.pose_source == PoseSource::Tf {
        tracing::warn!(
            "no pose: /tf does not connect `{}` to `{}` ({})",
            config.tf_parent,
            config.tf_child,
            if st.tf_tree.is_empty() {
                "no transform received at all"
            } else {
                "the chain is broken; is AMCL or the odometry publishing?"
            }
        );
    }
}

/// cmd_vel: the governor's command through the limiter, or zero when forced; published
/// when it changes and repeated at `cmd_vel_rate_hz` otherwise.
fn publish_cmd_vel(
    pubs: &Publishers,
    shared: &Shared,
    st: &mut IoState,
    forced: Option<&'static str>,
    now: Instant,
) {
    let command = shared
        .lock_outbox()
        .command
        .map(|(c, _)| c)
        .unwrap_or((0.0, 0.0));
    let want = (command, forced.is_some());
    let due = st.last_want != Some(want)
        || st
            .last_published
            .is_none_or(|t| now.saturating_duration_since(t) >= st.repeat);
    if !due {
        return;
    }
    let (v, w) = st.limiter.next(command, forced.is_some(), now);
    match pubs.cmd_vel.publish(Twist::planar(v as f64, w as f64)) {
        Ok(()) => {
            st.last_want = Some(want);
            st.last_published = Some(now);
            shared.lock_inbox().counters.cmd_vel_published += 1;
        }
        Err(e) => tracing::warn!("cmd_vel publish failed: {e:?}"),
    }
}

/// Nav2's velocity in, the goal the main loop wants out (cancelled when `forced`), and
/// what Nav2 said of it into the inbox.
fn nav2_cycle(
    nav2: &mut Nav2Goals,
    subs: &Subscriptions,
    shared: &Shared,
    st: &mut IoState,
    forced: bool,
) {
    if let Some((topic, sub)) = &subs.cmd_vel_nav {
        let mut newest = None;
        drain(sub, topic, &mut st.log, shared, |t: Twist| {
            let (v, w) = (t.linear.x as f32, t.angular.z as f32);
            if !(v.is_finite() && w.is_finite()) {
                return Err(("twist", format!("non-finite velocity ({v}, {w})")));
            }
            newest = Some((v, w));
            Ok(())
        });
        if let Some(vw) = newest {
            shared.lock_inbox().nav2_velocity = Some((vw, Instant::now()));
        }
    }
    let wants = shared.lock_outbox().nav_goal;
    let (progress, events) = nav2.cycle(wants, forced);
    let mut inbox = shared.lock_inbox();
    inbox.nav2 = progress;
    inbox.counters.nav2_goals_sent += events.sent as u64;
    inbox.counters.nav2_goals_canceled += events.canceled as u64;
}

/// Camera info, then the newest images of each topic, paired into frames for the main
/// loop; older queued images are dropped undecoded (counted). True if a frame was added.
fn take_frames(
    subs: &Subscriptions,
    shared: &Shared,
    st: &mut IoState,
    config: &Ros2Config,
) -> bool {
    // camera_info first, so a frame arriving with it uses it.
    for (topic, sub) in &subs.camera_info {
        let pairer = &mut st.pairer;
        drain(sub, topic, &mut st.log, shared, |info: CameraInfo| {
            let k = intrinsics(&info).map_err(|e| (e.kind(), e.to_string()))?;
            pairer.set_intrinsics(k);
            Ok(())
        });
    }
    let (mut results, rgb_stale) =
        pair_newest(&subs.rgb, shared, st, decode_rgb, |p, rgb| p.push_rgb(rgb));
    let (depth_results, depth_stale) =
        pair_newest(&subs.depth, shared, st, decode_depth, |p, d| {
            p.push_depth(d)
        });
    results.extend(depth_results);
    let stale = rgb_stale + depth_stale;
    let now = Instant::now();
    let mut inbox = shared.lock_inbox();
    inbox.counters.images_stale += stale as u64;
    inbox.counters.images_unpaired = st.pairer.stats.unpaired;
    let mut got_frame = false;
    for (topic, r) in results {
        match r {
            Ok(frame) => {
                got_frame = true;
                inbox.last_camera = Some(now);
                inbox.counters.frames += 1;
                inbox.frames.push_back(ReceivedFrame {
                    frame,
                    received: now,
                });
                while inbox.frames.len() > config.frame_queue.max(1) {
                    inbox.frames.pop_front();
                    inbox.counters.frames_dropped_queue += 1;
                }
            }
            Err(e) => st.log.report(&mut inbox, topic, e.kind(), &e.to_string()),
        }
    }
    got_frame
}

/// What pairing gave this cycle, by topic.
type Paired<'a> = Vec<(&'a str, Result<PairedFrame, FrameError>)>;

/// The newest images of each topic, decoded by `decode` and handed to the pairer by `push`:
/// the frames that completed, and how many older images were dropped undecoded.
fn pair_newest<'a, T>(
    topics: &'a [(String, Subscription<Image>)],
    shared: &Shared,
    st: &mut IoState,
    decode: impl Fn(&Image) -> Result<T, FrameError>,
    push: impl Fn(&mut FramePairer, T) -> Option<Result<PairedFrame, FrameError>>,
) -> (Paired<'a>, usize) {
    let mut results = Vec::new();
    let mut stale = 0;
    for (topic, sub) in topics {
        let (images, dropped) = newest(
            take_all(sub, topic, &mut st.log, shared),
            IMAGES_DECODED_PER_CYCLE,
        );
        stale += dropped;
        for img in images {
            match decode(&img) {
                Ok(decoded) => {
                    results.extend(push(&mut st.pairer, decoded).map(|r| (topic.as_str(), r)))
                }
                Err(e) => st
                    .log
                    .report(&mut shared.lock_inbox(), topic, e.kind(), &e.to_string()),
            }
        }
    }
    (results, stale)
}

/// The newest `/map` of this cycle, checked, for the main loop to segment.
fn take_map(subs: &Subscriptions, shared: &Shared, st: &mut IoState) {
    let Some((topic, sub)) = &subs.map else {
        return;
    };
    let Some(message) = take_all(sub, topic, &mut st.log, shared).pop() else {
        return;
    };
    let grid = grid_of_message(&message);
    let mut inbox = shared.lock_inbox();
    match grid {
        Ok(grid) => {
            inbox.counters.maps_received += 1;
            tracing::info!(
                width = grid.width,
                height = grid.height,
                resolution_m = grid.resolution_m,
                "map received on {topic}"
            );
            inbox.map = Some(grid);
        }
        Err(e) => st.log.report(&mut inbox, topic, "map", &e),
    }
}

/// Pan-tilt targets, markers and status the main loop left, each published once.
fn publish_extras(pubs: &Publishers, shared: &Shared, config: &Ros2Config) {
    let (pan_tilt, markers, status) = {
        let mut out = shared.lock_outbox();
        (out.pan_tilt.take(), out.markers.take(), out.status.take())
    };
    if let Some((pan, tilt)) = pan_tilt {
        publish_pan_tilt(pubs, config, pan, tilt);
    }
    if let Some(m) = markers
        && let Err(e) = pubs.markers.publish(m)
    {
        tracing::debug!("markers publish failed: {e:?}");
    }
    if let Some(s) = status
        && let Err(e) = pubs.status.publish(StringMsg { data: s })
    {
        tracing::debug!("status publish failed: {e:?}");
    }
}

/// Publishes zero velocity from a participant of its own, for when the bridge's I/O thread
/// has died and its publisher with it: every `FINAL_ZERO_SPACING` for `duration`, so the
/// base hears it as soon as it has matched the new publisher (samples sent before that
/// are lost on a volatile topic).
pub fn publish_zero_from_a_fresh_node(
    config: &Ros2Config,
    duration: Duration,
) -> Result<(), BridgeError> {
    let mut node = new_node(config, &format!("{}_stop", config.node_name))?;
    let cmd_vel = advertise::<Twist>(&mut node, config, "cmd_vel", &config.topics.cmd_vel)?;
    let spinner = node
        .spinner()
        .map_err(|e| dds_err("spinner")(format!("{e:?}")))?;
    std::thread::Builder::new()
        .name("garvey-ros2-stop-spin".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .map_err(|e| dds_err("spinner thread")(e.to_string()))?;
    let end = Instant::now() + duration;
    let mut sent = 0u32;
    while Instant::now() < end {
        match cmd_vel.publish(Twist::default()) {
            Ok(()) => sent += 1,
            Err(e) => tracing::debug!("zero from the fresh node: {e:?}"),
        }
        std::thread::sleep(FINAL_ZERO_SPACING);
    }
    if sent == 0 {
        return Err(dds_err("cmd_vel publish")(
            "no zero could be published".into(),
        ));
    }
    Ok(())
}

fn publish_pan_tilt(pubs: &Publishers, config: &Ros2Config, pan: f32, tilt: f32) {
    if let Some(p) = &pubs.pan_tilt_trajectory {
        let move_s = config.pan_tilt_move_s;
        let msg = JointTrajectory {
            header: msgs::Header::default(),
            joint_names: config.pan_tilt_joints.to_vec(),
            points: vec![JointTrajectoryPoint {
                positions: vec![pan as f64, tilt as f64],
                time_from_start: msgs::Duration {
                    sec: move_s.floor() as i32,
                    nanosec: (move_s.fract() * 1e9) as u32,
                },
                ..JointTrajectoryPoint::default()
            }],
        };
        if let Err(e) = p.publish(msg) {
            tracing::debug!("pan-tilt publish failed: {e:?}");
        }
    }
    if let Some(p) = &pubs.pan_tilt_array {
        let msg = Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "pan_tilt".into(),
                    size: 2,
                    stride: 2,
                }],
                data_offset: 0,
            },
            data: vec![pan as f64, tilt as f64],
        };
        if let Err(e) = p.publish(msg) {
            tracing::debug!("pan-tilt publish failed: {e:?}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn odometry(x: f64, yaw: f64, v: f64, w: f64) -> Odometry {
        let mut o = Odometry::default();
        o.pose.pose.position.x = x;
        o.pose.pose.orientation = garvey_ros_msgs::msgs::Quaternion::from_yaw(yaw);
        o.twist.twist.linear.x = v;
        o.twist.twist.angular.z = w;
        o
    }

    #[test]
    fn odometry_with_a_non_finite_pose_or_twist_is_refused() {
        let (pose, v) = pose_of_odometry(&odometry(1.5, 0.25, 0.4, -0.1)).unwrap();
        assert!((pose.x - 1.5).abs() < 1e-6 && (pose.yaw - 0.25).abs() < 1e-6);
        assert_eq!(v, (0.4, -0.1));
        for (o, kind) in [
            (odometry(f64::NAN, 0.0, 0.0, 0.0), "pose"),
            (odometry(f64::INFINITY, 0.0, 0.0, 0.0), "pose"),
            (odometry(1e300, 0.0, 0.0, 0.0), "pose"), // finite f64, infinite f32
            (odometry(0.0, f64::NAN, 0.0, 0.0), "pose"),
            (odometry(0.0, 0.0, f64::NAN, 0.0), "twist"),
            (odometry(0.0, 0.0, 0.0, f64::NEG_INFINITY), "twist"),
            (odometry(0.0, 0.0, 1e300, 0.0), "twist"),
        ] {
            let (k, detail) = pose_of_odometry(&o).unwrap_err();
            assert_eq!(k, kind, "{detail}");
            assert!(
                detail.starts_with(&format!("non-finite {kind}")),
                "{detail}"
            );
        }
    }

    #[test]
    fn seconds_never_panic() {
        assert_eq!(seconds(0.5), Duration::from_millis(500));
        assert_eq!(seconds(f64::NAN), Duration::ZERO);
        assert_eq!(seconds(-1.0), Duration::ZERO);
        assert_eq!(seconds(1e300), Duration::MAX);
        assert_eq!(seconds(f64::INFINITY), Duration::MAX);
    }
}
