//! Between the library's types and the messages on the wire:
//! [`Observation`] <-> Odometry + Path, [`Command`] <-> CarControl /
//! UavControl, simulation time <-> builtin_interfaces/Time.
//!
//! Odometry carries the pose in `odom` (position, REP-103 roll/pitch/yaw as
//! a quaternion) and the twist in the body frame `base_link`; the library's
//! velocity is in the yaw-only heading frame, so it is rotated by roll and
//! pitch on the way out and back on the way in. The Path holds the waypoints
//! in the heading frame (`base_link` for the car, where the two coincide;
//! `base_stabilized` for the UAV).

use nalgebra::{Rotation3, Vector3};
use oil_core::{CarCommand, Command, Observation, Orientation, UavCommand, VehicleKind, VehicleState, Waypoint, Waypoints, NUM_WAYPOINTS};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist, TwistWithCovariance,
    Vector3 as MsgVector3,
};
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{CarControl, UavControl};
use oil_msgs::std_msgs::Header;
use oil_msgs::tf2_msgs::TFMessage;

/// The tf tree's frames (REP 105 for the vehicle, REP 103 for the camera).
pub mod frames {
    /// The track's fixed frame (`/track`, the markers).
    pub const MAP: &str = "map";
    /// The odometry's fixed frame; the simulator's is the track's (`map` -> `odom` is the identity).
    pub const ODOM: &str = "odom";
    /// The vehicle's body: x forward, y left, z up.
    pub const BASE_LINK: &str = "base_link";
    /// The UAV's heading frame (its waypoints'): at the body, yawed as it, level.
    pub const BASE_STABILIZED: &str = "base_stabilized";
    /// The camera's mount, body axes turned by its pitch.
    pub const CAMERA_LINK: &str = "camera_link";
    /// The image's frame: z forward, x right, y down.
    pub const CAMERA_OPTICAL: &str = "camera_optical_frame";
}

fn transform(stamp: Time, parent: &str, child: &str, t: [f64; 3], r: Quaternion) -> TransformStamped {
    TransformStamped {
        header: Header::new(stamp, parent),
        child_frame_id: child.into(),
        transform: Transform { translation: MsgVector3 { x: t[0], y: t[1], z: t[2] }, rotation: r },
    }
}

/// `/tf` for a frame's odometry: `odom` -> `base_link` (its pose), and for
/// the UAV `base_link` -> `base_stabilized` (its tilt taken out).
pub fn tf(odom: &Odometry, vehicle: VehicleKind) -> TFMessage {
    let p = odom.pose.pose;
    let stamp = odom.header.stamp;
    let mut transforms = vec![transform(stamp, frames::ODOM, frames::BASE_LINK, [p.position.x, p.position.y, p.position.z], p.orientation)];
    if vehicle == VehicleKind::Uav {
        let (roll, pitch, _) = p.orientation.to_euler();
        let level = Rotation3::from_euler_angles(roll, pitch, 0.0).inverse();
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&level);
        let r = Quaternion { x: q.i, y: q.j, z: q.k, w: q.w };
        transforms.push(transform(stamp, frames::BASE_LINK, frames::BASE_STABILIZED, [0.0; 3], r));
    }
    TFMessage { transforms }
}

/// `/tf_static`: `map` -> `odom` (the identity), `base_link` -> `camera_link`
/// (the mount: `position` in the body, pitched up by `pitch_deg`) and
/// `camera_link` -> `camera_optical_frame` (REP 103's optical axes).
pub fn tf_static(position: [f32; 3], pitch_deg: f32, stamp: Time) -> TFMessage {
    // A positive rotation about +y pitches the nose down, so tilting up is negative (as the renderer mounts it).
    let (s, c) = ((-pitch_deg as f64).to_radians() * 0.5).sin_cos();
    let mount = Quaternion { x: 0.0, y: s, z: 0.0, w: c };
    let optical = Quaternion { x: -0.5, y: 0.5, z: -0.5, w: 0.5 };
    let t = [position[0] as f64, position[1] as f64, position[2] as f64];
    TFMessage {
        transforms: vec![
            transform(stamp, frames::MAP, frames::ODOM, [0.0; 3], Quaternion::default()),
            transform(stamp, frames::BASE_LINK, frames::CAMERA_LINK, t, mount),
            transform(stamp, frames::CAMERA_LINK, frames::CAMERA_OPTICAL, [0.0; 3], optical),
        ],
    }
}

/// Frame of the waypoints.
pub fn waypoint_frame(vehicle: VehicleKind) -> &'static str {
    match vehicle {
        VehicleKind::Car => "base_link",
        VehicleKind::Uav => "base_stabilized",
    }
}

/// Roll then pitch, the part of the attitude the heading frame leaves out.
fn tilt(o: &Orientation) -> Rotation3<f64> {
    Rotation3::from_euler_angles(o.roll as f64, o.pitch as f64, 0.0)
}

