//! Nav2's `NavigateToPose` action, from the bridge's I/O thread (`navigate_to_pose =
//! true`): the goal the main loop wants (core's `ExternalNavGoal`) is sent when its id
//! changes and cancelled when it is withdrawn or the bridge forces a stop (e-stop, a
//! silent sensor, a stalled loop, a signal); the goal response, feedback and result
//! become core's `ExternalNavProgress`. Nav2's velocity does not reach the base from
//! here: it comes in on `cmd_vel_nav` and goes out on `cmd_vel` through the governor
//! and the bridge's own limiter, like every other command.

use crate::config::{PoseSource, Ros2Config};
use garvey_core::ecs::{ExternalGoalState, ExternalNavProgress};
use garvey_core::frames::Pose2;
use garvey_ros_msgs::msgs::{Duration as RosDuration, Header, Point, Pose, Quaternion, Time};
use ros2_client::action::{ActionClientQosPolicies, GoalId, GoalStatusEnum};
use ros2_client::{ActionClient, ActionTypeName, Message, Name, Node, RmwRequestId};
use serde::{Deserialize, Serialize};

/// geometry_msgs/PoseStamped.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Frame and stamp.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// nav2_msgs/action/NavigateToPose goal (Humble to Jazzy).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseGoal {
    /// Where to.
    pub pose: PoseStamped,
    /// Behaviour tree file; empty is Nav2's default.
    pub behavior_tree: String,
}
impl Message for NavigateToPoseGoal {}

/// nav2_msgs/action/NavigateToPose feedback.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct NavigateToPoseFeedback {
    /// Where the robot is.
    pub current_pose: PoseStamped,
    /// Time since the goal started.
    pub navigation_time: RosDuration,
    /// Nav2's estimate of the time left.
    pub estimated_time_remaining: RosDuration,
    /// Recoveries so far.
    pub number_of_recoveries: i16,
    /// Metres left.
    pub distance_remaining: f32,
}
impl Message for NavigateToPoseFeedback {}

/// The result is read as nothing: Humble's is `std_msgs/Empty`, Jazzy's an error code and
/// message, and the status that comes with it says how the goal ended.
pub type NavigateToPoseResult = ();

/// The client type.
pub type NavigateToPoseClient =
    ActionClient<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>;

/// Creates the action client on `topics.navigate_to_pose` (reliable, as Nav2's server).
pub fn create_client(node: &mut Node, config: &Ros2Config) -> Result<NavigateToPoseClient, String> {
    let full = config.topics.expand(&config.topics.navigate_to_pose);
    let name = Name::parse(&full).map_err(|e| format!("action `{full}`: {e:?}"))?;
    let reliable = crate::config::TopicQos::default_for("navigate_to_pose").profile();
    let status = crate::config::TopicQos::default_for("map").profile();
    let qos = ActionClientQosPolicies {
        goal_service: reliable.clone(),
        result_service: reliable.clone(),
        cancel_service: reliable.clone(),
        feedback_subscription: reliable,
        status_subscription: status,
    };
    node.create_action_client(
        config.service_mapping.mapping(),
        &name,
        &ActionTypeName::new("nav2_msgs", "NavigateToPose"),
        qos,
    )
    .map_err(|e| format!("action client {full}: {e:?}"))
}

/// The frame goals are given in: the pose's own (`tf_parent` with TF, `odom` otherwise).
pub fn goal_frame(config: &Ros2Config) -> String {
    match config.pose_source {
        PoseSource::Tf => config.tf_parent.clone(),
        PoseSource::Odometry => "odom".into(),
    }
}

/// A planar pose as a goal in `frame` (stamp zero: Nav2 takes the latest transform).
pub fn goal_of(pose: Pose2, frame: &str) -> NavigateToPoseGoal {
    NavigateToPoseGoal {
        pose: PoseStamped {
            header: Header {
                stamp: Time::default(),
                frame_id: frame.into(),
            },
            pose: Pose {
                position: Point {
                    x: pose.x as f64,
                    y: pose.y as f64,
                    z: 0.0,
                },
                orientation: Quaternion::from_yaw(pose.yaw as f64),
            },
        },
        behavior_tree: String::new(),
    }
}

/// The goal under way and what is known of it.
#[derive(Debug, Clone)]
struct Current {
    /// garvey's id of the goal (the planner's route id).
    id: u64,
    /// The action's id of it.
    goal_id: GoalId,
    /// The send-goal request, until its response is read.
    goal_request: Option<RmwRequestId>,
    /// The get-result request, once accepted and until the result is read.
    result_request: Option<RmwRequestId>,
    /// Where it stands.
    state: ExternalGoalState,
    /// Metres left, from the last feedback.
    remaining_m: Option<f32>,
}

/// What one cycle did, for the counters and the log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CycleEvents {
    /// A goal was sent.
    pub sent: bool,
    /// A goal was cancelled.
    pub canceled: bool,
}

/// The client's goal bookkeeping across I/O cycles.
pub struct Nav2Goals {
    client: NavigateToPoseClient,
    frame: String,
    current: Option<Current>,
    /// The last goal's final word, reported until another goal is sent.
    last: Option<ExternalNavProgress>,
    /// A cancel request not yet answered (answers are drained, not read).
    cancel_request: Option<RmwRequestId>,
    /// The id the last goal was sent for, and whether a forced stop cancelled it: the
    /// same id is sent again only then, once the stop is over.
    sent_id: Option<(u64, bool)>,
}

