//! `oil reproduce`: the paper's comparison end to end for one vehicle — the
//! teachers, behaviour cloning and DAgger from the best teacher and from all,
//! DDPG on the dense reward, OIL from the best teacher and from all five, and the ablations (N and the
//! teacher set) — trained on the training tracks, scored by the protocol on
//! the test tracks, over several seeds. Writes the tables (Markdown),
//! results.json, each model directory with its learning curve, and the
//! speed-coloured trajectory of every policy on every test track.

use super::train::{resolve_teachers, run_config, train};
use crate::plot::{plot_learning_curve, plot_trajectory};
use crate::report::{markdown_table, seeds_table, PolicyScores};
use crate::setup::{load_tracks, Setup, VehicleArgs};
use anyhow::{Context, Result};
use clap::Args;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use oil_core::{BoxedPolicy, VehicleKind};
use oil_learn::model_dir;
use oil_nodes::tracks::Split;
use oil_sim::protocol::{mean_score, EpisodeResult, TrackScore};
use oil_sim::Track;
use oil_train::{claim, plan, Algorithm, Claim, Job, RunConfig};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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

/// Every policy's per-track scores and their average, for results.json.
fn policies_json(all: &[(String, Vec<EpisodeResult>)]) -> serde_json::Value {
    all.iter()
        .map(|(n, r)| {
            let tracks: Vec<TrackScore> = r.iter().map(|e| e.score.clone()).collect();
            serde_json::json!({ "policy": n, "tracks": tracks, "mean": mean_score(&tracks) })
        })
        .collect()
}

/// Every policy's runs on a set of tracks, by name.
type Runs = [(String, Vec<EpisodeResult>)];

/// What every training of one `oil reproduce` shares.
struct Study<'a> {
    setup: &'a Setup,
    base: &'a RunConfig,
    train_tracks: &'a [Track],
    out: &'a Path,
    multi: MultiProgress,
    style: ProgressStyle,
}

impl Study<'_> {
    /// Trains `jb` with `seed`, saves its model directory and learning curve, and loads it back as it will run.
    fn train_job(&self, jb: &Job, seed: u64) -> Result<(String, BoxedPolicy)> {
        let mut cfg = self.base.clone();
        cfg.train.seed = seed;
        if let Some(n) = jb.rollout_steps {
            cfg.oil.rollout_steps = n;
        }
        let numbers =
            if jb.algo == Algorithm::Ddpg { Vec::new() } else { resolve_teachers(self.setup, &jb.teachers, &cfg, self.train_tracks)? };
        let bar = self.multi.add(ProgressBar::new(cfg.max_env_steps).with_style(self.style.clone()));
        bar.set_message(format!("seed {seed} {}", jb.name));
        let t = train(self.setup, &cfg, jb.algo, &numbers, self.train_tracks, None, &mut |s| bar.set_position(s.min(cfg.max_env_steps)))?;
        bar.finish_and_clear();
        let dir = self.out.join(format!("seed_{seed}")).join(&jb.name);
        let config = serde_json::json!({ "run": cfg, "simulator": self.setup.sim, "protocol": self.setup.protocol });
        model_dir::save(&dir, &t.info, &t.weights, &config, &t.metrics.to_csv())?;
        plot_learning_curve(&t.metrics, &format!("{} seed {seed}", jb.name), &dir.join("learning_curve.png"))?;
        Ok((jb.name.clone(), model_dir::load_policy(&dir, self.setup.vehicle)?))
    }
}

/// One seed's entry of results.json.
fn seed_json(seed: u64, c: &Claim, all: &Runs, unseen: Option<(&Runs, &Claim)>, unseen_tracks: &[Track]) -> serde_json::Value {
    serde_json::json!({
        "seed": seed,
        "claim_holds": c.holds(),
        "beats_every_teacher": c.beats_every_teacher(),
        "teachers_not_beaten": c.teachers_not_beaten,
        "dominated_by": c.dominated_by,
        "baselines_not_beaten": c.baselines_not_beaten,
        "policies": policies_json(all),
        "unseen": unseen.map(|(u, cu)| serde_json::json!({
            "tracks": unseen_tracks.iter().map(|t| t.name()).collect::<Vec<_>>(),
            "claim_holds": cu.holds(),
            "beats_every_teacher": cu.beats_every_teacher(),
            "teachers_not_beaten": cu.teachers_not_beaten,
            "dominated_by": cu.dominated_by,
            "policies": policies_json(u),
        })),
    })
}