/// The vehicle state and position as Odometry stamped `stamp`.
pub fn odometry(state: &VehicleState, position: [f32; 3], stamp: Time) -> Odometry {
    let o = &state.orientation;
    let v = Vector3::new(state.velocity[0] as f64, state.velocity[1] as f64, state.velocity[2] as f64);
    let body = tilt(o).inverse() * v;
    let w = state.angular_rate;
    Odometry {
        header: Header::new(stamp, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point { x: position[0] as f64, y: position[1] as f64, z: position[2] as f64 },
                orientation: Quaternion::from_euler(o.roll as f64, o.pitch as f64, o.yaw as f64),
            },
            ..Default::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: MsgVector3 { x: body.x, y: body.y, z: body.z },
                angular: MsgVector3 { x: w[0] as f64, y: w[1] as f64, z: w[2] as f64 },
            },
            ..Default::default()
        },
    }
}

/// The vehicle state from Odometry (position dropped; altitude = z).
pub fn vehicle_state(odom: &Odometry) -> VehicleState {
    let (roll, pitch, yaw) = odom.pose.pose.orientation.to_euler();
    let orientation = Orientation { roll: roll as f32, pitch: pitch as f32, yaw: yaw as f32 };
    let l = &odom.twist.twist.linear;
    let v = tilt(&orientation) * Vector3::new(l.x, l.y, l.z);
    let a = &odom.twist.twist.angular;
    VehicleState {
        speed: v.x as f32,
        velocity: [v.x as f32, v.y as f32, v.z as f32],
        orientation,
        angular_rate: [a.x as f32, a.y as f32, a.z as f32],
        altitude: odom.pose.pose.position.z as f32,
    }
}

/// The waypoints as a Path in the heading frame.
pub fn path(waypoints: &Waypoints, vehicle: VehicleKind, stamp: Time) -> Path {
    let header = Header::new(stamp, waypoint_frame(vehicle));
    Path {
        header: header.clone(),
        poses: waypoints
            .0
            .iter()
            .map(|w| PoseStamped {
                header: header.clone(),
                pose: Pose { position: Point { x: w.x as f64, y: w.y as f64, z: w.z as f64 }, ..Default::default() },
            })
            .collect(),
    }
}

/// Why a Path cannot be used as waypoints.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// Not [`NUM_WAYPOINTS`] poses.
    #[error("path has {0} poses, the policy needs {NUM_WAYPOINTS}")]
    Length(usize),
    /// The pose at this index has a NaN or infinite coordinate.
    #[error("path pose {0} is not finite")]
    NotFinite(usize),
}

/// The waypoints from a Path of exactly [`NUM_WAYPOINTS`] finite poses.
pub fn waypoints(path: &Path) -> Result<Waypoints, PathError> {
    if path.poses.len() != NUM_WAYPOINTS {
        return Err(PathError::Length(path.poses.len()));
    }
    let mut w = Waypoints::default();
    for (i, p) in path.poses.iter().enumerate() {
        let q = &p.pose.position;
        if !(q.x.is_finite() && q.y.is_finite() && q.z.is_finite()) {
            return Err(PathError::NotFinite(i));
        }
        w.0[i] = Waypoint { x: q.x as f32, y: q.y as f32, z: q.z as f32 };
    }
    Ok(w)
}

/// An observation from its two messages.
pub fn observation(path: &Path, odom: &Odometry) -> Result<Observation, PathError> {
    Ok(Observation { waypoints: waypoints(path)?, state: vehicle_state(odom) })
}

/// A vehicle command as a message.
pub enum ControlMsg {
    /// oil_msgs/CarControl.
    Car(CarControl),
    /// oil_msgs/UavControl.
    Uav(UavControl),
}

/// `cmd` stamped `stamp`.
pub fn control(cmd: &Command, stamp: Time) -> ControlMsg {
    let header = Header::new(stamp, "base_link");
    match cmd {
        Command::Car(c) => ControlMsg::Car(CarControl { header, throttle: c.throttle, steering: c.steering }),
        Command::Uav(c) => {
            ControlMsg::Uav(UavControl { header, throttle: c.throttle, aileron: c.aileron, elevator: c.elevator, rudder: c.rudder })
        }
    }
}

/// The command in a CarControl.
pub fn car_command(m: &CarControl) -> Command {
    Command::Car(CarCommand { throttle: m.throttle, steering: m.steering })
}

