//! A textbook PID controller with output clamping and integrator anti-windup.

use serde::{Deserialize, Serialize};

/// PID gains and state.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Pid {
    /// Proportional gain.
    pub kp: f32,
    /// Integral gain.
    pub ki: f32,
    /// Derivative gain.
    pub kd: f32,
    /// Bound on the integral term's contribution.
    pub i_limit: f32,
    integral: f32,
    prev_error: Option<f32>,
}

impl Pid {
    /// A controller with these gains; the integral term is bounded by `i_limit`.
    pub fn new(kp: f32, ki: f32, kd: f32, i_limit: f32) -> Pid {
        Pid { kp, ki, kd, i_limit, integral: 0.0, prev_error: None }
    }

    /// The control output for `error` after `dt` seconds.
    pub fn update(&mut self, error: f32, dt: f32) -> f32 {
        let derivative = match self.prev_error {
            Some(prev) if dt > 0.0 => (error - prev) / dt,
            _ => 0.0,
        };
        self.prev_error = Some(error);
        if self.ki != 0.0 {
            // max/min, not clamp: a NaN gain must not panic here (teacher configs are checked on loading).
            let bound = (self.i_limit / self.ki.abs()).abs();
            self.integral = (self.integral + error * dt).min(bound).max(-bound);
        }
        self.kp * error + self.ki * self.integral + self.kd * derivative
    }

    /// Clears the integral and the derivative's memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_and_reset() {
        let mut pid = Pid::new(2.0, 1.0, 0.5, 10.0);
        assert_eq!(pid.update(1.0, 0.1), 2.0 + 0.1);
        let out = pid.update(2.0, 0.1);
        assert!((out - (4.0 + 0.3 + 0.5 * 10.0)).abs() < 1e-5, "{out}");
        pid.reset();
        assert_eq!(pid.update(1.0, 0.1), 2.0 + 0.1);
    }

    #[test]
    fn integral_is_bounded() {
        let mut pid = Pid::new(0.0, 1.0, 0.0, 0.5);
        for _ in 0..1000 {
            pid.update(1.0, 0.1);
        }
        assert!((pid.update(1.0, 0.1) - 0.5).abs() < 1e-6);
    }
}
