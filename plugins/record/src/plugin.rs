//! [`RecordPlugin`]: records garvey's world each tick into an MCAP file, in `Stage::Record`.
//!
//! The system only copies what changed this tick into a snapshot and hands it to a writer
//! thread through a bounded channel, so encoding and compression run beside the mission
//! instead of inside its tick. A full channel blocks the tick (nothing is dropped).
//! The file is finalised when the App is dropped, when [`RecordSink::finish`] is called,
//! and as soon as a signal is seen (see [`install_ctrl_c_handler`]).

use crate::error::RecordError;
use crate::writer::{McapRecorder, RecorderOptions};
use bevy_ecs::prelude::*;
use garvey_core::ecs::{
    DetectedObject, FrameCaptured, LatestFrame, MissionClock, PanTiltState, RgbdFrame, Robot,
    RobotPose, Room, SceneBelief,
};
use garvey_core::frames::{Pose2, RigidTransform};
use garvey_core::safety::SafeDriveCommand;
use garvey_core::taxonomy::Taxonomy;
use garvey_core::{App, CoreError, Plugin, PluginRegistry, Stage};
use garvey_ros_msgs::image::{camera_info, depth_image, rgb_image};
use garvey_ros_msgs::msgs::{
    Header, Odometry, Point, Pose, Quaternion, TFMessage, Time, Transform, TransformStamped, Twist,
    Vector3,
};
use garvey_ros_msgs::scene::{self, ObjectView, RoomView};
use serde::Deserialize;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

pub use garvey_core::shutdown::{request_stop, stop_requested};

/// How long a second signal leaves the process to publish its last zero and finalise its
/// recordings before it exits anyway (status 130), seconds.
pub const SECOND_SIGNAL_GRACE_S: f64 = 2.0;

/// Installs a handler (once per process) of SIGINT (Ctrl-C), SIGTERM and SIGHUP: the first
/// signal asks every loop that checks [`stop_requested`] to stop, the ROS 2 bridge to
/// force zero velocity, and recorders to finalise their files. A second one gives that
/// [`SECOND_SIGNAL_GRACE_S`] to finish, then exits with status 130: a hung main loop
/// cannot keep the process alive, and a healthy one still ends cleanly.
pub fn install_ctrl_c_handler() {
    static INSTALLED: AtomicBool = AtomicBool::new(false);
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return;
    }
    let r = ctrlc::set_handler(|| {
        if request_stop() {
            eprintln!(
                "stopping: exiting in {SECOND_SIGNAL_GRACE_S} s if the recording is not closed by then"
            );
            std::thread::sleep(std::time::Duration::from_secs_f64(SECOND_SIGNAL_GRACE_S));
            std::process::exit(130);
        }
        eprintln!("stopping: zero velocity, closing the recording (signal again to quit)");
    });
    if let Err(e) = r {
        tracing::warn!("no signal handler (SIGINT, SIGTERM, SIGHUP): {e}");
    }
}

/// Topic names of a recording.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordTopics {
    /// RGB image (rgb8).
    pub rgb: String,
    /// Depth image (32FC1 metres).
    pub depth: String,
    /// camera_info of both.
    pub camera_info: String,
    /// Robot pose as nav_msgs/Odometry.
    pub odom: String,
    /// TF: map -> base_link -> camera_link -> camera optical.
    pub tf: String,
    /// The governor's command as geometry_msgs/Twist.
    pub cmd_vel: String,
    /// Objects and room beliefs as visualization_msgs/MarkerArray.
    pub markers: String,
    /// The same as foxglove_msgs/msg/SceneUpdate (Foxglove's 3D scene).
    pub scene: String,
}

impl Default for RecordTopics {
    fn default() -> Self {
        // ZED2 names, so `garvey replay` reads our recordings with its defaults.
        Self {
            rgb: "/zed/zed_node/rgb/color/rect/image".into(),
            depth: "/zed/zed_node/depth/depth_registered".into(),
            camera_info: "/zed/zed_node/rgb/color/rect/camera_info".into(),
            odom: "/odom".into(),
            tf: "/tf".into(),
            cmd_vel: "/cmd_vel".into(),
            markers: "/garvey/markers".into(),
            scene: "/garvey/scene".into(),
        }
    }
}

