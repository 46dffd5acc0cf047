//! The bridge's `NavigateToPose` client against a stand-in Nav2 action server
//! (ros2-client's `ActionServer`, on a participant of its own in this process, loopback),
//! with a ZED-like camera and odometry published by the test so that no sensor watchdog
//! fires. The server answers as Jazzy's Nav2 does (a result with an error code and
//! message, which the bridge reads past).
//!
//! Checked: a goal goes out at the pose the main loop asked for, in the pose's frame;
//! acceptance, feedback and the result come back as core's `ExternalNavProgress`; Nav2's
//! velocity on `cmd_vel_nav` comes back for the governor (a NaN one is counted as bad
//! input and passed over); a new goal id is a new goal; and
//! the e-stop cancels the goal under way while `cmd_vel` goes to zero.

use garvey_core::ecs::{CameraIntrinsics, ExternalGoalState};
use garvey_core::frames::Pose2;
use garvey_core::safety::SafetyLimits;
use garvey_ros_msgs::image::{camera_info, depth_image, rgb_image};
use garvey_ros_msgs::msgs::{Bool, Header, Odometry, RosMessage, Time, Twist};
use garvey_ros2::Ros2Config;
use garvey_ros2::bridge::Bridge;
use garvey_ros2::nav2_client::{NavigateToPoseFeedback, NavigateToPoseGoal};
use ros2_client::action::{
    ActionServerQosPolicies, GetResultResponse, GoalStatusEnum, SendGoalResponse,
};
use ros2_client::{
    ActionTypeName, Context, Message, MessageTypeName, Name, Node, NodeName, NodeOptions,
    Publisher, QosProfile,
};
use serde::{Deserialize, Serialize};
use std::net::Ipv4Addr;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Jazzy's NavigateToPose result.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct JazzyResult {
    error_code: u16,
    error_msg: String,
}
impl Message for JazzyResult {}

fn node(domain: u16, name: &str) -> Node {
    let participant = ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain)
        .with_only_networks([Ipv4Addr::LOCALHOST])
        .build()
        .unwrap();
    Context::from_domain_participant(participant)
        .unwrap()
        .new_node(
            NodeName::new("/", name).unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap()
}

fn publisher<T: RosMessage>(node: &mut Node, name: &str, qos: &QosProfile) -> Publisher<T> {
    let topic = node
        .create_topic(
            &Name::parse(name).unwrap(),
            MessageTypeName::new(T::package(), T::short_name()),
            qos,
        )
        .unwrap();
    node.create_publisher(&topic, None).unwrap()
}

fn epoch_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

/// The camera and the base, as the bridge expects them.
struct Sensors {
    rgb: Publisher<garvey_ros_msgs::msgs::Image>,
    depth: Publisher<garvey_ros_msgs::msgs::Image>,
    info: Publisher<garvey_ros_msgs::msgs::CameraInfo>,
    odom: Publisher<Odometry>,
}

impl Sensors {
    fn new(node: &mut Node, config: &Ros2Config) -> Self {
        let t = &config.topics;
        Self {
            rgb: publisher(node, &t.expand(&t.rgb[0]), &config.qos_of("rgb")),
            depth: publisher(node, &t.expand(&t.depth[0]), &config.qos_of("depth")),
            info: publisher(
                node,
                &t.expand(&t.camera_info[0]),
                &config.qos_of("camera_info"),
            ),
            odom: publisher(node, &t.odom, &config.qos_of("odom")),
        }
    }

