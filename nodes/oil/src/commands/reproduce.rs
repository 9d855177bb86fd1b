//! `oil reproduce`: the paper's comparison end to end for one vehicle — the
//! teachers, behaviour cloning and DAgger from the best teacher and from all,
//! DDPG on the dense reward, OIL from the best teacher and from all five, and the ablations (N and the
//! teacher set) — trained on the training tracks, scored by the protocol on
//! the test tracks, over several seeds. Writes the tables (Markdown),
//! results.json, each model directory with its learning curve, and the
//! speed-coloured trajectory of every policy on every test track.

use super::train::{resolve_teachers, run_config, train};
use crate::defaults::Split;
use crate::plot::{plot_learning_curve, plot_trajectory};
use crate::report::{beats, markdown_table, seeds_table, PolicyScores};
use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use oil_core::BoxedPolicy;
use oil_learn::model_dir;
use oil_sim::protocol::{mean_score, EpisodeResult, TrackScore};
use oil_train::Algorithm;
use rayon::prelude::*;
use std::fmt::Write as _;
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
    /// Also score every policy on this many generated tracks that nobody
    /// tunes on (`oil tune` validates on another set) and say whether the
    /// claim holds there too.
    #[arg(long, default_value_t = 0)]
    unseen: usize,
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

/// The claim on one set of tracks (issue 22's reading of the paper's):
/// OIL (all) beats every teacher on both metrics of the track average, and
/// no baseline (the non-ablation learners) is better than it on both.
#[derive(Debug, Clone, PartialEq)]
struct Claim {
    /// Teachers OIL (all) does not beat on both metrics.
    teachers_not_beaten: Vec<String>,
    /// Baselines better than OIL (all) on both metrics.
    dominated_by: Vec<String>,
    /// Baselines OIL (all) does not beat on both metrics (the strictest
    /// reading: better than every policy on both).
    baselines_not_beaten: Vec<String>,
    /// No OIL (all) run to judge.
    missing: bool,
}

impl Claim {
    fn holds(&self) -> bool {
        !self.missing && self.teachers_not_beaten.is_empty() && self.dominated_by.is_empty()
    }
    fn beats_every_teacher(&self) -> bool {
        !self.missing && self.teachers_not_beaten.is_empty()
    }
}

fn claim(all: &[(String, Vec<EpisodeResult>)], jobs: &[Job], teacher_names: &[&str]) -> Claim {
    let means: Vec<(String, TrackScore)> = all
        .iter()
        .filter(|(n, _)| !jobs.iter().any(|j| j.ablation && &j.name == n))
        .filter_map(|(n, r)| mean_score(&r.iter().map(|e| e.score.clone()).collect::<Vec<_>>()).map(|m| (n.clone(), m)))
        .collect();
    let Some(oil) = means.iter().find(|(n, _)| n == "oil_all").map(|(_, m)| m.clone()) else {
        return Claim { teachers_not_beaten: Vec::new(), dominated_by: Vec::new(), baselines_not_beaten: Vec::new(), missing: true };
    };
    let others = means.iter().filter(|(n, _)| n != "oil_all");
    let (teachers, baselines): (Vec<_>, Vec<_>) = others.partition(|(n, _)| teacher_names.contains(&n.as_str()));
    let names = |v: Vec<&(String, TrackScore)>| v.into_iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    Claim {
        teachers_not_beaten: names(teachers.iter().copied().filter(|(_, t)| !beats(&oil, t)).collect()),
        dominated_by: names(baselines.iter().copied().filter(|(_, b)| beats(b, &oil)).collect()),
        baselines_not_beaten: names(baselines.iter().copied().filter(|(_, b)| !beats(&oil, b)).collect()),
        missing: false,
    }
}

/// Every policy's per-track scores and their average, for results.json.
fn policies_json(all: &[(String, Vec<EpisodeResult>)]) -> serde_json::Value {
    all.iter()
        .map(|(n, r)| {
            let tracks: Vec<TrackScore> = r.iter().map(|e| e.score.clone()).collect();
            serde_json::json!({ "policy": n, "tracks": tracks, "mean": mean_score(&tracks) })
        })
        .collect()
}