/// The command in a UavControl.
pub fn uav_command(m: &UavControl) -> Command {
    Command::Uav(UavCommand { throttle: m.throttle, aileron: m.aileron, elevator: m.elevator, rudder: m.rudder })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn iso(t: &TransformStamped) -> Isometry3<f64> {
        let (v, q) = (t.transform.translation, t.transform.rotation);
        Isometry3::from_parts(
            Translation3::new(v.x, v.y, v.z),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
        )
    }

    fn tilted_uav() -> (VehicleState, [f32; 3]) {
        let s = VehicleState {
            speed: 9.0,
            velocity: [9.0, 0.5, -0.3],
            orientation: Orientation { roll: 0.2, pitch: -0.15, yaw: 2.4 },
            angular_rate: [0.1, 0.0, -0.2],
            ..VehicleState::default()
        };
        (s, [12.0, -4.0, 6.5])
    }

    #[test]
    fn the_tf_tree_agrees_with_the_odometry_both_ways() {
        let (s, position) = tilted_uav();
        let odom = odometry(&s, position, Time::from_secs_f64(3.25));
        let tf = tf(&odom, VehicleKind::Uav);
        assert_eq!(tf.transforms[0].header, odom.header, "stamped like /odom, in its frame");
        assert_eq!(tf.transforms[0].child_frame_id, odom.child_frame_id);
        let base = iso(&tf.transforms[0]);
        // A point 3 m ahead of the body, through the tree and through the odometry's pose.
        let p_body = nalgebra::Point3::new(3.0, 0.5, -0.2);
        let (pp, q) = (odom.pose.pose.position, odom.pose.pose.orientation);
        let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        let via_odom = nalgebra::Point3::new(pp.x, pp.y, pp.z) + r * p_body.coords;
        assert!((base * p_body - via_odom).norm() < 1e-12);
        assert!((base.inverse() * via_odom - p_body).norm() < 1e-9, "and back");
        // The UAV's waypoint frame is level and yawed as the body: a waypoint 4 m ahead in it lies
        // 4 m along the heading in odom, at the body's height.
        assert_eq!(tf.transforms[1].child_frame_id, frames::BASE_STABILIZED);
        let stabilized = base * iso(&tf.transforms[1]);
        let w = stabilized * nalgebra::Point3::new(4.0, 0.0, 0.0);
        let yaw = s.orientation.yaw as f64;
        let want = nalgebra::Point3::new(pp.x + 4.0 * yaw.cos(), pp.y + 4.0 * yaw.sin(), pp.z);
        assert!((w - want).norm() < 1e-6, "{w} vs {want}");
        assert_eq!(super::tf(&odom, VehicleKind::Car).transforms.len(), 1, "the car's waypoints are in base_link");
    }

    #[test]
    fn the_camera_frames_follow_the_mount_and_rep_103() {
        let st = tf_static([0.5, 0.0, 1.3], -6.0, Time::from_secs_f64(0.0));
        let names: Vec<_> = st.transforms.iter().map(|t| (t.header.frame_id.as_str(), t.child_frame_id.as_str())).collect();
        assert_eq!(names, [("map", "odom"), ("base_link", "camera_link"), ("camera_link", "camera_optical_frame")]);
        let mount = iso(&st.transforms[1]) * iso(&st.transforms[2]);
        // The optical axis (z) looks forward and 6 degrees down; image x is the body's right, y down.
        let ahead = mount * nalgebra::Point3::new(0.0, 0.0, 10.0);
        let down = 6f64.to_radians();
        assert!((ahead - nalgebra::Point3::new(0.5 + 10.0 * down.cos(), 0.0, 1.3 - 10.0 * down.sin())).norm() < 1e-6, "{ahead}");
        let right = mount.rotation * nalgebra::Vector3::x();
        assert!((right - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9, "{right}");
    }

    #[test]
    fn state_survives_odometry_with_a_tilted_uav() {
        let s = VehicleState {
            speed: 8.0,
            velocity: [8.0, -1.5, 0.75],
            orientation: Orientation { roll: 0.3, pitch: -0.2, yaw: 2.0 },
            angular_rate: [0.1, -0.2, 0.3],
            altitude: 4.0,
        };
        let o = odometry(&s, [1.0, 2.0, 4.0], Time { sec: 1, nanosec: 5 });
        // The body-frame twist differs from the heading-frame velocity when tilted.
        assert!((o.twist.twist.linear.z - 0.75).abs() > 0.1);
        let back = vehicle_state(&o);
        for (a, b) in back.velocity.iter().zip(&s.velocity) {
            assert!((a - b).abs() < 1e-5, "{back:?}");
        }
        assert!((back.orientation.roll - 0.3).abs() < 1e-6 && (back.orientation.yaw - 2.0).abs() < 1e-6);
        assert_eq!(back.angular_rate, s.angular_rate);
        assert_eq!(back.altitude, 4.0);
    }

    #[test]
    fn waypoints_round_trip_and_bad_paths_are_refused() {
        let mut w = Waypoints::default();
        for (i, p) in w.0.iter_mut().enumerate() {
            *p = Waypoint { x: 5.0 * i as f32, y: 0.25 * i as f32, z: 0.0 };
        }
        let p = path(&w, VehicleKind::Car, Time::default());
        assert_eq!(p.header.frame_id, "base_link");
        assert_eq!(waypoints(&p).unwrap(), w);
        let mut short = p.clone();
        short.poses.pop();
        assert_eq!(waypoints(&short), Err(PathError::Length(4)));
        let mut nan = p;
        nan.poses[2].pose.position.y = f64::NAN;
        assert_eq!(waypoints(&nan), Err(PathError::NotFinite(2)));
    }
}
