//! The lean binary on DDS (loopback only, a domain of its own): its
//! teacher_pid answers a peer's waypoints and odometry with commands of the
//! same stamp, and its parameter errors are the `oil node` ones.

use oil_core::{VehicleKind, VehicleState, Waypoint, Waypoints};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::CarControl;
use oil_msgs::topics;
use oil_ros::{convert, RosArgs, RosNode};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const DOMAIN: &str = "93";

fn vehicle_node(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_oil-vehicle"));
    c.args(args)
        .env("ROS_DOMAIN_ID", DOMAIN)
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

#[test]
fn the_lean_teacher_answers_a_peers_frames_with_commands_of_their_stamps() {
    let teacher = vehicle_node(&["teacher_pid", "--ros-args", "-p", "teacher_id:=2", "-p", "max_idle_s:=3"]).spawn().unwrap();
    // This test's own participant, on the same loopback domain.
    std::env::set_var("ROS_DOMAIN_ID", DOMAIN);
    std::env::set_var("ROS_LOCALHOST_ONLY", "1");
    let mut peer = RosNode::new("vehicle_test_peer", RosArgs::default()).unwrap();
    let paths = peer.publish_on::<Path>(&topics::WAYPOINTS).unwrap();
    let odoms = peer.publish_on::<Odometry>(&topics::ODOM).unwrap();
    let cmds = peer.subscription::<CarControl>(&topics::teacher_cmd(2), oil_ros::qos::of(topics::CMD.qos)).unwrap();
    let w = Waypoints(std::array::from_fn(|i| Waypoint { x: 5.0 * (i + 1) as f32, y: 1.0, z: 0.0 }));
    let state = VehicleState { speed: 5.0, velocity: [5.0, 0.0, 0.0], ..VehicleState::default() };
    let (start, mut k, mut answered) = (Instant::now(), 0u32, Vec::new());
    while answered.len() < 3 && start.elapsed() < Duration::from_secs(20) {
        k += 1;
        let stamp = Time::from_secs_f64(10.0 + k as f64 / 60.0);
        paths.publish(convert::path(&w, VehicleKind::Car, stamp)).unwrap();
        odoms.publish(convert::odometry(&state, [0.0; 3], stamp)).unwrap();
        std::thread::sleep(Duration::from_millis(30));
        while let Ok(Some((c, _))) = cmds.take() {
            answered.push(c);
        }
    }
    assert!(answered.len() >= 3, "the lean teacher answered {} of {k} frames", answered.len());
    for c in &answered {
        let t = c.header.stamp.as_secs_f64();
        assert!(t > 10.0 && ((t - 10.0) * 60.0 - ((t - 10.0) * 60.0).round()).abs() < 1e-3, "a command stamped {t}, not a frame's");
        assert!(c.steering.is_finite() && c.throttle.is_finite());
    }
    let out = teacher.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(summary["node"], "teacher_2");
    assert!(summary["commands"].as_u64().unwrap() >= 3, "{summary}");
}

#[test]
fn the_lean_binary_refuses_bad_parameters_as_oil_node_does() {
    for (args, needle) in [
        (vec!["teacher_pid", "--ros-args", "-p", "teacher_id:=9"], "teacher 9 does not exist"),
        (vec!["control", "--ros-args", "-p", "max_idle_s:=soon"], "command line (-p): parameter `max_idle_s`"),
        (vec!["perception", "--ros-args"], "parameter model:=FILE"),
        (vec!["simulator"], "unrecognized subcommand 'simulator'"),
        (vec!["record", "--topic", "/nowhere"], "is not one of the graph's"),
    ] {
        let out = vehicle_node(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{args:?}: {err}");
    }
}
