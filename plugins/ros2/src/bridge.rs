//! The DDS side of the bridge: one ROS 2 node on its own threads.
//!
//! A spinner thread runs ros2-client's discovery; an I/O thread takes messages off the
//! subscriptions, checks and decodes them, pairs RGB with depth, and keeps the newest
//! pose and the sensor freshness in an [`Inbox`] the ECS side reads each tick. The same
//! thread publishes what the ECS side leaves in the [`Outbox`].
//!
//! Safety does not depend on the main loop: the I/O thread itself publishes a zero
//! `cmd_vel` when the camera or odometry has been silent longer than the timeout, when
//! the e-stop is latched, or when the main loop has not handed it a command within the
//! timeout (a stalled loop). Otherwise it repeats the governor's last `SafeDriveCommand`
//! — the only velocity it ever publishes.

use crate::config::{PanTiltMessage, PoseSource, Ros2Config};
use garvey_core::frames::Pose2;
use garvey_ros_msgs::image::{FrameError, decode_depth, decode_rgb, intrinsics};
use garvey_ros_msgs::msgs::RosMessage;
use garvey_ros_msgs::msgs::{
    self, Bool, CameraInfo, Float64MultiArray, Image, JointTrajectory, JointTrajectoryPoint,
    MarkerArray, MultiArrayDimension, MultiArrayLayout, Odometry, StringMsg, TFMessage, Twist,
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
}

impl Shared {
    /// Blocks until a frame is waiting or `timeout` passes; true if one is.
    pub fn wait_for_frame(&self, timeout: Duration) -> bool {
        let inbox = self.inbox.lock().unwrap_or_else(|p| p.into_inner());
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

impl Bridge {
    /// Creates the participant, node, subscriptions and publishers and starts the threads.
    pub fn start(config: &Ros2Config) -> Result<Self, BridgeError> {
        config.validate().map_err(BridgeError::Config)?;
        let mut builder =
            ros2_client::dds::rustdds::DomainParticipantBuilder::new(config.domain_id);
        if !config.networks.is_empty() {
            builder = builder.with_only_networks(config.networks.iter().copied());
        }
        let participant = builder
            .build()
            .map_err(|e| dds_err("DDS participant")(format!("{e:?}")))?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| dds_err("ROS 2 context")(format!("{e:?}")))?;
        let node_name = NodeName::new(&config.namespace, &config.node_name)
            .map_err(|e| BridgeError::Config(format!("node name: {e:?}")))?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| dds_err("node")(format!("{e:?}")))?;

        let t = &config.topics;
        let mut subs = Subscriptions {
            rgb: Vec::new(),
            depth: Vec::new(),
            camera_info: Vec::new(),
            odom: None,
            tf: None,
            estop: subscribe::<Bool>(&mut node, config, "estop", &t.estop)?,
        };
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
        threads.push(
            std::thread::Builder::new()
                .name("garvey-ros2-io".into())
                .spawn(move || io_loop(node, subs, pubs, io_shared, io_config))
                .map_err(|e| dds_err("I/O thread")(e.to_string()))?,
        );
        Ok(Self { shared, threads })
    }
}

