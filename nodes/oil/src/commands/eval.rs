//! `oil eval`: the paper's protocol for one or more policies on a set of
//! tracks, printed as the paper's table or as JSON, with optional trajectory
//! plots; `--perception MODEL` drives from predicted waypoints; `--trace DIR`
//! records every run frame by frame.

use crate::plot::plot_trajectory;
use crate::report::{markdown_table, PolicyScores};
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use oil_nodes::tracks::Split;
use oil_perception::{approach_errors, approach_summary, fly, fly_traced, ApproachError, Flight, PerceptionModel, APPROACH_WINDOW_S};
use oil_sim::protocol::EpisodeResult;
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(Args)]
pub struct EvalArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Policy: teacher:K, teacher:1,3,4 or teachers (all five).
    #[arg(long, default_value = "teachers")]
    policy: String,
    /// Track file (repeatable; default: the 4 committed test tracks).
    #[arg(long = "track")]
    tracks: Vec<PathBuf>,
    /// Use the committed training tracks instead of the test tracks.
    #[arg(long, conflicts_with = "tracks")]
    train: bool,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// Write each trajectory, coloured by speed, as a PNG into this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Drive from the waypoints this perception model (perception.onnx)
    /// predicts from the rendered camera image, instead of the ground truth.
    #[arg(long)]
    perception: Option<PathBuf>,
    /// Flight recorder: write every run's control steps (position, state,
    /// ground-truth and seen waypoints, command) as `<policy>_<track>_steps.csv`
    /// and, for the UAV, its gates (passed or missed, where crossed, the
    /// first waypoint's sideways error over the approach: bias, spread,
    /// jitter) as `<policy>_<track>_gates.csv` into this folder; the table
    /// is followed by each policy's mean approach bias and jitter.
    #[arg(long)]
    trace: Option<PathBuf>,
}

/// Runs the protocol for `policy`, with ground-truth waypoints or, with a
/// perception model, the waypoints it predicts from each rendered frame (a
/// frame it cannot use gives non-finite waypoints: the policy's safe command).
pub fn evaluate_policy(
    track: &oil_sim::Track,
    setup: &crate::setup::Setup,
    policy: &mut dyn oil_core::Policy,
    perception: Option<&PerceptionModel>,
) -> EpisodeResult {
    evaluate_flight(track, setup, policy, perception, false).result
}

/// [`evaluate_policy`]'s whole flight; `traced`: with every control step in its trace.
pub fn evaluate_flight(
    track: &oil_sim::Track,
    setup: &crate::setup::Setup,
    policy: &mut dyn oil_core::Policy,
    perception: Option<&PerceptionModel>,
    traced: bool,
) -> Flight {
    let flight = if traced {
        fly_traced(track, &setup.sim, &setup.protocol, policy, perception)
    } else {
        fly(track, &setup.sim, &setup.protocol, policy, perception, None)
    };
    warn_perception_failures(&flight, track);
    flight
}

/// The protocol's average over `tracks` of `policy` from ground truth, one
/// rayon task a track (`None` without tracks).
pub fn mean_over(
    policy: &dyn oil_core::Policy,
    tracks: &[oil_sim::Track],
    setup: &crate::setup::Setup,
) -> Option<oil_sim::protocol::TrackScore> {
    let copies: Vec<(&oil_sim::Track, oil_core::BoxedPolicy)> = tracks.iter().map(|t| (t, policy.boxed_clone())).collect();
    let scores: Vec<_> = copies.into_par_iter().map(|(t, mut p)| evaluate_policy(t, setup, p.as_mut(), None).score).collect();
    oil_sim::protocol::mean_score(&scores)
}

/// Says how many frames the perception model could not use on a flight, and why.
pub fn warn_perception_failures(flight: &Flight, track: &oil_sim::Track) {
    if let Some(why) = &flight.first_failure {
        tracing::warn!(track = track.name(), frames = flight.perception_failures, first = %why, "perception failed on frames; the policy got its safe command");
    }
}

