//! Training metrics: one row per phase of a run, written as CSV by the CLI.

use serde::{Deserialize, Serialize};

/// One line of the metrics CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsRow {
    /// Environment steps used so far.
    pub env_steps: u64,
    /// Gradient updates so far.
    pub updates: u64,
    /// Samples in the aggregated dataset.
    pub samples: usize,
    /// Mean training loss of the last updates.
    pub loss: f32,
    /// OIL: value of the chosen teacher, of the learner, and the advantage; 0 for the baselines.
    pub teacher_value: f64,
    /// The learner's value in the same rollout.
    pub learner_value: f64,
    /// teacher_value - learner_value.
    pub advantage: f64,
    /// OIL: index (0-based) of the chosen teacher; -1 for the baselines.
    pub teacher: i32,
}

/// The metrics of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Metrics {
    /// One row per round or phase, in order.
    pub rows: Vec<MetricsRow>,
}

impl Metrics {
    /// The rows as CSV with a header.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("env_steps,updates,samples,loss,teacher_value,learner_value,advantage,teacher\n");
        for r in &self.rows {
            s.push_str(&format!(
                "{},{},{},{:.6},{:.4},{:.4},{:.4},{}\n",
                r.env_steps, r.updates, r.samples, r.loss, r.teacher_value, r.learner_value, r.advantage, r.teacher
            ));
        }
        s
    }
}
