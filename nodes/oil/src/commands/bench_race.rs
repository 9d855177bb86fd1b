//! `oil bench race`: how many environment steps and how much training wall
//! time OIL (all five teachers) needs before it first beats each teacher —
//! and every teacher at once — on the average over the test tracks, both
//! metrics at once (the paper's claim). The learner is scored with the
//! protocol at every checkpoint; the time spent scoring is not counted.

use super::eval::mean_over;
use super::train::run_config;
use crate::report::beats;
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use oil_core::BoxedPolicy;
use oil_nodes::tracks::Split;
use oil_sim::protocol::TrackScore;
use oil_train::OilRun;
use std::time::Instant;

#[derive(Args)]
pub struct RaceBenchArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Environment steps between checkpoints.
    #[arg(long, default_value_t = 50_000)]
    every: u64,
    /// Environment-step budget (default: supervisor.max_env_steps, paper 800k).
    #[arg(long)]
    steps: Option<u64>,
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

fn cells(s: &TrackScore) -> (String, String) {
    match s {
        TrackScore::Car { error_m, time_s, .. } => (format!("{error_m:.3} m"), format!("{time_s:.2} s")),
        TrackScore::Uav { gates_passed, gates_total, time_s, .. } => {
            (format!("{:.1}% gates", 100.0 * *gates_passed as f64 / (*gates_total).max(1) as f64), format!("{time_s:.2} s"))
        }
    }
}

pub fn run(a: RaceBenchArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let mut cfg = run_config(&setup)?;
    cfg.train.seed = a.seed;
    if let Some(s) = a.steps {
        cfg.max_env_steps = s;
    }
    let train_tracks = load_tracks(setup.vehicle, &[], Split::Train)?;
    let test_tracks = load_tracks(setup.vehicle, &[], Split::Test)?;
    let teachers: Vec<BoxedPolicy> = setup.teachers()?;
    let teacher_scores: Vec<(String, TrackScore)> =
        teachers.iter().filter_map(|t| mean_over(t.as_ref(), &test_tracks, &setup).map(|s| (t.name().to_string(), s))).collect();
    println!("oil bench race — {} OIL (all teachers), seed {}, checkpoint every {} env steps", setup.vehicle, a.seed, a.every);
    for (name, s) in &teacher_scores {
        let (q, t) = cells(s);
        println!("  {name:<10} {q:>12} {t:>10}");
    }
    let mut run = OilRun::new(setup.vehicle, cfg.clone(), setup.sim.clone(), train_tracks, teachers);
    let bar = ProgressBar::new(cfg.max_env_steps).with_style(
        ProgressStyle::with_template("{spinner} OIL {pos}/{len} env steps [{elapsed_precise}] {wide_bar}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut first: Vec<Option<(u64, f64)>> = vec![None; teacher_scores.len()];
    let mut first_all: Option<(u64, f64)> = None;
    let mut train_secs = 0.0f64;
    println!("{:>10} {:>9} {:>12} {:>10}  beats", "env steps", "train s", "quality", "time");
    let mut checkpoint = 0u64;
    while run.env_steps < cfg.max_env_steps {
        checkpoint += a.every.max(1);
        let t = Instant::now();
        run.run_until(checkpoint, &mut |r| bar.set_position(r.env_steps.min(cfg.max_env_steps)))?;
        train_secs += t.elapsed().as_secs_f64();
        let Some(s) = mean_over(&run.learner.policy(), &test_tracks, &setup) else { break };
        let beaten: Vec<usize> = teacher_scores.iter().enumerate().filter(|(_, (_, ts))| beats(&s, ts)).map(|(i, _)| i).collect();
        for &i in &beaten {
            first[i].get_or_insert((run.env_steps, train_secs));
        }
        if beaten.len() == teacher_scores.len() {
            first_all.get_or_insert((run.env_steps, train_secs));
        }
        let (q, tm) = cells(&s);
        let names: Vec<&str> = beaten.iter().map(|&i| teacher_scores[i].0.as_str()).collect();
        let beats = if names.is_empty() { "-".to_string() } else { names.join(" ") };
        bar.suspend(|| println!("{:>10} {:>9.1} {q:>12} {tm:>10}  {beats}", run.env_steps, train_secs));
    }
    bar.finish_and_clear();
    println!("\nfirst checkpoint at which OIL beats (both metrics of the test-track average):");
    for ((name, _), f) in teacher_scores.iter().zip(&first) {
        match f {
            Some((steps, secs)) => println!("  {name:<10} after {steps:>8} env steps, {secs:>7.1} s of training"),
            None => println!("  {name:<10} not within {} env steps", cfg.max_env_steps),
        }
    }
    match first_all {
        Some((steps, secs)) => println!("  every teacher: after {steps} env steps, {secs:.1} s of training"),
        None => println!("  every teacher: not within {} env steps ({train_secs:.1} s of training)", cfg.max_env_steps),
    }
    Ok(())
}
