//! N-step rollouts of policies from one snapshot, sequential or in parallel
//! (rayon): OIL's observe phase, and the building block of every baseline.
//! A rollout never changes the simulator it starts from; it clones it, so
//! rollouts from the same snapshot are identical on any thread.

use crate::reward::TrajectoryStats;
use crate::simulator::Simulator;
use oil_core::{BoxedPolicy, Command, Observation, Policy};
use rayon::prelude::*;

/// One rollout's record.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rollout {
    /// Accumulated progress, error, speed and whether it ended terminal.
    pub stats: TrajectoryStats,
    /// Observations seen, one per step (when recorded).
    pub observations: Vec<Observation>,
    /// Commands sent, one per step (when recorded).
    pub commands: Vec<Command>,
    /// Positions after each step (when recorded).
    pub positions: Vec<[f32; 3]>,
}

/// Rolls `policy` out for up to `steps` steps from a copy of `start`, stopping
/// early at a terminal state. The policy is reset first. With `record`, the
/// observations, commands and positions are kept.
pub fn rollout(start: &Simulator, policy: &mut dyn Policy, steps: usize, record: bool) -> (Rollout, Simulator) {
    let mut sim = start.clone();
    policy.reset();
    let mut out = Rollout::default();
    let dt = sim.dt();
    for _ in 0..steps {
        let obs = sim.observe();
        let cmd = policy.act(&obs, dt);
        let info = sim.step(cmd);
        out.stats.push(&info);
        if record {
            out.observations.push(obs);
            out.commands.push(cmd);
            out.positions.push(sim.position());
        }
        if info.terminal {
            break;
        }
    }
    (out, sim)
}

/// Rolls every policy out from the same `start`, one rayon task each.
pub fn parallel_rollouts(start: &Simulator, policies: &mut [BoxedPolicy], steps: usize, record: bool) -> Vec<Rollout> {
    policies.par_iter_mut().map(|p| rollout(start, p.as_mut(), steps, record).0).collect()
}

/// The same as [`parallel_rollouts`], one after the other on this thread.
pub fn sequential_rollouts(start: &Simulator, policies: &mut [BoxedPolicy], steps: usize, record: bool) -> Vec<Rollout> {
    policies.iter_mut().map(|p| rollout(start, p.as_mut(), steps, record).0).collect()
}