/// Settings of `[plugins.record] use = "mcap"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecordConfig {
    /// Output file. Required (the CLI's `--record FILE` sets it).
    pub path: Option<PathBuf>,
    /// Compression and chunking.
    pub options: RecorderOptions,
    /// Record camera images (the bulk of a file).
    pub images: bool,
    /// Record every n-th frame's images (1 = all).
    pub image_every_n: u32,
    /// Topic names.
    pub topics: RecordTopics,
    /// Frame of poses, markers and the scene.
    pub map_frame: String,
    /// Offset added to mission time for log times, seconds (the ROS bridge sets wall
    /// time here; simulations start at 0).
    pub epoch_s: f64,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            path: None,
            options: RecorderOptions::default(),
            images: true,
            image_every_n: 1,
            topics: RecordTopics::default(),
            map_frame: "map".into(),
            epoch_s: 0.0,
        }
    }
}

/// Records the world into an MCAP file.
pub struct RecordPlugin {
    config: RecordConfig,
}

impl RecordPlugin {
    /// The name in logs and mission files.
    pub const NAME: &'static str = "mcap";

    /// A recorder with these settings.
    pub fn new(config: RecordConfig) -> Self {
        Self { config }
    }

    /// A recorder with default settings writing `path` (for `--record FILE`).
    pub fn to_file(path: impl Into<PathBuf>) -> Self {
        Self::new(RecordConfig {
            path: Some(path.into()),
            ..RecordConfig::default()
        })
    }
}

/// Registers `record = "mcap"`.
pub fn register(registry: &mut PluginRegistry) {
    registry.register("record", RecordPlugin::NAME, |s| {
        let config: RecordConfig = s.parse()?;
        if config.path.is_none() {
            return Err(CoreError::Invalid {
                origin: format!("{} [plugins.{}]", s.origin, s.role),
                message: "the mcap recorder needs `path = \"run.mcap\"` (or --record FILE)".into(),
            });
        }
        Ok(Box::new(RecordPlugin::new(config)))
    });
}

impl Plugin for RecordPlugin {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn build(&self, app: &mut App) -> Result<(), CoreError> {
        let path = self.config.path.clone().ok_or_else(|| CoreError::Plugin {
            plugin: Self::NAME.into(),
            message: "no output path".into(),
        })?;
        let sink = RecordSink::start(path, self.config.clone()).map_err(|e| CoreError::Plugin {
            plugin: Self::NAME.into(),
            message: e.to_string(),
        })?;
        app.insert_resource(sink)
            .add_systems(Stage::Record, record_system);
        Ok(())
    }
}

/// What one tick hands to the writer thread.
#[derive(Debug, Clone)]
struct TickSnapshot {
    stamp: Time,
    frame: Option<RgbdFrame>,
    pose: Option<Pose2>,
    command: (f32, f32),
    objects: Vec<ObjectView>,
    rooms: Vec<RoomView>,
}

/// The recorder's handle in the world: the channel to the writer thread.
#[derive(Resource)]
pub struct RecordSink {
    tx: Option<SyncSender<TickSnapshot>>,
    worker: Option<JoinHandle<Result<u64, RecordError>>>,
    config: RecordConfig,
    frames_seen: u64,
    /// Messages written, once finished.
    pub messages_written: Option<u64>,
}

impl RecordSink {
    fn start(path: PathBuf, config: RecordConfig) -> Result<Self, RecordError> {
        let recorder = McapRecorder::create(&path, &config.options)?;
        let (tx, rx) = sync_channel::<TickSnapshot>(8);
        let worker_config = config.clone();
        let worker = std::thread::Builder::new()
            .name("garvey-record".into())
            .spawn(move || write_loop(recorder, rx, &worker_config))
            .map_err(|e| RecordError::Io { path, source: e })?;
        Ok(Self {
            tx: Some(tx),
            worker: Some(worker),
            config,
            frames_seen: 0,
            messages_written: None,
        })
    }

    /// Whether the file is still open.
    pub fn is_recording(&self) -> bool {
        self.tx.is_some()
    }

    /// Stops recording and finalises the file; returns the number of messages written.
    /// Later calls return the same number.
    pub fn finish(&mut self) -> Result<u64, RecordError> {
        self.tx = None;
        if let Some(worker) = self.worker.take() {
            let n = worker.join().map_err(|_| RecordError::Finished)??;
            self.messages_written = Some(n);
        }
        Ok(self.messages_written.unwrap_or(0))
    }
}

