//! Nav2 driving, end to end: a planner's route goes through the navigation plugin
//! (`navigator = "nav2"`) and the ROS 2 bridge (`navigate_to_pose = true`) to a stand-in
//! Nav2 action server (ros2-client's `ActionServer`, on a participant of its own in this
//! process, loopback), with a ZED-like camera and odometry published by the test so that
//! no sensor watchdog fires. The server answers as Jazzy's Nav2 does (a result with an
//! error code and message, which the bridge reads past).
//!
//! Checked: a goal goes out at the route's end, in the pose's frame; acceptance, feedback
//! and the result reach the planner as `ExternalNavProgress` and `NavFeedback`; Nav2's
//! velocity on `cmd_vel_nav` comes out on `cmd_vel` through the safety governor (a NaN one
//! is counted as bad input and passed over); a new route is a new goal; the e-stop
//! cancels the goal under way while `cmd_vel` goes to zero; and once it is released the
//! goal is sent again.

use garvey_core::ecs::{
    CameraIntrinsics, ExternalGoalState, ExternalNavProgress, FollowRoute, Leg, MissionClock,
    NavCommand, NavFeedback, NavRequest, NavStatus, Route,
};
use garvey_core::frames::Pose2;
use garvey_core::prelude::*;
use garvey_navigation::{NavigationConfig, NavigationPlugin, Navigator};
use garvey_ros_msgs::image::{camera_info, depth_image, rgb_image};
use garvey_ros_msgs::msgs::{Bool, Header, Odometry, RosMessage, Time, Twist};
use garvey_ros2::nav2_client::{NavigateToPoseFeedback, NavigateToPoseGoal};
use garvey_ros2::plugin::BridgeLink;
use garvey_ros2::{Ros2Config, Ros2Plugin};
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

/// The route the stand-in planner asks to be driven: its id (a new one is a new route).
#[derive(Resource)]
struct PlannedRoute(u64);

/// A planner that wants one route, from the origin to (2, 1) facing 0.5 rad, every tick.
fn stand_in_planner(
    clock: Res<MissionClock>,
    route: Res<PlannedRoute>,
    mut request: ResMut<NavRequest>,
) {
    *request = NavRequest {
        stamp_s: clock.time_s,
        command: NavCommand::Follow(FollowRoute {
            id: route.0,
            route: Route {
                start: Pose2::new(0.0, 0.0, 0.0),
                legs: vec![
                    Leg::Drive {
                        to: glam::Vec2::new(2.0, 1.0),
                        reverse: false,
                    },
                    Leg::Turn { yaw: 0.5 },
                ],
                cost_s: 6.0,
            },
            guard_stops: true,
            give_up: false,
        }),
    };
}

/// The stand-in Nav2: accepts every goal, asks for its result, feeds back 1.25 m left.
struct StandIn {
    server: ros2_client::ActionServer<NavigateToPoseGoal, JazzyResult, NavigateToPoseFeedback>,
    goals: Vec<NavigateToPoseGoal>,
    result_requests: Vec<ros2_client::RmwRequestId>,
    /// The goal under way: its feedback goes out on every call, so that a feedback
    /// subscription that matches late still hears it.
    active: Option<ros2_client::action::GoalId>,
}

impl StandIn {
    fn serve(&mut self) {
        while let Ok(Some((request, goal))) = self.server.receive_goal() {
            self.goals.push(goal.goal.clone());
            self.server
                .send_goal_response(
                    request,
                    SendGoalResponse {
                        accepted: true,
                        stamp: ros2_client::builtin_interfaces::Time::ZERO,
                    },
                )
                .unwrap();
            self.active = Some(goal.goal_id);
        }
        if let Some(goal_id) = self.active {
            let _ = self.server.send_feedback(
                goal_id,
                NavigateToPoseFeedback {
                    distance_remaining: 1.25,
                    ..Default::default()
                },
            );
        }
        while let Ok(Some((request, _))) = self.server.receive_result_request() {
            self.result_requests.push(request);
        }
    }

    fn succeed_the_first(&mut self) {
        self.active = None;
        let request = self.result_requests.remove(0);
        self.server
            .send_result(
                request,
                GetResultResponse {
                    status: GoalStatusEnum::Succeeded,
                    result: JazzyResult::default(),
                },
            )
            .unwrap();
    }
}