/// Takes everything waiting on a subscription.
fn drain<T: DeserializeOwned + 'static>(
    sub: &Subscription<T>,
    topic: &str,
    log: &mut BadInputLog,
    shared: &Shared,
    mut each: impl FnMut(T) -> Result<(), (&'static str, String)>,
) {
    for _ in 0..64 {
        match sub.take() {
            Ok(Some((msg, _info))) => {
                if let Err((kind, detail)) = each(msg) {
                    let mut inbox = shared.inbox.lock().unwrap_or_else(|p| p.into_inner());
                    log.report(&mut inbox, topic, kind, &detail);
                }
            }
            Ok(None) => break,
            Err(e) => {
                let mut inbox = shared.inbox.lock().unwrap_or_else(|p| p.into_inner());
                log.report(&mut inbox, topic, "cdr", &format!("{e:?}"));
            }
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

fn io_loop(
    node: Node,
    subs: Subscriptions,
    pubs: Publishers,
    shared: Arc<Shared>,
    config: Ros2Config,
) {
    let _node = node; // keeps the node (and its entities) alive
    let mut log = BadInputLog {
        interval: seconds(config.warn_interval_s),
        last_warn: HashMap::new(),
    };
    let mut pairer = FramePairer::new(config.pair_tolerance_s, 8);
    let mut tf_tree = TfTree::default();
    let timeout = seconds(config.sensor_timeout_s);
    let repeat = seconds(1.0 / config.cmd_vel_rate_hz);
    let mut last_sent: Option<((f32, f32), Instant)> = None;
    let mut was_forcing = false;
    while !shared.stop.load(Ordering::SeqCst) {
        let mut got_frame = false;
        // camera_info first, so a frame arriving with it uses it.
        for (topic, sub) in &subs.camera_info {
            drain(
                sub,
                topic,
                &mut log,
                &shared,
                |info: CameraInfo| match intrinsics(&info) {
                    Ok(k) => {
                        pairer.set_intrinsics(k);
                        Ok(())
                    }
                    Err(e) => Err((e.kind(), e.to_string())),
                },
            );
        }
        let mut results: Vec<(String, Result<PairedFrame, FrameError>)> = Vec::new();
        for (topic, sub) in &subs.rgb {
            drain(
                sub,
                topic,
                &mut log,
                &shared,
                |img: Image| match decode_rgb(&img) {
                    Ok(rgb) => {
                        if let Some(r) = pairer.push_rgb(rgb) {
                            results.push((topic.clone(), r));
                        }
                        Ok(())
                    }
                    Err(e) => Err((e.kind(), e.to_string())),
                },
            );
        }
        for (topic, sub) in &subs.depth {
            drain(
                sub,
                topic,
                &mut log,
                &shared,
                |img: Image| match decode_depth(&img) {
                    Ok(d) => {
                        if let Some(r) = pairer.push_depth(d) {
                            results.push((topic.clone(), r));
                        }
                        Ok(())
                    }
                    Err(e) => Err((e.kind(), e.to_string())),
                },
            );
        }
        let mut poses = Vec::new();
        if let Some((topic, sub)) = &subs.odom {
            drain(sub, topic, &mut log, &shared, |o: Odometry| {
                poses.push(pose_of_odometry(&o)?);
                Ok(())
            });
        }
        if let Some((topic, sub)) = &subs.tf {
            let mut updated = false;
            drain(sub, topic, &mut log, &shared, |tf: TFMessage| {
                updated = true;
                match tf_tree.insert_message(&tf) {
                    0 => Ok(()),
                    n => Err((
                        "pose",
                        format!("{n} non-finite or self-referencing transforms"),
                    )),
                }
            });
            // The pose along the chain (map -> odom -> base_link with AMCL), once per
            // batch of messages; a chain that does not connect yet gives none.
            let looked_up = updated
                .then(|| tf_tree.lookup(&config.tf_parent, &config.tf_child))
                .flatten();
            if let Some(pose) = looked_up {
                poses.push((pose, (0.0, 0.0)));
            }
        }
        let mut estops = Vec::new();
        drain(
            &subs.estop.1,
            &subs.estop.0,
            &mut log,
            &shared,
            |b: Bool| {
                estops.push(b.data);
                Ok(())
            },
        );

        let now = Instant::now();
        let forced = {
            let mut inbox = shared.inbox.lock().unwrap_or_else(|p| p.into_inner());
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
                    Err(e) => log.report(&mut inbox, &topic, e.kind(), &e.to_string()),
                }
            }
            inbox.counters.images_unpaired = pairer.stats.unpaired;
            if let Some((pose, velocity)) = poses.last().copied() {
                inbox.pose = Some(PoseSample {
                    pose,
                    velocity,
                    received: now,
                });
                inbox.last_odometry = Some(now);
            }
            if let Some(e) = estops.last() {
                if *e && !inbox.estop {
                    tracing::warn!("emergency stop latched by {}", subs.estop.0);
                } else if !*e && inbox.estop {
                    tracing::info!("emergency stop released");
                }
                inbox.estop = *e;
            }
            let silent = |t: Option<Instant>| t.is_none_or(|t| now.duration_since(t) > timeout);
            let command_age = shared
                .outbox
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .command
                .map(|(_, t)| now.duration_since(t));
            let forced = if inbox.estop {
                Some("emergency_stop")
            } else if silent(inbox.last_camera) {
                Some("camera_silent")
            } else if silent(inbox.last_odometry) {
                Some("odometry_silent")
            } else if command_age.is_none_or(|a| a > timeout) {
                Some("main_loop_silent")
            } else {
                None
            };
            inbox.forced_stop = forced;
            forced
        };
        if got_frame {
            shared.frame_ready.notify_all();
        }

        // cmd_vel: the governor's command, or zero when the bridge must stop the base.
        let (command, pan_tilt, markers, status) = {
            let mut out = shared.outbox.lock().unwrap_or_else(|p| p.into_inner());
            (
                out.command.map(|(c, _)| c),
                out.pan_tilt.take(),
                out.markers.take(),
                out.status.take(),
            )
        };
        let want = match forced {
            Some(_) => (0.0, 0.0),
            None => command.unwrap_or((0.0, 0.0)),
        };
        if forced.is_some() && !was_forcing {
            tracing::warn!(
                reason = forced.unwrap_or_default(),
                "bridge forcing zero velocity"
            );
            if forced == Some("odometry_silent") && config.pose_source == PoseSource::Tf {
                tracing::warn!(
                    "no pose: /tf does not connect `{}` to `{}` ({})",
                    config.tf_parent,
                    config.tf_child,
                    if tf_tree.is_empty() {
                        "no transform received at all"
                    } else {
                        "the chain is broken; is AMCL or the odometry publishing?"
                    }
                );
            }
            shared
                .inbox
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .counters
                .forced_stops += 1;
        }
        was_forcing = forced.is_some();
        let due = match last_sent {
            None => true,
            Some((c, t)) => c != want || now.duration_since(t) >= repeat,
        };
        if due {
            let twist = Twist::planar(want.0 as f64, want.1 as f64);
            match pubs.cmd_vel.publish(twist) {
                Ok(()) => {
                    last_sent = Some((want, now));
                    shared
                        .inbox
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .counters
                        .cmd_vel_published += 1;
                }
                Err(e) => tracing::warn!("cmd_vel publish failed: {e:?}"),
            }
        }
        if let Some((pan, tilt)) = pan_tilt {
            publish_pan_tilt(&pubs, &config, pan, tilt);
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
        std::thread::sleep(Duration::from_millis(2));
    }
    // Leaving: a last zero so the base does not keep the last command.
    let _ = pubs.cmd_vel.publish(Twist::default());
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
