//! The paper's tables (Markdown) and the JSON form of evaluation results.

use oil_core::VehicleKind;
use oil_sim::protocol::{mean_score, TrackScore};
use serde_json::{json, Value};
use std::fmt::Write as _;

/// One policy's scores on every track, in track order.
pub struct PolicyScores {
    pub policy: String,
    pub tracks: Vec<TrackScore>,
}

impl PolicyScores {
    /// The average over the tracks.
    pub fn mean(&self) -> Option<TrackScore> {
        mean_score(&self.tracks)
    }

    /// `{"vehicle", "policy", "tracks": [...], "mean": {...}}`.
    pub fn to_json(&self, vehicle: VehicleKind) -> Value {
        json!({
            "vehicle": vehicle.as_str(),
            "policy": self.policy,
            "tracks": self.tracks,
            "mean": self.mean().map(|m| mean_json(&m)),
        })
    }
}

pub use oil_sim::protocol::beats;

fn mean_json(m: &TrackScore) -> Value {
    match m {
        TrackScore::Car { error_m, time_s, resets, .. } => json!({"error_m": error_m, "time_s": time_s, "resets": resets}),
        TrackScore::Uav { gates_passed, gates_total, time_s, resets, .. } => json!({
            "gates_passed": gates_passed,
            "gates_total": gates_total,
            "gates_pct": 100.0 * *gates_passed as f64 / (*gates_total).max(1) as f64,
            "time_s": time_s,
            "resets": resets,
        }),
    }
}

fn cells(s: &TrackScore) -> [String; 3] {
    match s {
        TrackScore::Car { error_m, time_s, resets, .. } => [format!("{error_m:.2}"), format!("{time_s:.2}"), resets.to_string()],
        TrackScore::Uav { gates_passed, gates_total, time_s, resets, .. } => [
            format!("{gates_passed}/{gates_total} ({:.0}%)", 100.0 * *gates_passed as f64 / (*gates_total).max(1) as f64),
            format!("{time_s:.2}"),
            resets.to_string(),
        ],
    }
}

/// The per-track table with the average row, one column group per policy, in
/// the layout of the paper's "Regular Baselines" tables.
pub fn markdown_table(vehicle: VehicleKind, title: &str, all: &[PolicyScores]) -> String {
    let metric = match vehicle {
        VehicleKind::Car => "error (m)",
        VehicleKind::Uav => "gates",
    };
    let mut out = String::new();
    let _ = writeln!(out, "### {title}\n");
    let mut head = "| track |".to_string();
    let mut rule = "|---|".to_string();
    for p in all {
        let _ = write!(head, " {} {metric} | {} time (s) | {} resets |", p.policy, p.policy, p.policy);
        rule.push_str("---:|---:|---:|");
    }
    let _ = writeln!(out, "{head}\n{rule}");
    let n = all.first().map(|p| p.tracks.len()).unwrap_or(0);
    for i in 0..n {
        let _ = write!(out, "| {} |", all[0].tracks[i].name());
        for p in all {
            let [a, b, c] = cells(&p.tracks[i]);
            let _ = write!(out, " {a} | {b} | {c} |");
        }
        out.push('\n');
    }
    let _ = write!(out, "| **Avg.** |");
    for p in all {
        match p.mean() {
            Some(m) => {
                let [a, b, c] = cells(&m);
                let _ = write!(out, " **{a}** | **{b}** | {c} |");
            }
            None => out.push_str(" - | - | - |"),
        }
    }
    out.push('\n');
    out
}

/// The quality metric of a score: the car's mean centre error (m), the UAV's
/// share of gates flown through (%).
pub fn quality(s: &TrackScore) -> f64 {
    match s {
        TrackScore::Car { error_m, .. } => *error_m,
        TrackScore::Uav { gates_passed, gates_total, .. } => 100.0 * *gates_passed as f64 / (*gates_total).max(1) as f64,
    }
}

/// The time metric of a score (s).
pub fn time_of(s: &TrackScore) -> f64 {
    match s {
        TrackScore::Car { time_s, .. } | TrackScore::Uav { time_s, .. } => *time_s,
    }
}

/// Mean and (population) standard deviation as `m ± sd` with `digits`
/// decimals; just `m` for a single value.
pub fn mean_sd(v: &[f64], digits: usize) -> String {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt();
    if v.len() > 1 {
        format!("{m:.digits$} ± {sd:.digits$}")
    } else {
        format!("{m:.digits$}")
    }
}

/// A table of several policies over several seeds: each cell is mean ± sd over seeds.
pub fn seeds_table(
    vehicle: VehicleKind,
    title: &str,
    names: &[&str],
    per_seed: &[Vec<(String, Vec<oil_sim::protocol::EpisodeResult>)>],
) -> String {
    let metric = match vehicle {
        VehicleKind::Car => "error (m)",
        VehicleKind::Uav => "gates (%)",
    };
    let pick = |seed: usize, name: &str| {
        per_seed[seed].iter().find(|(n, _)| n == name).map(|(_, r)| r.iter().map(|e| e.score.clone()).collect::<Vec<_>>())
    };
    let stat = |v: &[f64]| mean_sd(v, 2);
    let mut out = String::new();
    let _ = writeln!(out, "### {title}\n");
    let mut head = "| track |".to_string();
    let mut rule = "|---|".to_string();
    let present: Vec<&str> = names.iter().copied().filter(|n| pick(0, n).is_some()).collect();
    for n in &present {
        let _ = write!(head, " {n} {metric} | {n} time (s) |");
        rule.push_str("---:|---:|");
    }
    let _ = writeln!(out, "{head}\n{rule}");
    let Some(first) = present.first().and_then(|n| pick(0, n)) else { return out };
    for (i, track) in first.iter().enumerate() {
        let _ = write!(out, "| {} |", track.name());
        for n in &present {
            let q: Vec<f64> = (0..per_seed.len()).filter_map(|s| pick(s, n).map(|r| quality(&r[i]))).collect();
            let t: Vec<f64> = (0..per_seed.len()).filter_map(|s| pick(s, n).map(|r| r[i].time_s())).collect();
            let _ = write!(out, " {} | {} |", stat(&q), stat(&t));
        }
        out.push('\n');
    }
    let _ = write!(out, "| **Avg.** |");
    for n in &present {
        let means: Vec<TrackScore> = (0..per_seed.len()).filter_map(|s| pick(s, n).and_then(|r| mean_score(&r))).collect();
        let q: Vec<f64> = means.iter().map(quality).collect();
        let t: Vec<f64> = means.iter().map(|m| m.time_s()).collect();
        let _ = write!(out, " **{}** | **{}** |", stat(&q), stat(&t));
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_a_row_per_track_and_an_average() {
        let p = PolicyScores {
            policy: "teacher1".into(),
            tracks: vec![
                TrackScore::Car { name: "a".into(), error_m: 1.0, time_s: 10.0, resets: 0 },
                TrackScore::Car { name: "b".into(), error_m: 3.0, time_s: 30.0, resets: 2 },
            ],
        };
        let t = markdown_table(VehicleKind::Car, "x", &[p]);
        assert!(t.contains("| a | 1.00 | 10.00 | 0 |"), "{t}");
        assert!(t.contains("| **Avg.** | **2.00** | **20.00** | 2 |"), "{t}");
    }
}
