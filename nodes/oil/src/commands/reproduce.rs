//! `oil reproduce`: the paper's comparison end to end for one vehicle — the
//! teachers, behaviour cloning and DAgger from the best teacher and from all,
//! DDPG on the dense reward, OIL from the best teacher and from all five, and the ablations (N and the
//! teacher set) — trained on the training tracks, scored by the protocol on
//! the test tracks, over several seeds. Writes the tables (Markdown),
//! results.json, each model directory with its learning curve, and the
//! speed-coloured trajectory of every policy on every test track.

use super::train::{resolve_teachers, run_config, train};
use crate::defaults::Split;
use crate::model_dir;
use crate::plot::{plot_learning_curve, plot_trajectory};
use crate::report::{beats, markdown_table, seeds_table, PolicyScores};
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use oil_core::BoxedPolicy;
use oil_sim::protocol::{mean_score, EpisodeResult, TrackScore};
use oil_train::Algorithm;
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Number of seeds (0, 1, ...).
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Environment-step budget of every learned policy (default: supervisor.max_env_steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Skip the ablations (N and teacher sets).
    #[arg(long)]
    no_ablations: bool,
    /// Skip the DDPG baseline (the slowest to train: one update per environment step).
    #[arg(long)]
    no_ddpg: bool,
    /// Evaluate every policy (teachers and learners) from the waypoints this
    /// perception model predicts from the rendered camera, as in the paper;
    /// the tables say so. Training is unchanged (ground truth), so a run with
    /// and one without give the two tables side by side for the same networks.
    #[arg(long)]
    perception: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
}

struct Job {
    name: String,
    algo: Algorithm,
    teachers: String,
    rollout_steps: Option<usize>,
    ablation: bool,
}

fn job(name: &str, algo: Algorithm, teachers: &str, rollout_steps: Option<usize>, ablation: bool) -> Job {
    Job { name: name.into(), algo, teachers: teachers.into(), rollout_steps, ablation }
}

