//! The md5sum of every vendored MotoROS type and of every Debian type the project uses, as
//! rosrust computes them from the definitions it builds from, against the table of the shared
//! interface facts (`/work/shared/motoros-interface.md`). A wrong field, type, constant or
//! constant order changes the md5 and MotoROS / rospy / roscpp peers refuse the connection.

use rosrust::Message;

fn md5<T: Message>() -> String {
    T::md5sum()
}

#[test]
fn vendored_messages_match_the_shared_table() {
    use rosrust_msg::control_msgs::FollowJointTrajectoryFeedback;
    use rosrust_msg::industrial_msgs::{RobotMode, RobotStatus, ServiceReturnCode, TriState};
    use rosrust_msg::motoman_msgs::{DynamicJointPoint, DynamicJointTrajectory, DynamicJointsGroup};
    let table = [
        ("industrial_msgs/RobotMode", md5::<RobotMode>(), "24ac279e988b6b3db836e437e6ed1ba0"),
        ("industrial_msgs/TriState", md5::<TriState>(), "deb03829f3c2d0f1b647fa38d7087952"),
        ("industrial_msgs/ServiceReturnCode", md5::<ServiceReturnCode>(), "85a4e241266be66b1e1426b03083a412"),
        ("industrial_msgs/RobotStatus", md5::<RobotStatus>(), "b733cb45a38101840b75c4c0d6093d19"),
        (
            "control_msgs/FollowJointTrajectoryFeedback",
            md5::<FollowJointTrajectoryFeedback>(),
            "10817c60c2486ef6b33e97dcd87f4474",
        ),
        ("motoman_msgs/DynamicJointsGroup", md5::<DynamicJointsGroup>(), "fb56acaba1b90a9d7640af3e785681ca"),
        ("motoman_msgs/DynamicJointPoint", md5::<DynamicJointPoint>(), "f91ca86c2821b55c8430ab0088bfe5df"),
        ("motoman_msgs/DynamicJointTrajectory", md5::<DynamicJointTrajectory>(), "81bfbf2d02070fdef3a528bd72b49257"),
    ];
    for (name, got, want) in table {
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn vendored_services_match_the_shared_table() {
    use rosrust_msg::industrial_msgs::{CmdJointTrajectory, StopMotion};
    use rosrust_msg::motoman_msgs::{
        CmdJointTrajectoryEx, ReadGroupIO, ReadMRegister, ReadSingleIO, SelectTool, WriteGroupIO, WriteMRegister,
        WriteSingleIO,
    };
    let table = [
        ("industrial_msgs/CmdJointTrajectory", md5::<CmdJointTrajectory>(), "94fdf82abbbb1071bc31be1a2aea4fcd"),
        ("industrial_msgs/StopMotion", md5::<StopMotion>(), "50b1f38f75f5677e5692f3b3e7e1ea48"),
        ("motoman_msgs/CmdJointTrajectoryEx", md5::<CmdJointTrajectoryEx>(), "2c13063e3bd4783949860a7cb1a82ea9"),
        ("motoman_msgs/ReadSingleIO", md5::<ReadSingleIO>(), "46cc8843a2b05da36149122d04a523ad"),
        ("motoman_msgs/WriteSingleIO", md5::<WriteSingleIO>(), "615ffdbac96f4fdce6e76dce79d5f3b5"),
        // Computed by Debian's genmsg (genmsg.gentools.compute_md5) from motoman_msgs' definitions.
        ("motoman_msgs/SelectTool", md5::<SelectTool>(), "afb2fb884fcd9c28c81c82056d543156"),
        ("motoman_msgs/ReadGroupIO", md5::<ReadGroupIO>(), "03d3163d23ccb5ce5e6b4c3d424efed3"),
        ("motoman_msgs/WriteGroupIO", md5::<WriteGroupIO>(), "442d77ce292ab13600e884d7860398a9"),
        ("motoman_msgs/ReadMRegister", md5::<ReadMRegister>(), "a3d35ac86126c0934861b8c43f69c8b8"),
        ("motoman_msgs/WriteMRegister", md5::<WriteMRegister>(), "6b8bb3bb740ab645ad65c2abec91e614"),
    ];
    for (name, got, want) in table {
        assert_eq!(got, want, "{name}");
    }
}

#[test]
fn debian_types_used_match_the_shared_table() {
    use rosrust_msg::sensor_msgs::JointState;
    use rosrust_msg::std_msgs::Header;
    use rosrust_msg::std_srvs::Trigger;
    use rosrust_msg::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
    let table = [
        ("std_msgs/Header", md5::<Header>(), "2176decaecbce78abc3b96ef049fabed"),
        ("trajectory_msgs/JointTrajectory", md5::<JointTrajectory>(), "65b4f94a94d1ed67169da35a02f33d3f"),
        ("trajectory_msgs/JointTrajectoryPoint", md5::<JointTrajectoryPoint>(), "f3cd1e1c4d320c79d6985c904ae5dcd3"),
        ("sensor_msgs/JointState", md5::<JointState>(), "3066dcd76a6cfaef579bd0f34173e9fd"),
        ("std_srvs/Trigger", md5::<Trigger>(), "937c9679a518e3a18d831e57125ea522"),
    ];
    for (name, got, want) in table {
        assert_eq!(got, want, "{name}");
    }
}

/// Type names, as the connection header carries them.
#[test]
fn type_names_are_the_ros_ones() {
    assert_eq!(rosrust_msg::industrial_msgs::RobotStatus::msg_type(), "industrial_msgs/RobotStatus");
    assert_eq!(rosrust_msg::industrial_msgs::CmdJointTrajectory::msg_type(), "industrial_msgs/CmdJointTrajectory");
    assert_eq!(
        rosrust_msg::control_msgs::FollowJointTrajectoryFeedback::msg_type(),
        "control_msgs/FollowJointTrajectoryFeedback"
    );
}

/// The md5sums rosrust computes for the vendored control_msgs action messages, against
/// genpy's (test/motoros_msgs.py) and the constants against [`error_code`] / [`GoalState`].
#[test]
fn vendored_action_messages_have_the_upstream_md5sums() {
    use motomini_dik::motoros::driver::trajectory_action::{error_code, GoalState};
    use rosrust::Message;
    use rosrust_msg::actionlib_msgs::GoalStatus as Gs;
    use rosrust_msg::control_msgs as cm;
    let md5 = [
        ("FollowJointTrajectoryAction", cm::FollowJointTrajectoryAction::md5sum(), "bc4f9b743838566551c0390c65f1a248"),
        (
            "FollowJointTrajectoryActionGoal",
            cm::FollowJointTrajectoryActionGoal::md5sum(),
            "cff5c1d533bf2f82dd0138d57f4304bb",
        ),
        (
            "FollowJointTrajectoryActionResult",
            cm::FollowJointTrajectoryActionResult::md5sum(),
            "c4fb3b000dc9da4fd99699380efcc5d9",
        ),
        (
            "FollowJointTrajectoryActionFeedback",
            cm::FollowJointTrajectoryActionFeedback::md5sum(),
            "d8920dc4eae9fc107e00999cce4be641",
        ),
        ("FollowJointTrajectoryGoal", cm::FollowJointTrajectoryGoal::md5sum(), "69636787b6ecbde4d61d711979bc7ecb"),
        ("FollowJointTrajectoryResult", cm::FollowJointTrajectoryResult::md5sum(), "493383b18409bfb604b4e26c676401d2"),
        (
            "FollowJointTrajectoryFeedback",
            cm::FollowJointTrajectoryFeedback::md5sum(),
            "10817c60c2486ef6b33e97dcd87f4474",
        ),
        ("JointTolerance", cm::JointTolerance::md5sum(), "f544fe9c16cf04547e135dd6063ff5be"),
    ];
    for (name, rosrust, genpy) in md5 {
        println!("control_msgs/{name} {rosrust}");
        assert_eq!(rosrust, genpy, "control_msgs/{name}");
    }
    type R = cm::FollowJointTrajectoryResult;
    assert_eq!(
        [
            R::SUCCESSFUL,
            R::INVALID_GOAL,
            R::INVALID_JOINTS,
            R::OLD_HEADER_TIMESTAMP,
            R::PATH_TOLERANCE_VIOLATED,
            R::GOAL_TOLERANCE_VIOLATED
        ],
        [
            error_code::SUCCESSFUL,
            error_code::INVALID_GOAL,
            error_code::INVALID_JOINTS,
            error_code::OLD_HEADER_TIMESTAMP,
            error_code::PATH_TOLERANCE_VIOLATED,
            error_code::GOAL_TOLERANCE_VIOLATED
        ]
    );
    assert_eq!(
        [Gs::PENDING, Gs::ACTIVE, Gs::PREEMPTED, Gs::SUCCEEDED, Gs::ABORTED, Gs::REJECTED, Gs::RECALLED],
        [0, 1, 2, 3, 4, 5, 8].map(|c: u8| c)
    );
    assert_eq!(GoalState::Recalled.code(), Gs::RECALLED);
}