fn claim_line(seed: u64, on: &str, c: &Claim) -> String {
    if c.missing {
        return format!("seed {seed}{on}: no OIL (all teachers) run to judge");
    }
    let list = |v: &[String]| if v.is_empty() { String::new() } else { format!(" (not: {})", v.join(", ")) };
    format!(
        "seed {seed}{on}: OIL (all teachers) beats every teacher on both metrics: {}{}; no baseline better on both: {}{} => claim {}; better than every baseline on both too: {}{}",
        if c.beats_every_teacher() { "yes" } else { "no" },
        list(&c.teachers_not_beaten),
        if c.dominated_by.is_empty() { "yes" } else { "no" },
        list(&c.dominated_by),
        if c.holds() { "holds" } else { "does not hold" },
        if c.baselines_not_beaten.is_empty() { "yes" } else { "no" },
        list(&c.baselines_not_beaten),
    )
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
    let unseen_tracks = oil_sim::track::generate::track_set(vehicle, oil_sim::track::generate::UNSEEN_SET, a.unseen)?;
    let evaluate_on = |tracks: &[oil_sim::Track], policies: &[(String, BoxedPolicy)]| -> Vec<(String, Vec<EpisodeResult>)> {
        let copies: Vec<(String, BoxedPolicy)> = policies.iter().map(|(n, p)| (n.clone(), p.boxed_clone())).collect();
        copies
            .into_par_iter()
            .map(|(name, p)| {
                let runs = tracks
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
    let teacher_policies: Vec<(String, BoxedPolicy)> = teachers.iter().map(|t| (t.name().to_string(), t.boxed_clone())).collect();
    let teacher_results = evaluate_on(&test_tracks, &teacher_policies);
    let teacher_unseen = evaluate_on(&unseen_tracks, &teacher_policies);
    let teacher_names: Vec<&str> = teachers.iter().map(|t| t.name()).collect();

    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{spinner} {msg:<28} {pos:>8}/{len} env steps [{elapsed_precise}] {wide_bar}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    let mut per_seed: Vec<Vec<(String, Vec<EpisodeResult>)>> = Vec::new();
    let mut results_json = Vec::new();
    // Per seed, on the test and the unseen tracks: (the claim holds, OIL (all) beats every teacher).
    let mut held: Vec<(bool, bool)> = Vec::new();
    let mut held_unseen: Vec<(bool, bool)> = Vec::new();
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
        let mut learned = evaluate_on(&test_tracks, &policies);
        let mut all = teacher_results.clone();
        all.append(&mut learned);
        let c = claim(&all, &jobs, &teacher_names);
        held.push((c.holds(), c.beats_every_teacher()));
        println!("{}", claim_line(seed, "", &c));
        let unseen = if unseen_tracks.is_empty() {
            None
        } else {
            let mut u = teacher_unseen.clone();
            u.append(&mut evaluate_on(&unseen_tracks, &policies));
            let cu = claim(&u, &jobs, &teacher_names);
            held_unseen.push((cu.holds(), cu.beats_every_teacher()));
            println!("{}", claim_line(seed, &format!(", {} unseen tracks", unseen_tracks.len()), &cu));
            Some((u, cu))
        };
        if seed == 0 {
            for (name, runs) in &all {
                for (t, r) in test_tracks.iter().zip(runs) {
                    plot_trajectory(t, r, &format!("{name} on {}", t.name()), &plots.join(format!("{name}_{}.png", t.name())))?;
                }
            }
        }
        results_json.push(serde_json::json!({
            "seed": seed,
            "claim_holds": c.holds(),
            "beats_every_teacher": c.beats_every_teacher(),
            "teachers_not_beaten": c.teachers_not_beaten,
            "dominated_by": c.dominated_by,
            "baselines_not_beaten": c.baselines_not_beaten,
            "policies": policies_json(&all),
            "unseen": unseen.as_ref().map(|(u, cu)| serde_json::json!({
                "tracks": unseen_tracks.iter().map(|t| t.name()).collect::<Vec<_>>(),
                "claim_holds": cu.holds(),
                "beats_every_teacher": cu.beats_every_teacher(),
                "teachers_not_beaten": cu.teachers_not_beaten,
                "dominated_by": cu.dominated_by,
                "policies": policies_json(u),
            })),
        }));
        per_seed.push(all);
    }
    // Tables in the paper's layout.
    let mut md = String::new();
    let (all_held, teachers_held) = (held.iter().filter(|h| h.0).count(), held.iter().filter(|h| h.1).count());
    let _ = writeln!(
        md,
        "The claim (OIL (all teachers) beats every teacher on both metrics, and no baseline is better than it on both) holds in {all_held} of {} seeds; OIL (all) beats every teacher in {teachers_held} of {}.\n",
        a.seeds, a.seeds
    );
    if !unseen_tracks.is_empty() {
        let (u_all, u_teachers) = (held_unseen.iter().filter(|h| h.0).count(), held_unseen.iter().filter(|h| h.1).count());
        let names: Vec<&str> = unseen_tracks.iter().map(|t| t.name()).collect();
        let _ = writeln!(
            md,
            "On {} unseen generated tracks ({}): the claim holds in {u_all} of {} seeds; OIL (all) beats every teacher in {u_teachers} of {}.\n",
            names.len(),
            names.join(", "),
            a.seeds,
            a.seeds
        );
    }
    let scores = |names: &[&str], seed: usize| -> Vec<PolicyScores> {
        names
            .iter()
            .filter_map(|n| per_seed[seed].iter().find(|(m, _)| m == n))
            .map(|(n, r)| PolicyScores { policy: n.clone(), tracks: r.iter().map(|e| e.score.clone()).collect() })
            .collect()
    };
    let tn = &teacher_names;
    md.push_str(&markdown_table(
        vehicle,
        &format!("Regular baselines — {} (PID teachers{seeing})", vehicle.as_str().to_uppercase()),
        &scores(tn, 0),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, error_m: f64, time_s: f64) -> (String, Vec<EpisodeResult>) {
        let score = TrackScore::Car { name: "t".into(), error_m, time_s, resets: 0 };
        let r = EpisodeResult { score, trajectory: Vec::new(), steps: 0, rejected_commands: 0, terminals: Vec::new(), gates: Vec::new() };
        (name.to_string(), vec![r])
    }

    #[test]
    fn the_claim_needs_every_teacher_beaten_and_no_baseline_better_on_both() {
        let jobs = vec![job("dagger_all", Algorithm::Dagger, "all", None, false), job("oil_N60", Algorithm::Oil, "all", Some(60), true)];
        let teachers = ["teacher1", "teacher2"];
        let mut all =
            vec![run("teacher1", 0.13, 66.0), run("teacher2", 0.47, 53.5), run("oil_all", 0.10, 51.3), run("dagger_all", 0.24, 45.4)];
        all.push(run("oil_N60", 0.01, 10.0)); // an ablation is not a baseline
        let c = claim(&all, &jobs, &teachers);
        assert!(c.holds() && c.beats_every_teacher(), "{c:?}");
        assert_eq!(c.baselines_not_beaten, ["dagger_all"], "faster, less precise: not dominated, not beaten");
        assert!(claim_line(0, "", &c).contains("claim holds"));
        // a baseline better on both breaks it
        all[3] = run("dagger_all", 0.09, 45.4);
        let c = claim(&all, &jobs, &teachers);
        assert!(!c.holds() && c.beats_every_teacher() && c.dominated_by == ["dagger_all"], "{c:?}");
        // so does a teacher not beaten on both
        all[3] = run("dagger_all", 0.24, 45.4);
        all[1] = run("teacher2", 0.47, 50.0);
        let c = claim(&all, &jobs, &teachers);
        assert!(!c.holds() && c.teachers_not_beaten == ["teacher2"], "{c:?}");
        assert!(claim(&all[..2], &jobs, &teachers).missing);
    }
}