impl Nav2Goals {
    /// Bookkeeping around `client`, goals in `frame`.
    pub fn new(client: NavigateToPoseClient, frame: String) -> Self {
        Self {
            client,
            frame,
            current: None,
            last: None,
            cancel_request: None,
            sent_id: None,
        }
    }

    /// One I/O cycle: the goal the main loop `wants` (withdrawn when `forced`), then what
    /// the server said. Returns the progress to report and what was done.
    pub fn cycle(
        &mut self,
        wants: Option<(u64, Pose2)>,
        forced: bool,
    ) -> (Option<ExternalNavProgress>, CycleEvents) {
        let mut events = CycleEvents::default();
        let wants = if forced { None } else { wants };
        if let Some(cur) = &self.current
            && wants.is_none_or(|(id, _)| id != cur.id)
        {
            self.cancel_current(forced);
            events.canceled = true;
        }
        if let Some((id, pose)) = wants
            && self.current.is_none()
            && self
                .sent_id
                .is_none_or(|(sent, stopped)| sent != id || stopped)
        {
            events.sent = self.send(id, pose);
        }
        self.poll();
        (self.progress(), events)
    }

    fn send(&mut self, id: u64, pose: Pose2) -> bool {
        match self.client.send_goal(goal_of(pose, &self.frame)) {
            Ok((request, goal_id)) => {
                tracing::info!(
                    id,
                    x = pose.x,
                    y = pose.y,
                    yaw = pose.yaw,
                    "NavigateToPose goal sent"
                );
                self.current = Some(Current {
                    id,
                    goal_id,
                    goal_request: Some(request),
                    result_request: None,
                    state: ExternalGoalState::Sent,
                    remaining_m: None,
                });
                self.sent_id = Some((id, false));
                true
            }
            Err(e) => {
                tracing::warn!("NavigateToPose goal not sent: {e:?}");
                false
            }
        }
    }

    fn cancel_current(&mut self, by_stop: bool) {
        let Some(cur) = self.current.take() else {
            return;
        };
        match self.client.cancel_goal(cur.goal_id) {
            Ok(request) => self.cancel_request = Some(request),
            Err(e) => tracing::warn!("NavigateToPose cancel not sent: {e:?}"),
        }
        tracing::info!(id = cur.id, by_stop, "NavigateToPose goal cancelled");
        if by_stop && let Some((_, stopped)) = self.sent_id.as_mut() {
            *stopped = true;
        }
        self.last = Some(ExternalNavProgress {
            id: cur.id,
            state: ExternalGoalState::Canceled,
            distance_remaining_m: cur.remaining_m,
        });
    }

    /// Goal response, feedback and result of the goal under way.
    fn poll(&mut self) {
        if let Some(request) = self.cancel_request
            && !matches!(self.client.receive_cancel_response(request), Ok(None))
        {
            self.cancel_request = None;
        }
        let Some(cur) = self.current.as_mut() else {
            return;
        };
        if let Some(request) = cur.goal_request
            && let Ok(Some(response)) = self.client.receive_goal_response(request)
        {
            cur.goal_request = None;
            if response.accepted {
                cur.state = ExternalGoalState::Active;
                cur.result_request = self.client.request_result(cur.goal_id).ok();
            } else {
                tracing::warn!(id = cur.id, "NavigateToPose goal rejected");
                cur.state = ExternalGoalState::Rejected;
            }
        }
        while let Ok(Some(feedback)) = self.client.receive_feedback(cur.goal_id) {
            cur.remaining_m = Some(feedback.distance_remaining);
        }
        if let Some(request) = cur.result_request
            && let Ok(Some((status, ()))) = self.client.receive_result(request)
        {
            cur.result_request = None;
            cur.state = match status {
                GoalStatusEnum::Succeeded => ExternalGoalState::Succeeded,
                GoalStatusEnum::Canceled => ExternalGoalState::Canceled,
                _ => ExternalGoalState::Aborted,
            };
            tracing::info!(id = cur.id, ?status, "NavigateToPose goal ended");
        }
        if matches!(
            cur.state,
            ExternalGoalState::Succeeded
                | ExternalGoalState::Aborted
                | ExternalGoalState::Rejected
                | ExternalGoalState::Canceled
        ) {
            let done = self.current.take().expect("matched above");
            self.last = Some(ExternalNavProgress {
                id: done.id,
                state: done.state,
                distance_remaining_m: done.remaining_m,
            });
        }
    }

    fn progress(&self) -> Option<ExternalNavProgress> {
        match &self.current {
            Some(cur) => Some(ExternalNavProgress {
                id: cur.id,
                state: cur.state,
                distance_remaining_m: cur.remaining_m,
            }),
            None => self.last,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_goal_carries_the_pose_and_heading_in_the_pose_frame() {
        let g = goal_of(Pose2::new(1.5, -2.0, std::f32::consts::FRAC_PI_2), "map");
        assert_eq!(g.pose.header.frame_id, "map");
        assert_eq!(
            (g.pose.pose.position.x, g.pose.pose.position.y),
            (1.5, -2.0)
        );
        let q = g.pose.pose.orientation;
        assert!(
            (q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6,
            "{q:?}"
        );
        assert!(
            (q.w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6,
            "{q:?}"
        );
        let config = Ros2Config::default();
        assert_eq!(goal_frame(&config), "odom");
        let tf = Ros2Config {
            pose_source: PoseSource::Tf,
            ..Ros2Config::default()
        };
        assert_eq!(goal_frame(&tf), tf.tf_parent);
    }
}