impl Drop for RecordSink {
    fn drop(&mut self) {
        if let Err(e) = self.finish() {
            tracing::error!("recording: {e}");
        }
    }
}

fn write_loop(
    mut rec: McapRecorder,
    rx: Receiver<TickSnapshot>,
    config: &RecordConfig,
) -> Result<u64, RecordError> {
    let mut first_error: Option<RecordError> = None;
    for snap in rx {
        if let Err(e) = write_snapshot(&mut rec, &snap, config) {
            tracing::error!(path = %rec.path().display(), "recording stopped: {e}");
            first_error = Some(e);
            break;
        }
    }
    rec.finish()?;
    match first_error {
        Some(e) => Err(e),
        None => Ok(rec.messages()),
    }
}

fn transform_msg(t: &RigidTransform) -> Transform {
    Transform {
        translation: Vector3 {
            x: t.translation.x as f64,
            y: t.translation.y as f64,
            z: t.translation.z as f64,
        },
        rotation: Quaternion::from_glam(t.rotation),
    }
}

fn write_snapshot(
    rec: &mut McapRecorder,
    snap: &TickSnapshot,
    config: &RecordConfig,
) -> Result<(), RecordError> {
    let t = &config.topics;
    let ns = snap.stamp.as_nanos();
    let map = config.map_frame.as_str();
    let header = |frame: &str| Header {
        stamp: snap.stamp,
        frame_id: frame.to_string(),
    };
    if let Some(frame) = &snap.frame {
        let k = &frame.intrinsics;
        let stamp = Time::from_secs_f64(config.epoch_s + frame.stamp_s);
        let optical = Header {
            stamp,
            frame_id: "camera_optical_frame".into(),
        };
        // camera_info first: a reader pairs the images with the intrinsics it has, so the
        // bag's first frame would otherwise be dropped ("depth intrinsics").
        rec.write_ros(&t.camera_info, ns, &camera_info(optical.clone(), k))?;
        rec.write_ros(
            &t.rgb,
            ns,
            &rgb_image(optical.clone(), k.width, k.height, &frame.rgb),
        )?;
        rec.write_ros(
            &t.depth,
            ns,
            &depth_image(optical, k.width, k.height, &frame.depth_m),
        )?;
        let f = &frame.frames;
        let base_from_link = f.map_from_base.inverse() * f.map_from_camera_link;
        let link_from_optical = f.map_from_camera_link.inverse() * f.map_from_optical();
        let tf = |parent: &str, child: &str, tr: &RigidTransform| TransformStamped {
            header: Header {
                stamp,
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: transform_msg(tr),
        };
        rec.write_ros(
            &t.tf,
            ns,
            &TFMessage {
                transforms: vec![
                    tf(map, "base_link", &f.map_from_base),
                    tf("base_link", "camera_link", &base_from_link),
                    tf("camera_link", "camera_optical_frame", &link_from_optical),
                ],
            },
        )?;
    }
    if let Some(pose) = snap.pose {
        let mut odom = Odometry {
            header: header(map),
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        odom.pose.pose = Pose {
            position: Point {
                x: pose.x as f64,
                y: pose.y as f64,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(pose.yaw as f64),
        };
        odom.twist.twist = Twist::planar(snap.command.0 as f64, snap.command.1 as f64);
        rec.write_ros(&t.odom, ns, &odom)?;
    }
    rec.write_ros(
        &t.cmd_vel,
        ns,
        &Twist::planar(snap.command.0 as f64, snap.command.1 as f64),
    )?;
    rec.write_ros(
        &t.markers,
        ns,
        &scene::marker_array(snap.stamp, map, &snap.objects, &snap.rooms),
    )?;
    rec.write_ros(
        &t.scene,
        ns,
        &scene::scene_update(snap.stamp, map, &snap.objects, &snap.rooms),
    )?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn record_system(
    clock: Res<MissionClock>,
    latest: Res<LatestFrame>,
    mut captured: MessageReader<FrameCaptured>,
    command: Res<SafeDriveCommand>,
    robots: Query<&RobotPose, With<Robot>>,
    poses: Query<&RobotPose>,
    _pan_tilt: Query<&PanTiltState>,
    objects: Query<&DetectedObject>,
    rooms: Query<(&Room, &SceneBelief)>,
    taxonomy: Res<Taxonomy>,
    mut sink: ResMut<RecordSink>,
) {
    let new_frame = captured.read().count() > 0;
    if stop_requested() && sink.is_recording() {
        match sink.finish() {
            Ok(n) => tracing::info!(messages = n, "recording finalised on a stop request"),
            Err(e) => tracing::error!("recording: {e}"),
        }
    }
    let Some(tx) = sink.tx.clone() else {
        return;
    };
    let mut frame = None;
    if new_frame && sink.config.images {
        let every = sink.config.image_every_n.max(1) as u64;
        if sink.frames_seen.is_multiple_of(every) {
            frame = latest.0.clone();
        }
        sink.frames_seen += 1;
    }
    let pose = robots
        .iter()
        .next()
        .or_else(|| poses.iter().next())
        .map(|p| p.0);
    let (objects, rooms) = scene::world_views(
        &taxonomy,
        objects.iter().cloned(),
        rooms.iter().map(|(r, b)| (r.clone(), b.clone())),
    );
    let snap = TickSnapshot {
        stamp: Time::from_secs_f64(sink.config.epoch_s + clock.time_s),
        frame,
        pose,
        command: (command.linear_mps(), command.angular_rps()),
        objects,
        rooms,
    };
    if tx.send(snap).is_err() {
        // The writer stopped on an error (already logged); finish to collect it.
        if let Err(e) = sink.finish() {
            tracing::error!("recording: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::{ReadEnd, read_messages};
    use garvey_core::ecs::CameraIntrinsics;
    use garvey_core::frames::{CameraFrames, CameraMount};
    use garvey_core::geometry::OrientedBox;
    use garvey_core::taxonomy::ObjectClassId;
    use std::collections::BTreeMap;

    fn sense(
        clock: Res<MissionClock>,
        mut latest: ResMut<LatestFrame>,
        mut w: MessageWriter<FrameCaptured>,
    ) {
        let k = CameraIntrinsics::zed2_like(8, 6);
        latest.0 = Some(RgbdFrame {
            stamp_s: clock.time_s,
            intrinsics: k,
            frames: CameraFrames::new(
                Pose2::new(1.0, 0.0, 0.5),
                &CameraMount::default(),
                0.2,
                -0.1,
            ),
            rgb: vec![100; 8 * 6 * 3],
            depth_m: vec![2.0; 8 * 6],
        });
        w.write(FrameCaptured {
            stamp_s: clock.time_s,
        });
    }

    #[test]
    fn records_a_mission_that_replay_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        {
            let mut app = App::new();
            app.world
                .spawn((Robot::default(), RobotPose(Pose2::new(1.0, 0.0, 0.5))));
            app.world.spawn(DetectedObject {
                id: garvey_core::ecs::ObjectId(3),
                class: ObjectClassId(0),
                bbox: OrientedBox::new(glam::Vec3::new(1.0, 1.0, 0.5), glam::Vec3::ONE, 0.0),
                confidence: 0.8,
                observations: 2,
                last_seen_s: 0.0,
                room: None,
            });
            app.add_systems(Stage::Sense, sense);
            app.add_plugin(RecordPlugin::to_file(&path)).unwrap();
            for _ in 0..10 {
                app.update();
            }
        } // dropping the App finalises the file
        let mut per_topic: BTreeMap<String, u32> = BTreeMap::new();
        let rep = read_messages(&path, |m| {
            *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
            true
        })
        .unwrap();
        assert_eq!(rep.end, ReadEnd::Complete);
        let t = RecordTopics::default();
        for topic in [
            &t.rgb,
            &t.depth,
            &t.camera_info,
            &t.odom,
            &t.tf,
            &t.cmd_vel,
            &t.markers,
            &t.scene,
        ] {
            assert_eq!(
                per_topic.get(topic.as_str()),
                Some(&10),
                "{topic}: {per_topic:?}"
            );
        }
    }

    #[test]
    fn registry_refuses_a_recorder_without_a_path() {
        let mut r = PluginRegistry::new();
        register(&mut r);
        let e = r
            .build(&garvey_core::plugin::PluginSettings::empty(
                "record", "mcap",
            ))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("path"), "{e}");
    }
}