/// Every seed's runs on the test tracks, and whether the claim held per seed.
struct Outcome {
    per_seed: Vec<Vec<(String, Vec<EpisodeResult>)>>,
    /// (the claim holds, OIL (all) beats every teacher), per seed.
    held: Vec<(bool, bool)>,
    held_unseen: Vec<(bool, bool)>,
}

/// The claim in words, then the tables in the paper's layout.
fn tables(a: &ReproduceArgs, vehicle: VehicleKind, seeing: &str, teacher_names: &[&str], unseen_tracks: &[Track], o: &Outcome) -> String {
    let mut md = String::new();
    let count = |h: &[(bool, bool)]| (h.iter().filter(|h| h.0).count(), h.iter().filter(|h| h.1).count());
    let (all_held, teachers_held) = count(&o.held);
    let _ = writeln!(
        md,
        "The claim (OIL (all teachers) beats every teacher on both metrics, and no baseline is better than it on both) holds in {all_held} of {} seeds; OIL (all) beats every teacher in {teachers_held} of {}.\n",
        a.seeds, a.seeds
    );
    if !unseen_tracks.is_empty() {
        let (u_all, u_teachers) = count(&o.held_unseen);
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
    let first_seed: Vec<PolicyScores> = teacher_names
        .iter()
        .filter_map(|n| o.per_seed[0].iter().find(|(m, _)| m == n))
        .map(|(n, r)| PolicyScores { policy: n.clone(), tracks: r.iter().map(|e| e.score.clone()).collect() })
        .collect();
    let v = vehicle.as_str().to_uppercase();
    md.push_str(&markdown_table(vehicle, &format!("Regular baselines — {v} (PID teachers{seeing})"), &first_seed));
    let learned = ["bc_best", "bc_all", "dagger_best", "dagger_all", "ddpg", "oil_best", "oil_all"];
    md.push('\n');
    md.push_str(&seeds_table(
        vehicle,
        &format!("Learned baselines — {v} (mean ± sd over {} seeds{seeing})", a.seeds),
        &learned,
        &o.per_seed,
    ));
    if !a.no_ablations {
        let abl = ["oil_N60", "oil_N180", "oil_N300", "oil_N600", "oil_best", "oil_teachers_1_3_4", "oil_all"];
        md.push('\n');
        md.push_str(&seeds_table(vehicle, &format!("Ablations — {v} (trajectory length N; teacher sets{seeing})"), &abl, &o.per_seed));
    }
    md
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
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let plots = a.out.join("trajectories");
    std::fs::create_dir_all(&plots)?;

    let best = resolve_teachers(&setup, "best", &base, &train_tracks)?[0];
    println!("best teacher on the training tracks: teacher{best}");
    let jobs = plan(best, !a.no_ddpg, !a.no_ablations);
    // Teachers: deterministic, evaluated once.
    let teachers = setup.teachers()?;
    let teacher_names: Vec<&str> = teachers.iter().map(|t| t.name()).collect();
    let scoring = Scoring::new(&setup, perception.as_ref(), &teachers, a.unseen)?;
    let study = Study {
        setup: &setup,
        base: &base,
        train_tracks: &train_tracks,
        out: &a.out,
        multi: MultiProgress::new(),
        style: ProgressStyle::with_template("{spinner} {msg:<28} {pos:>8}/{len} env steps [{elapsed_precise}] {wide_bar}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    };
    let mut outcome = Outcome { per_seed: Vec::new(), held: Vec::new(), held_unseen: Vec::new() };
    let mut results_json = Vec::new();
    for seed in 0..a.seeds {
        let trained: Vec<Result<(String, BoxedPolicy)>> = jobs.par_iter().map(|jb| study.train_job(jb, seed)).collect();
        let policies: Vec<(String, BoxedPolicy)> = trained.into_iter().collect::<Result<_>>()?;
        let (all, json) = scoring.score_seed(seed, &policies, &jobs, &teacher_names, &mut outcome);
        if seed == 0 {
            for (name, runs) in &all {
                for (t, r) in scoring.test_tracks.iter().zip(runs) {
                    plot_trajectory(t, r, &format!("{name} on {}", t.name()), &plots.join(format!("{name}_{}.png", t.name())))?;
                }
            }
        }
        results_json.push(json);
        outcome.per_seed.push(all);
    }
    let md = tables(&a, vehicle, seeing, &teacher_names, &scoring.unseen_tracks, &outcome);
    std::fs::write(a.out.join("tables.md"), &md)?;
    std::fs::write(a.out.join("results.json"), serde_json::to_string_pretty(&results_json)?)?;
    println!("{md}");
    println!("written: {}/tables.md, results.json, trajectories/, seed_*/<policy>/", a.out.display());
    Ok(())
}

/// The protocol on the test tracks and the unseen tracks, with the teachers' runs scored once.
struct Scoring<'a> {
    setup: &'a Setup,
    perception: Option<&'a oil_perception::PerceptionModel>,
    test_tracks: Vec<Track>,
    unseen_tracks: Vec<Track>,
    teacher_results: Vec<(String, Vec<EpisodeResult>)>,
    teacher_unseen: Vec<(String, Vec<EpisodeResult>)>,
}

impl<'a> Scoring<'a> {
    /// Scores `teachers` on the test tracks and on `unseen` generated tracks.
    fn new(
        setup: &'a Setup,
        perception: Option<&'a oil_perception::PerceptionModel>,
        teachers: &[BoxedPolicy],
        unseen: usize,
    ) -> Result<Scoring<'a>> {
        let test_tracks = load_tracks(setup.vehicle, &[], Split::Test)?;
        let unseen_tracks = oil_sim::track::generate::track_set(setup.vehicle, oil_sim::track::generate::UNSEEN_SET, unseen)?;
        let mut s = Scoring { setup, perception, test_tracks, unseen_tracks, teacher_results: Vec::new(), teacher_unseen: Vec::new() };
        let named: Vec<(String, BoxedPolicy)> = teachers.iter().map(|t| (t.name().to_string(), t.boxed_clone())).collect();
        s.teacher_results = s.evaluate_on(&s.test_tracks, &named);
        s.teacher_unseen = s.evaluate_on(&s.unseen_tracks, &named);
        Ok(s)
    }

    /// Every policy's runs on `tracks`, the policies in parallel.
    fn evaluate_on(&self, tracks: &[Track], policies: &[(String, BoxedPolicy)]) -> Vec<(String, Vec<EpisodeResult>)> {
        let copies: Vec<(String, BoxedPolicy)> = policies.iter().map(|(n, p)| (n.clone(), p.boxed_clone())).collect();
        copies
            .into_par_iter()
            .map(|(name, p)| {
                let runs = tracks
                    .iter()
                    .map(|t| {
                        let mut p = p.boxed_clone();
                        super::eval::evaluate_policy(t, self.setup, p.as_mut(), self.perception)
                    })
                    .collect();
                (name, runs)
            })
            .collect()
    }

    /// One seed's trained `policies` beside the teachers: the claim on the
    /// test and the unseen tracks (printed, and added to `outcome`), every
    /// run on the test tracks, and the seed's entry of results.json.
    fn score_seed(
        &self,
        seed: u64,
        policies: &[(String, BoxedPolicy)],
        jobs: &[Job],
        teacher_names: &[&str],
        outcome: &mut Outcome,
    ) -> (Vec<(String, Vec<EpisodeResult>)>, serde_json::Value) {
        let mut all = self.teacher_results.clone();
        all.append(&mut self.evaluate_on(&self.test_tracks, policies));
        let c = claim(&all, jobs, teacher_names);
        outcome.held.push((c.holds(), c.beats_every_teacher()));
        println!("{}", c.line(seed, ""));
        let unseen = if self.unseen_tracks.is_empty() {
            None
        } else {
            let mut u = self.teacher_unseen.clone();
            u.append(&mut self.evaluate_on(&self.unseen_tracks, policies));
            let cu = claim(&u, jobs, teacher_names);
            outcome.held_unseen.push((cu.holds(), cu.beats_every_teacher()));
            println!("{}", cu.line(seed, &format!(", {} unseen tracks", self.unseen_tracks.len())));
            Some((u, cu))
        };
        let json = seed_json(seed, &c, &all, unseen.as_ref().map(|(u, cu)| (u.as_slice(), cu)), &self.unseen_tracks);
        (all, json)
    }
}