#[test]
fn a_route_is_a_nav2_goal_its_velocity_goes_through_the_governor_and_the_estop_cancels_it() {
    let domain = 200 + (std::process::id() % 30) as u16;
    let config = Ros2Config {
        domain_id: domain,
        networks: vec![Ipv4Addr::LOCALHOST],
        navigate_to_pose: true,
        ..Ros2Config::default()
    };
    let mut app = App::new();
    app.add_plugin(Ros2Plugin::new(config.clone())).unwrap();
    app.add_plugin(NavigationPlugin {
        config: NavigationConfig {
            navigator: Navigator::Nav2,
            ..NavigationConfig::default()
        },
    })
    .unwrap();
    app.insert_resource(PlannedRoute(1));
    app.add_systems_in_set(PlannerSet, stand_in_planner);
    let shared = app.world.resource::<BridgeLink>().shared.clone();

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
    let mut nav2 = StandIn {
        server,
        goals: Vec::new(),
        result_requests: Vec::new(),
        active: None,
    };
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

    let mut phase = 0;
    let mut fastest = 0.0f64;
    let (mut estop_at, mut cancelled_after, mut zero_after) = (None, None, None);
    let start = Instant::now();
    let mut last_sensors = start - Duration::from_secs(1);
    while start.elapsed() < Duration::from_secs(30) && phase < 5 {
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
        // The main loop, at the camera's pace; the planner's route 2 from phase 3 on.
        app.world.resource_mut::<PlannedRoute>().0 = if phase < 3 { 1 } else { 2 };
        app.world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(30));
        app.update();
        nav2.serve();
        if phase < 4 {
            while let Ok(Some((t, _))) = cmd_vel.take() {
                fastest = fastest.max(t.linear.x);
            }
        }
        let progress = *app.world.resource::<ExternalNavProgress>();
        let feedback = *app.world.resource::<NavFeedback>();
        match phase {
            // Goal 1 accepted, 1.25 m left as the planner hears it, and Nav2's 0.3 m/s out
            // on cmd_vel once the governor's ramp allows.
            0 if progress.id == 1
                && progress.state == ExternalGoalState::Active
                && feedback.status == NavStatus::Driving
                && feedback.remaining_m == 1.25
                && fastest > 0.29
                && !nav2.result_requests.is_empty() =>
            {
                nav2.succeed_the_first();
                phase = 1;
            }
            1 if progress.id == 1 && progress.state == ExternalGoalState::Succeeded => {
                assert_eq!(feedback.status, NavStatus::Arrived);
                assert_eq!(nav2.goals.len(), 1, "a finished goal is not sent again");
                phase = 3;
            }
            // A new route is a new goal; once it is under way, the e-stop.
            3 if progress.id == 2 && progress.state == ExternalGoalState::Active => {
                estop.publish(Bool { data: true }).unwrap();
                estop_at = Some(Instant::now());
                while cmd_vel.take().ok().flatten().is_some() {}
                phase = 4;
            }
            4 => {
                if let Ok(Some(_)) = nav2.server.receive_cancel_request() {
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
    }
    assert_eq!(
        phase,
        5,
        "stuck in phase {phase}: {:?}, cmd_vel up to {fastest}",
        app.world.resource::<ExternalNavProgress>()
    );
    // Both goals at the route's end, in the odometry frame.
    assert_eq!(nav2.goals.len(), 2, "{:?}", nav2.goals);
    let g = &nav2.goals[0];
    assert_eq!(g.pose.header.frame_id, "odom");
    assert_eq!((g.pose.pose.position.x, g.pose.pose.position.y), (2.0, 1.0));
    assert!((g.pose.pose.orientation.z - 0.25f64.sin()).abs() < 1e-6);
    assert!(
        fastest <= 0.3 + 1e-6,
        "cmd_vel {fastest}: no faster than Nav2 asked"
    );
    let (cancelled, zero) = (cancelled_after.unwrap(), zero_after.unwrap());
    assert!(
        cancelled < Duration::from_millis(500),
        "cancel {cancelled:?} after the e-stop"
    );
    assert!(
        zero < Duration::from_millis(500),
        "zero {zero:?} after the e-stop"
    );
    // A few more ticks: the planner hears of the cancel.
    for _ in 0..5 {
        app.update();
        std::thread::sleep(Duration::from_millis(20));
    }
    let p = *app.world.resource::<ExternalNavProgress>();
    assert_eq!((p.id, p.state), (2, ExternalGoalState::Canceled));
    let inbox = shared.lock_inbox();
    assert_eq!(inbox.counters.nav2_goals_sent, 2);
    assert_eq!(inbox.counters.nav2_goals_canceled, 1);
    assert_eq!(inbox.forced_stop, Some("emergency_stop"));
    assert!(
        inbox.counters.bad_input.contains_key("/cmd_vel_nav twist"),
        "{:?}",
        inbox.counters.bad_input
    );
    drop(inbox);
    // Released: the route the planner still wants is sent again.
    estop.publish(Bool { data: false }).unwrap();
    let released = Instant::now();
    while nav2.goals.len() < 3 && released.elapsed() < Duration::from_secs(5) {
        sensors.publish();
        app.world
            .resource::<BridgeLink>()
            .wait_for_frame(Duration::from_millis(30));
        app.update();
        nav2.serve();
    }
    assert_eq!(
        nav2.goals.len(),
        3,
        "the stopped goal is sent again after the release"
    );
    eprintln!("e-stop: cancel after {cancelled:?}, zero after {zero:?}");
}