pub fn run(a: EvalArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let tracks = load_tracks(setup.vehicle, &a.tracks, if a.train { Split::Train } else { Split::Test })?;
    let policies = setup.policies(&a.policy)?;
    let perception = setup.perception_model(a.perception.as_deref())?;
    let jobs: Vec<(usize, usize)> = (0..policies.len()).flat_map(|p| (0..tracks.len()).map(move |t| (p, t))).collect();
    if let Some(dir) = &a.trace {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let (results, approaches) = fly_all(&a, &setup, &tracks, &policies, perception.as_ref(), &jobs)?;
    let approach_rows = approach_table_rows(&policies, &jobs, &approaches);
    let mut all: Vec<PolicyScores> = policies.iter().map(|p| PolicyScores { policy: p.name().to_string(), tracks: Vec::new() }).collect();
    for (&(p, _), r) in jobs.iter().zip(&results) {
        all[p].tracks.push(r.score.clone());
        if r.rejected_commands > 0 {
            tracing::warn!(
                policy = all[p].policy,
                track = r.score.name(),
                count = r.rejected_commands,
                "commands were not finite and replaced by the safe command"
            );
        }
    }
    if let Some(dir) = &a.plot {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (&(p, t), r) in jobs.iter().zip(&results) {
            let path = dir.join(format!("{}_{}.png", all[p].policy, tracks[t].name()));
            plot_trajectory(&tracks[t], r, &format!("{} on {}", all[p].policy, tracks[t].name()), &path)?;
        }
    }
    if a.json {
        let value = if all.len() == 1 {
            all[0].to_json(setup.vehicle)
        } else {
            serde_json::json!({
                "vehicle": setup.vehicle.as_str(),
                "policies": all.iter().map(|p| p.to_json(setup.vehicle)).collect::<Vec<_>>(),
            })
        };
        println!("{}", serde_json::to_string_pretty(&value)?);
        return Ok(());
    }
    let seeing = if perception.is_some() { ", waypoints from the perception network" } else { "" };
    let title = format!("{} — {} on {} tracks{seeing}", setup.vehicle.as_str().to_uppercase(), a.policy, tracks.len());
    println!("{}", markdown_table(setup.vehicle, &title, &all));
    if !approach_rows.is_empty() {
        println!(
            "### Approaches to the gates: the first waypoint's sideways error (seen − truth) over the last {APPROACH_WINDOW_S} s before each\n\n\
             (gates flown through; a gate missed: the last {APPROACH_WINDOW_S} s traced before it, the approach that ended in the crash)\n\n\
             | policy | gates | mean abs. bias (m) | jitter (m) | missed gates | their mean abs. bias (m) |\n|---|---:|---:|---:|---:|---:|\n{approach_rows}"
        );
    }
    Ok(())
}

/// Each run's approach errors, with whether the gate was passed.
type Approaches = Vec<(bool, ApproachError)>;

/// Every (policy, track) of `jobs` run by the protocol in parallel, with a
/// progress bar (hidden with `--json`); traces written with `--trace`.
fn fly_all(
    a: &EvalArgs,
    setup: &crate::setup::Setup,
    tracks: &[oil_sim::Track],
    policies: &[oil_core::BoxedPolicy],
    perception: Option<&oil_perception::PerceptionModel>,
    jobs: &[(usize, usize)],
) -> Result<(Vec<EpisodeResult>, Vec<Approaches>)> {
    let bar = ProgressBar::new(jobs.len() as u64).with_style(
        ProgressStyle::with_template("{spinner} eval {pos}/{len} runs [{elapsed_precise}] {wide_bar}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if a.json {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let runs: Vec<(usize, oil_core::BoxedPolicy)> = jobs.iter().map(|&(p, t)| (t, policies[p].boxed_clone())).collect();
    let flown = runs
        .into_par_iter()
        .map(|(t, mut policy)| -> Result<(EpisodeResult, Approaches)> {
            let flight = evaluate_flight(&tracks[t], setup, policy.as_mut(), perception, a.trace.is_some());
            let approaches = approach_errors(&flight.trace, &flight.result.gates);
            if let Some(dir) = &a.trace {
                let stem = format!("{}_{}", policy.name(), tracks[t].name());
                crate::trace::write(dir, &stem, &flight.trace, &flight.result.gates, &approaches)?;
            }
            bar.inc(1);
            let passed = flight.result.gates.iter().map(|g| g.passed);
            let approaches = passed.zip(approaches).filter_map(|(passed, e)| e.map(|e| (passed, e))).collect();
            Ok((flight.result, approaches))
        })
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    Ok(flown.into_iter().unzip())
}

/// The rows of the approach table, one per policy that passed a gate.
fn approach_table_rows(policies: &[oil_core::BoxedPolicy], jobs: &[(usize, usize)], approaches: &[Approaches]) -> String {
    let mut rows = String::new();
    for (p, policy) in policies.iter().enumerate() {
        let of_policy = || jobs.iter().zip(approaches).filter(move |((q, _), _)| *q == p).flat_map(|(_, e)| e);
        let passed = approach_summary(of_policy().filter(|(passed, _)| *passed).map(|(_, e)| e));
        let missed = approach_summary(of_policy().filter(|(passed, _)| !*passed).map(|(_, e)| e));
        if let Some((gates, bias, jitter)) = passed {
            let (n, missed_bias) = missed.map_or((0, String::new()), |(n, bias, _)| (n, format!("{bias:.3}")));
            rows.push_str(&format!("| {} | {gates} | {bias:.3} | {jitter:.3} | {n} | {missed_bias} |\n", policy.name()));
        }
    }
    rows
}