    fn publish(&self) {
        let header = Header {
            stamp: Time::from_secs_f64(epoch_s()),
            frame_id: "zed_left_camera_optical_frame".into(),
        };
        let k = CameraIntrinsics::zed2_like(32, 24);
        let _ = self.info.publish(camera_info(header.clone(), &k));
        let _ = self
            .rgb
            .publish(rgb_image(header.clone(), 32, 24, &[90; 32 * 24 * 3]));
        let _ = self
            .depth
            .publish(depth_image(header.clone(), 32, 24, &[2.0; 32 * 24]));
        let mut odom = Odometry {
            header: Header {
                frame_id: "odom".into(),
                ..header
            },
            child_frame_id: "base_link".into(),
            ..Odometry::default()
        };
        odom.pose.pose.orientation.w = 1.0;
        let _ = self.odom.publish(odom);
    }
}

#[test]
fn a_route_goes_to_nav2_as_a_goal_and_the_estop_cancels_it_with_a_zero() {
    let domain = 200 + (std::process::id() % 30) as u16;
    let config = Ros2Config {
        domain_id: domain,
        networks: vec![Ipv4Addr::LOCALHOST],
        navigate_to_pose: true,
        ..Ros2Config::default()
    };
    let bridge = Bridge::start(&config, &SafetyLimits::default()).unwrap();
    let shared = bridge.shared.clone();

    let mut n = node(domain, "nav2_standin");
    let reliable = config.qos_of("cmd_vel");
    let server = n
        .create_action_server::<NavigateToPoseGoal, JazzyResult, NavigateToPoseFeedback>(
            ros2_client::ServiceMapping::Enhanced,
            &Name::parse("/navigate_to_pose").unwrap(),
            &ActionTypeName::new("nav2_msgs", "NavigateToPose"),
            ActionServerQosPolicies {
                goal_service: reliable.clone(),
                result_service: reliable.clone(),
                cancel_service: reliable.clone(),
                feedback_publisher: reliable.clone(),
                status_publisher: config.qos_of("map"),
            },
        )
        .unwrap();
    let sensors = Sensors::new(&mut n, &config);
    let estop = publisher::<Bool>(&mut n, &config.topics.estop, &config.qos_of("estop"));
    let cmd_vel_nav = publisher::<Twist>(&mut n, &config.topics.cmd_vel_nav, &reliable);
    let cmd_vel_topic = n
        .create_topic(
            &Name::parse(&config.topics.cmd_vel).unwrap(),
            MessageTypeName::new(Twist::package(), Twist::short_name()),
            &reliable,
        )
        .unwrap();
    let cmd_vel = n
        .create_subscription::<Twist>(&cmd_vel_topic, None)
        .unwrap();
    let spinner = n.spinner().unwrap();
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));

    let goal_pose = Pose2::new(2.0, 1.0, 0.5);
    let mut phase = 0;
    let mut goals = Vec::new();
    let mut result_requests = Vec::new();
    let mut estop_at = None;
    let mut cancelled_after = None;
    let mut zero_after = None;
    let start = Instant::now();
    let mut last_sensors = start - Duration::from_secs(1);
    while start.elapsed() < Duration::from_secs(20) && phase < 5 {
        let now = Instant::now();
        if now - last_sensors > Duration::from_millis(60) {
            sensors.publish();
            if phase == 0 {
                // Bad input, counted and passed over.
                let _ = cmd_vel_nav.publish(Twist::planar(f64::NAN, 0.0));
            }
            let _ = cmd_vel_nav.publish(Twist::planar(0.3, 0.05));
            last_sensors = now;
        }
        {
            // The main loop: alive (a fresh command), and the goal it wants.
            let mut out = shared.lock_outbox();
            out.command = Some(((0.0, 0.0), now));
            out.nav_goal = Some((if phase < 3 { 1 } else { 2 }, goal_pose));
        }
        // The stand-in server: accept every goal, ask for its result, feed back 1.25 m.
        while let Ok(Some((request, goal))) = server.receive_goal() {
            goals.push(goal.goal.clone());
            server
                .send_goal_response(
                    request,
                    SendGoalResponse {
                        accepted: true,
                        stamp: ros2_client::builtin_interfaces::Time::ZERO,
                    },
                )
                .unwrap();
            let _ = server.send_feedback(
                goal.goal_id,
                NavigateToPoseFeedback {
                    distance_remaining: 1.25,
                    ..Default::default()
                },
            );
        }
        while let Ok(Some((request, _))) = server.receive_result_request() {
            result_requests.push(request);
        }
        let (progress, velocity, counters) = {
            let inbox = shared.lock_inbox();
            (inbox.nav2, inbox.nav2_velocity, inbox.counters.clone())
        };
        match phase {
            // Goal 1 accepted, its feedback and Nav2's velocity back in the inbox.
            0 if progress.is_some_and(|p| {
                p.id == 1
                    && p.state == ExternalGoalState::Active
                    && p.distance_remaining_m == Some(1.25)
            }) && velocity.is_some_and(|(v, _)| (v.0 - 0.3).abs() < 1e-6)
                && !result_requests.is_empty() =>
            {
                phase = 1;
            }
            // Nav2 reaches it.
            1 => {
                let request = result_requests.remove(0);
                server
                    .send_result(
                        request,
                        GetResultResponse {
                            status: GoalStatusEnum::Succeeded,
                            result: JazzyResult::default(),
                        },
                    )
                    .unwrap();
                phase = 2;
            }
            2 if progress.is_some_and(|p| p.id == 1 && p.state == ExternalGoalState::Succeeded) => {
                assert_eq!(
                    counters.nav2_goals_sent, 1,
                    "a finished goal is not sent again"
                );
                phase = 3;
            }
            // A new route: goal 2, accepted; then the e-stop.
            3 if progress.is_some_and(|p| p.id == 2 && p.state == ExternalGoalState::Active) => {
                estop.publish(Bool { data: true }).unwrap();
                estop_at = Some(Instant::now());
                while cmd_vel.take().ok().flatten().is_some() {}
                phase = 4;
            }
            4 => {
                if let Ok(Some(_)) = server.receive_cancel_request() {
                    cancelled_after.get_or_insert(estop_at.unwrap().elapsed());
                }
                while let Ok(Some((t, _))) = cmd_vel.take() {
                    if t.linear.x == 0.0 && t.angular.z == 0.0 {
                        zero_after.get_or_insert(estop_at.unwrap().elapsed());
                    }
                }
                if cancelled_after.is_some() && zero_after.is_some() {
                    phase = 5;
                }
            }
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(
        phase,
        5,
        "stuck in phase {phase}: {:?}",
        shared.lock_inbox().nav2
    );
    // Both goals at the pose asked for, in the odometry frame.
    assert_eq!(goals.len(), 2, "{goals:?}");
    let g = &goals[0];
    assert_eq!(g.pose.header.frame_id, "odom");
    assert_eq!((g.pose.pose.position.x, g.pose.pose.position.y), (2.0, 1.0));
    assert!((g.pose.pose.orientation.z - 0.25f64.sin()).abs() < 1e-6);
    let (cancelled, zero) = (cancelled_after.unwrap(), zero_after.unwrap());
    assert!(
        cancelled < Duration::from_millis(500),
        "cancel {cancelled:?} after the e-stop"
    );
    assert!(
        zero < Duration::from_millis(500),
        "zero {zero:?} after the e-stop"
    );
    let inbox = shared.lock_inbox();
    let p = inbox.nav2.unwrap();
    assert_eq!((p.id, p.state), (2, ExternalGoalState::Canceled));
    assert_eq!(inbox.counters.nav2_goals_sent, 2);
    assert_eq!(inbox.counters.nav2_goals_canceled, 1);
    assert_eq!(inbox.forced_stop, Some("emergency_stop"));
    assert!(
        inbox.counters.bad_input.contains_key("/cmd_vel_nav twist"),
        "{:?}",
        inbox.counters.bad_input
    );
    drop(inbox);
    eprintln!("e-stop: cancel after {cancelled:?}, zero after {zero:?}");
}
