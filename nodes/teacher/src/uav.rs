//! The UAV teacher: yaws towards a look-ahead waypoint, banks to remove the
//! lateral offset of the nearest one, holds the waypoints' height with
//! throttle and pitches forward to hold a target speed that drops in turns.

use crate::{corner_speed, waypoint_curvature, Pid};
use oil_core::{BoxedPolicy, Command, Observation, Policy, UavCommand, VehicleKind};
use serde::{Deserialize, Serialize};

/// One UAV teacher's character, from the `teacher_K` section of params/uav.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavTeacherConfig {
    /// Shown in tables, e.g. `teacher1`.
    pub name: String,
    /// What kind of pilot it is, in words (its imperfection).
    #[serde(default)]
    pub character: String,
    /// Index (0-4) of the waypoint it yaws towards.
    pub lookahead: usize,
    /// Rudder from the bearing of that waypoint (rad), damped by the yaw rate.
    pub yaw_kp: f32,
    /// Its damping on the yaw rate.
    pub yaw_kd: f32,
    /// Aileron from the lateral offset of the first waypoint (m), damped by lateral speed.
    pub lateral_kp: f32,
    /// Its damping on the lateral speed.
    pub lateral_kd: f32,
    /// Throttle from the height of the first waypoints (m), damped by climb rate.
    pub altitude_kp: f32,
    /// Its integral gain.
    pub altitude_ki: f32,
    /// Its damping on the climb rate.
    pub altitude_kd: f32,
    /// Throttle that hovers (the airframe's thrust-to-weight inverse).
    pub hover_throttle: f32,
    /// Speed on straights, m/s.
    pub cruise_speed: f32,
    /// Lateral acceleration it accepts in turns, m/s^2.
    pub corner_accel: f32,
    /// Never plans slower than this, m/s.
    pub min_speed: f32,
    /// Elevator from the speed error (m/s).
    pub speed_kp: f32,
    /// Largest elevator it commands, as a fraction of full stick (how far it dares to tilt).
    pub max_elevator: f32,
}

impl UavTeacherConfig {
    /// Refuses what the teacher cannot fly with, naming the field: a gain,
    /// throttle or speed that is not a finite number, a negative speed or
    /// acceleration, an elevator limit outside 0..=1, a look-ahead past the
    /// fifth waypoint.
    pub fn check(&self) -> Result<(), String> {
        let finite = [
            ("yaw_kp", self.yaw_kp),
            ("yaw_kd", self.yaw_kd),
            ("lateral_kp", self.lateral_kp),
            ("lateral_kd", self.lateral_kd),
            ("altitude_kp", self.altitude_kp),
            ("altitude_ki", self.altitude_ki),
            ("altitude_kd", self.altitude_kd),
            ("hover_throttle", self.hover_throttle),
            ("speed_kp", self.speed_kp),
        ];
        let non_negative = [("cruise_speed", self.cruise_speed), ("corner_accel", self.corner_accel), ("min_speed", self.min_speed)];
        crate::check_fields(&finite, &non_negative, self.lookahead)?;
        if !(0.0..=1.0).contains(&self.max_elevator) {
            return Err(format!("max_elevator {}: a fraction of full stick, 0 to 1", self.max_elevator));
        }
        Ok(())
    }
}

/// A PID UAV teacher.
#[derive(Debug, Clone)]
pub struct UavTeacher {
    cfg: UavTeacherConfig,
    altitude: Pid,
}

impl UavTeacher {
    /// A teacher with this configuration.
    pub fn new(cfg: UavTeacherConfig) -> UavTeacher {
        let altitude = Pid::new(cfg.altitude_kp, cfg.altitude_ki, 0.0, 0.15);
        UavTeacher { cfg, altitude }
    }

    /// Its configuration.
    pub fn config(&self) -> &UavTeacherConfig {
        &self.cfg
    }
}

impl Policy for UavTeacher {
    fn name(&self) -> &str {
        &self.cfg.name
    }

    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Uav
    }

    fn act(&mut self, obs: &Observation, dt: f32) -> Command {
        let c = &self.cfg;
        let wps = &obs.waypoints.0;
        let target = wps[c.lookahead.min(wps.len() - 1)];
        let s = &obs.state;
        let bearing = target.y.atan2(target.x.max(0.1));
        let rudder = c.yaw_kp * bearing - c.yaw_kd * s.angular_rate[2];
        let aileron = -(c.lateral_kp * wps[0].y) + c.lateral_kd * s.velocity[1];
        let dz = wps[0].z;
        let tilt = (s.orientation.roll.cos() * s.orientation.pitch.cos()).max(0.5);
        let throttle = (c.hover_throttle + self.altitude.update(dz, dt) - c.altitude_kd * s.velocity[2]) / tilt;
        let speed_target = corner_speed(c.cruise_speed, c.corner_accel, waypoint_curvature(&obs.waypoints)).max(c.min_speed);
        // max/min, not clamp: a limit that is NaN or negative must not panic here (`check` refuses it on loading).
        let elevator = (c.speed_kp * (speed_target - s.speed)).min(c.max_elevator).max(-c.max_elevator);
        Command::Uav(UavCommand { throttle, aileron, elevator, rudder }.clamped())
    }

    fn reset(&mut self) {
        self.altitude.reset();
    }

    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}