/// Does OIL (all) beat every other policy on both metrics of the track average?
fn claim_holds(oil: &TrackScore, others: &[(String, TrackScore)]) -> (bool, Vec<String>) {
    let mut beaten_by = Vec::new();
    for (name, o) in others {
        if !beats(oil, o) {
            beaten_by.push(name.clone());
        }
    }
    (beaten_by.is_empty(), beaten_by)
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let vehicle = setup.vehicle;
    let mut base = run_config(&setup)?;
    if let Some(s) = a.steps {
        base.max_env_steps = s;
    }
    let perception = setup.perception_model(a.perception.as_deref())?;
    let seeing = if perception.is_some() { ", waypoints from the perception network" } else { "" };
    let train_tracks = load_tracks(vehicle, &[], Split::Train)?;
    let test_tracks = load_tracks(vehicle, &[], Split::Test)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let plots = a.out.join("trajectories");
    std::fs::create_dir_all(&plots)?;

    let best = resolve_teachers(&setup, "best", &base, &train_tracks)?[0];
    println!("best teacher on the training tracks: teacher{best}");
    let mut jobs = vec![
        job("bc_best", Algorithm::Bc, &best.to_string(), None, false),
        job("bc_all", Algorithm::Bc, "all", None, false),
        job("dagger_best", Algorithm::Dagger, &best.to_string(), None, false),
        job("dagger_all", Algorithm::Dagger, "all", None, false),
    ];
    if !a.no_ddpg {
        jobs.push(job("ddpg", Algorithm::Ddpg, "none", None, false));
    }
    jobs.extend([job("oil_best", Algorithm::Oil, &best.to_string(), None, false), job("oil_all", Algorithm::Oil, "all", None, false)]);
    if !a.no_ablations {
        for n in [60, 180, 300, 600] {
            jobs.push(job(&format!("oil_N{n}"), Algorithm::Oil, "all", Some(n), true));
        }
        jobs.push(job("oil_teachers_1_3_4", Algorithm::Oil, "1,3,4", None, true));
    }

    // Teachers: deterministic, evaluated once.
    let teachers = setup.teachers()?;
    let evaluate_all = |policies: Vec<(String, BoxedPolicy)>| -> Vec<(String, Vec<EpisodeResult>)> {
        policies
            .into_par_iter()
            .map(|(name, p)| {
                let runs = test_tracks
                    .iter()
                    .map(|t| {
                        let mut p = p.boxed_clone();
                        super::eval::evaluate_policy(t, &setup, p.as_mut(), perception.as_ref())
                    })
                    .collect();
                (name, runs)
            })
            .collect()
    };
    let teacher_results = evaluate_all(teachers.iter().map(|t| (t.name().to_string(), t.boxed_clone())).collect());

    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{spinner} {msg:<28} {pos:>8}/{len} env steps [{elapsed_precise}] {wide_bar}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    let mut per_seed: Vec<Vec<(String, Vec<EpisodeResult>)>> = Vec::new();
    let mut results_json = Vec::new();
    for seed in 0..a.seeds {
        let work: Vec<(usize, u64)> = (0..jobs.len()).map(|j| (j, seed)).collect();
        let trained: Vec<Result<(String, BoxedPolicy)>> = work
            .par_iter()
            .map(|&(j, seed)| {
                let jb = &jobs[j];
                let mut cfg = base.clone();
                cfg.train.seed = seed;
                if let Some(n) = jb.rollout_steps {
                    cfg.oil.rollout_steps = n;
                }
                let numbers =
                    if jb.algo == Algorithm::Ddpg { Vec::new() } else { resolve_teachers(&setup, &jb.teachers, &cfg, &train_tracks)? };
                let bar = multi.add(ProgressBar::new(cfg.max_env_steps).with_style(style.clone()));
                bar.set_message(format!("seed {seed} {}", jb.name));
                let t = train(&setup, &cfg, jb.algo, &numbers, &train_tracks, &mut |s| bar.set_position(s.min(cfg.max_env_steps)))?;
                bar.finish_and_clear();
                let dir = a.out.join(format!("seed_{seed}")).join(&jb.name);
                let config = serde_json::json!({ "run": cfg, "simulator": setup.sim, "protocol": setup.protocol });
                model_dir::save(&dir, &t.info, &t.weights, &config, &t.metrics.to_csv())?;
                plot_learning_curve(&t.metrics, &format!("{} seed {seed}", jb.name), &dir.join("learning_curve.png"))?;
                let policy = model_dir::load_policy(&dir, vehicle)?;
                Ok((jb.name.clone(), policy))
            })
            .collect();
        let policies: Vec<(String, BoxedPolicy)> = trained.into_iter().collect::<Result<_>>()?;
        let mut learned = evaluate_all(policies);
        let mut all = teacher_results.clone();
        all.append(&mut learned);
        // Does OIL (all) beat every teacher and every non-ablation baseline?
        let means: Vec<(String, TrackScore)> = all
            .iter()
            .filter(|(n, _)| !jobs.iter().any(|j| j.ablation && &j.name == n))
            .filter_map(|(n, r)| mean_score(&r.iter().map(|e| e.score.clone()).collect::<Vec<_>>()).map(|m| (n.clone(), m)))
            .collect();
        let oil = means.iter().find(|(n, _)| n == "oil_all").map(|(_, m)| m.clone());
        let others: Vec<(String, TrackScore)> = means.iter().filter(|(n, _)| n != "oil_all").cloned().collect();
        let (holds, beaten_by) = oil.as_ref().map(|o| claim_holds(o, &others)).unwrap_or((false, vec!["(no OIL run)".into()]));
        println!(
            "seed {seed}: OIL (all teachers) beats every teacher and baseline on both metrics: {}{}",
            if holds { "yes" } else { "no" },
            if holds { String::new() } else { format!(" (not better than: {})", beaten_by.join(", ")) }
        );
        if seed == 0 {
            for (name, runs) in &all {
                for (t, r) in test_tracks.iter().zip(runs) {
                    plot_trajectory(t, r, &format!("{name} on {}", t.name()), &plots.join(format!("{name}_{}.png", t.name())))?;
                }
            }
        }
        results_json.push(serde_json::json!({
            "seed": seed,
            "claim_holds": holds,
            "not_beaten": beaten_by,
            "policies": all.iter().map(|(n, r)| serde_json::json!({
                "policy": n,
                "tracks": r.iter().map(|e| &e.score).collect::<Vec<_>>(),
                "mean": mean_score(&r.iter().map(|e| e.score.clone()).collect::<Vec<_>>()),
            })).collect::<Vec<_>>(),
        }));
        per_seed.push(all);
    }
    // Tables in the paper's layout.
    let mut md = String::new();
    let scores = |names: &[&str], seed: usize| -> Vec<PolicyScores> {
        names
            .iter()
            .filter_map(|n| per_seed[seed].iter().find(|(m, _)| m == n))
            .map(|(n, r)| PolicyScores { policy: n.clone(), tracks: r.iter().map(|e| e.score.clone()).collect() })
            .collect()
    };
    let teacher_names: Vec<String> = teachers.iter().map(|t| t.name().to_string()).collect();
    let tn: Vec<&str> = teacher_names.iter().map(String::as_str).collect();
    md.push_str(&markdown_table(
        vehicle,
        &format!("Regular baselines — {} (PID teachers{seeing})", vehicle.as_str().to_uppercase()),
        &scores(&tn, 0),
    ));
    let learned = ["bc_best", "bc_all", "dagger_best", "dagger_all", "ddpg", "oil_best", "oil_all"];
    md.push('\n');
    md.push_str(&seeds_table(
        vehicle,
        &format!("Learned baselines — {} (mean ± sd over {} seeds{seeing})", vehicle.as_str().to_uppercase(), a.seeds),
        &learned,
        &per_seed,
    ));
    if !a.no_ablations {
        let abl = ["oil_N60", "oil_N180", "oil_N300", "oil_N600", "oil_best", "oil_teachers_1_3_4", "oil_all"];
        md.push('\n');
        md.push_str(&seeds_table(
            vehicle,
            &format!("Ablations — {} (trajectory length N; teacher sets{seeing})", vehicle.as_str().to_uppercase()),
            &abl,
            &per_seed,
        ));
    }
    std::fs::write(a.out.join("tables.md"), &md)?;
    std::fs::write(a.out.join("results.json"), serde_json::to_string_pretty(&results_json)?)?;
    println!("{md}");
    println!("written: {}/tables.md, results.json, trajectories/, seed_*/<policy>/", a.out.display());
    Ok(())
}
