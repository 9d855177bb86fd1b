//! The paper's rewards. OIL scores whole trajectories: the car by progress
//! along the lane centre over accumulated centre error, zeta / (alpha sum e + 1),
//! the UAV by the sum of forward speed (optionally over its accumulated
//! distance to the racing line the same way), each with a large penalty when the
//! trajectory ends in a terminal state. DDPG gets the dense per-step reward
//! (e_n - e_{n+1}) / e_norm + 1 / (e_{n+1} + 1) + beta v_f / v_norm, or the
//! penalty on a terminal transition.

use crate::simulator::StepInfo;
use oil_core::VehicleKind;
use serde::{Deserialize, Serialize};

/// Reward constants: the paper's, except `alpha` and `uav_alpha`, chosen by
/// `oil tune` on validation tracks (docs/oil-claim.md; params/*.yaml say the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// Weight of the accumulated centre error in the car's OIL reward (paper: 0.5).
    pub alpha: f64,
    /// Weight of the accumulated distance to the racing line in the UAV's OIL
    /// reward, sum v_f / (uav_alpha * sum e + 1); 0 (the paper's) leaves the
    /// sum of forward speed.
    pub uav_alpha: f64,
    /// OIL penalty for a trajectory ending in a terminal state.
    pub penalty: f64,
    /// DDPG: distance normalisation.
    pub ddpg_e_norm: f64,
    /// DDPG: speed normalisation.
    pub ddpg_v_norm: f64,
    /// DDPG: weight of forward speed for the car (paper: 0) and the UAV (paper: 1).
    pub ddpg_beta_car: f64,
    /// DDPG: weight of forward speed for the UAV (paper: 1).
    pub ddpg_beta_uav: f64,
    /// DDPG: reward of a terminal transition.
    pub ddpg_penalty: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            alpha: 0.05,
            uav_alpha: 0.3,
            penalty: -15000.0,
            ddpg_e_norm: 15.0,
            ddpg_v_norm: 800.0,
            ddpg_beta_car: 0.0,
            ddpg_beta_uav: 1.0,
            ddpg_penalty: -0.2,
        }
    }
}

/// What a trajectory accumulated, step by step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct TrajectoryStats {
    /// Steps taken.
    pub steps: usize,
    /// zeta: distance travelled along the lane centre / racing line, metres.
    pub progress_m: f64,
    /// Sum of the distance to the centre over the steps, metres.
    pub error_sum_m: f64,
    /// Sum of the forward speed over the steps, m/s.
    pub forward_speed_sum: f64,
    /// The trajectory ended in a terminal state.
    pub terminal: bool,
}

impl TrajectoryStats {
    /// Adds one step.
    pub fn push(&mut self, info: &StepInfo) {
        self.steps += 1;
        self.progress_m += info.progress_m as f64;
        self.error_sum_m += info.error_m as f64;
        self.forward_speed_sum += info.forward_speed as f64;
        self.terminal |= info.terminal;
    }

    /// True when every sum is finite (a damaged state can roll out to NaN).
    pub fn is_finite(&self) -> bool {
        [self.progress_m, self.error_sum_m, self.forward_speed_sum].iter().all(|v| v.is_finite())
    }

    /// Mean distance to the centre, metres.
    pub fn mean_error_m(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.error_sum_m / self.steps as f64
        }
    }
}

/// The OIL return R(tau) of a trajectory of `vehicle`.
pub fn oil_return(vehicle: VehicleKind, t: &TrajectoryStats, cfg: &RewardConfig) -> f64 {
    let base = match vehicle {
        VehicleKind::Car => t.progress_m / (cfg.alpha * t.error_sum_m + 1.0),
        VehicleKind::Uav => t.forward_speed_sum / (cfg.uav_alpha * t.error_sum_m + 1.0),
    };
    if t.terminal {
        base + cfg.penalty
    } else {
        base
    }
}

/// The DDPG reward of the transition from a state with centre error `e_before`
/// to the state described by `after`.
pub fn ddpg_reward(vehicle: VehicleKind, e_before: f32, after: &StepInfo, cfg: &RewardConfig) -> f64 {
    if after.terminal {
        return cfg.ddpg_penalty;
    }
    let beta = match vehicle {
        VehicleKind::Car => cfg.ddpg_beta_car,
        VehicleKind::Uav => cfg.ddpg_beta_uav,
    };
    let (e0, e1) = (e_before as f64, after.error_m as f64);
    (e0 - e1) / cfg.ddpg_e_norm + 1.0 / (e1 + 1.0) + beta * after.forward_speed as f64 / cfg.ddpg_v_norm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(e: f32, ds: f32, v: f32, terminal: bool) -> StepInfo {
        StepInfo { terminal, reason: None, error_m: e, progress_m: ds, forward_speed: v, rejected: None }
    }

    #[test]
    fn car_return_by_hand() {
        // Three steps of 0.5 m each with errors 1, 2, 3: zeta = 1.5, sum e = 6.
        let mut t = TrajectoryStats::default();
        for e in [1.0, 2.0, 3.0] {
            t.push(&step(e, 0.5, 10.0, false));
        }
        let cfg = RewardConfig { alpha: 0.5, ..RewardConfig::default() };
        assert!((oil_return(VehicleKind::Car, &t, &cfg) - 1.5 / (0.5 * 6.0 + 1.0)).abs() < 1e-9);
        assert!((t.mean_error_m() - 2.0).abs() < 1e-9);
        t.push(&step(6.0, 0.5, 10.0, true));
        assert!((oil_return(VehicleKind::Car, &t, &cfg) - (2.0 / (0.5 * 12.0 + 1.0) - 15000.0)).abs() < 1e-9);
    }

    #[test]
    fn uav_return_sums_forward_speed() {
        let mut t = TrajectoryStats::default();
        for v in [2.0, 3.0, 4.5] {
            t.push(&step(0.0, 0.1, v, false));
        }
        let paper = RewardConfig { uav_alpha: 0.0, ..RewardConfig::default() };
        assert!((oil_return(VehicleKind::Uav, &t, &paper) - 9.5).abs() < 1e-9);
        // Weighted by the distance to the racing line like the car's: 9.5 / (0.5 * 3 + 1).
        let mut t = TrajectoryStats::default();
        for v in [2.0, 3.0, 4.5] {
            t.push(&step(1.0, 0.1, v, false));
        }
        let cfg = RewardConfig { uav_alpha: 0.5, ..RewardConfig::default() };
        assert!((oil_return(VehicleKind::Uav, &t, &cfg) - 9.5 / 2.5).abs() < 1e-9);
    }

    #[test]
    fn ddpg_dense_reward() {
        let cfg = RewardConfig::default();
        let r = ddpg_reward(VehicleKind::Uav, 2.0, &step(1.0, 0.1, 400.0, false), &cfg);
        assert!((r - (1.0 / 15.0 + 0.5 + 0.5)).abs() < 1e-9);
        let r = ddpg_reward(VehicleKind::Car, 2.0, &step(1.0, 0.1, 400.0, false), &cfg);
        assert!((r - (1.0 / 15.0 + 0.5)).abs() < 1e-9);
        assert_eq!(ddpg_reward(VehicleKind::Car, 2.0, &step(1.0, 0.1, 4.0, true), &cfg), -0.2);
    }
}
