//! The car teacher: steers by PID on the bearing of one look-ahead waypoint
//! and holds a target speed by PID on throttle/brake, slowing for curves to a
//! speed set by the lateral acceleration it dares.

use crate::{corner_speed, waypoint_curvature, Pid};
use oil_core::{BoxedPolicy, CarCommand, Command, Observation, Policy, VehicleKind};
use serde::{Deserialize, Serialize};

/// One car teacher's character, from the `teacher_K` section of params/car.yaml.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarTeacherConfig {
    /// Shown in tables, e.g. `teacher1`.
    pub name: String,
    /// One line on how this teacher drives.
    #[serde(default)]
    pub character: String,
    /// Index (0-4) of the waypoint it steers towards.
    pub lookahead: usize,
    /// Steering PID on the bearing (rad) of that waypoint.
    pub steer_kp: f32,
    /// Its integral gain.
    pub steer_ki: f32,
    /// Its derivative gain.
    pub steer_kd: f32,
    /// Speed on straights, m/s.
    pub cruise_speed: f32,
    /// Lateral acceleration it accepts in curves, m/s^2 (grip is about 8.8).
    pub corner_accel: f32,
    /// Never plans slower than this, m/s.
    pub min_speed: f32,
    /// Speed PID on (target - speed), output in throttle units.
    pub speed_kp: f32,
    /// Its integral gain.
    pub speed_ki: f32,
}

impl CarTeacherConfig {
    /// Refuses what the teacher cannot drive with, naming the field: a gain
    /// or speed that is not a finite number, a negative speed or
    /// acceleration, a look-ahead past the fifth waypoint.
    pub fn check(&self) -> Result<(), String> {
        let finite = [
            ("steer_kp", self.steer_kp),
            ("steer_ki", self.steer_ki),
            ("steer_kd", self.steer_kd),
            ("speed_kp", self.speed_kp),
            ("speed_ki", self.speed_ki),
        ];
        let non_negative = [("cruise_speed", self.cruise_speed), ("corner_accel", self.corner_accel), ("min_speed", self.min_speed)];
        crate::check_fields(&finite, &non_negative, self.lookahead)
    }
}

/// A PID car teacher.
#[derive(Debug, Clone)]
pub struct CarTeacher {
    cfg: CarTeacherConfig,
    steer: Pid,
    speed: Pid,
}

impl CarTeacher {
    /// A teacher with this configuration.
    pub fn new(cfg: CarTeacherConfig) -> CarTeacher {
        let steer = Pid::new(cfg.steer_kp, cfg.steer_ki, cfg.steer_kd, 0.3);
        let speed = Pid::new(cfg.speed_kp, cfg.speed_ki, 0.0, 0.5);
        CarTeacher { cfg, steer, speed }
    }

    /// Its configuration.
    pub fn config(&self) -> &CarTeacherConfig {
        &self.cfg
    }

    /// The speed it aims for given these waypoints.
    pub fn target_speed(&self, obs: &Observation) -> f32 {
        let k = waypoint_curvature(&obs.waypoints);
        corner_speed(self.cfg.cruise_speed, self.cfg.corner_accel, k).max(self.cfg.min_speed)
    }
}

impl Policy for CarTeacher {
    fn name(&self) -> &str {
        &self.cfg.name
    }

    fn vehicle(&self) -> VehicleKind {
        VehicleKind::Car
    }

    fn act(&mut self, obs: &Observation, dt: f32) -> Command {
        let w = obs.waypoints.0[self.cfg.lookahead.min(obs.waypoints.0.len() - 1)];
        let bearing = w.y.atan2(w.x.max(0.1));
        let steering = self.steer.update(bearing, dt);
        let throttle = self.speed.update(self.target_speed(obs) - obs.state.speed, dt);
        Command::Car(CarCommand { throttle, steering }.clamped())
    }

    fn reset(&mut self) {
        self.steer.reset();
        self.speed.reset();
    }

    fn boxed_clone(&self) -> BoxedPolicy {
        Box::new(self.clone())
    }
}
