//! `oil tune`: chooses OIL's free parameters without looking at the test
//! tracks. Every combination of the swept `-p` values trains OIL (all
//! teachers) on the training tracks, once per seed, and is scored by the
//! protocol on validation tracks — generated tracks of a set reserved for
//! validation (never a committed track), or the training tracks themselves —
//! against the five teachers on the same tracks. It prints the trade-off
//! (each combination's mean quality and time, the teachers it beats on both
//! metrics, in how many seeds it beats them all) and names the combination
//! the rule below prefers; `--out` keeps the table and every number as JSON.
//!
//! The rule: most seeds in which it beats every teacher; then most
//! (teacher, seed) pairs beaten; then the lower mean time.

use super::eval::mean_over;
use super::train::{run_config, train};
use crate::report::{beats, mean_sd, quality, time_of};
use crate::setup::{load_tracks, Setup, VehicleArgs, NUM_TEACHERS};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use oil_core::Policy;
use oil_nodes::tracks::Split;
use oil_sim::protocol::TrackScore;
use oil_sim::track::generate;
use oil_sim::Track;
use oil_train::{Algorithm, RunConfig};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::PathBuf;

use generate::VALIDATION_SET;

/// Where the combinations are scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ValidateOn {
    /// Generated tracks of the validation set (`--validation` of them).
    Generated,
    /// The committed training tracks (the laps the learner trained on).
    Train,
}

#[derive(Args)]
pub struct TuneArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// A parameter and the values to try, `node.name:=v1,v2,...`, e.g.
    /// `supervisor.reward.alpha:=0.5,0.1` (repeatable: every combination is tried).
    #[arg(long = "sweep", value_name = "NODE.NAME:=V1,V2")]
    sweeps: Vec<String>,
    /// Seeds per combination (0, 1, ...).
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Environment-step budget of each training (default: supervisor.max_env_steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Score on generated validation tracks or on the training tracks.
    #[arg(long, value_enum, default_value_t = ValidateOn::Generated)]
    on: ValidateOn,
    /// Number of generated validation tracks.
    #[arg(long, default_value_t = 4)]
    validation: usize,
    /// Write tune.md and tune.json here.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One swept parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub name: String,
    pub values: Vec<String>,
}

/// Parses `node.name:=v1,v2,...`.
pub fn parse_sweep(s: &str) -> Result<Sweep> {
    let Some((name, values)) = s.split_once(":=") else { bail!("--sweep `{s}` must be node.name:=v1,v2,...") };
    let name = name.trim();
    if !name.contains('.') || name.starts_with('.') || name.ends_with('.') {
        bail!("--sweep `{s}`: `{name}` must be node.name, e.g. supervisor.reward.alpha");
    }
    let values: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().any(String::is_empty) {
        bail!("--sweep `{s}`: an empty value");
    }
    Ok(Sweep { name: name.to_string(), values })
}

/// Every combination of the sweeps' values, as `-p` overrides (one empty
/// combination when nothing is swept: the defaults).
pub fn combinations(sweeps: &[Sweep]) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vec![Vec::new()];
    for s in sweeps {
        out = out.into_iter().flat_map(|c| s.values.iter().map(move |v| [c.clone(), vec![format!("{}:={v}", s.name)]].concat())).collect();
    }
    out
}

/// The validation tracks.
pub fn validation_tracks(vehicle: oil_core::VehicleKind, on: ValidateOn, n: usize) -> Result<Vec<Track>> {
    match on {
        ValidateOn::Train => Ok(load_tracks(vehicle, &[], Split::Train)?),
        ValidateOn::Generated => Ok(generate::track_set(vehicle, VALIDATION_SET, n)?),
    }
}

/// The protocol's average over the validation tracks.
fn score_on(policy: &dyn Policy, tracks: &[Track], setup: &crate::setup::Setup) -> Result<TrackScore> {
    mean_over(policy, tracks, setup).context("no validation track")
}

/// One combination's results.
struct Row {
    overrides: Vec<String>,
    /// Per seed: the track average and which teachers it beats.
    seeds: Vec<(TrackScore, Vec<bool>)>,
    /// Observe phases each teacher won as t*, summed over the seeds.
    chosen: Vec<u64>,
}

impl Row {
    fn seeds_beating_all(&self) -> usize {
        self.seeds.iter().filter(|(_, b)| b.iter().all(|x| *x)).count()
    }
    fn pairs_beaten(&self) -> usize {
        self.seeds.iter().map(|(_, b)| b.iter().filter(|x| **x).count()).sum()
    }
    fn mean_time(&self) -> f64 {
        let t: Vec<f64> = self.seeds.iter().map(|(s, _)| time_of(s)).collect();
        t.iter().sum::<f64>() / t.len().max(1) as f64
    }
}

/// The index of the row the rule prefers.
fn preferred(rows: &[Row]) -> Option<usize> {
    (0..rows.len()).max_by(|&a, &b| {
        let (ra, rb) = (&rows[a], &rows[b]);
        ra.seeds_beating_all()
            .cmp(&rb.seeds_beating_all())
            .then(ra.pairs_beaten().cmp(&rb.pairs_beaten()))
            .then(rb.mean_time().total_cmp(&ra.mean_time()))
            // the earlier combination wins a full tie
            .then(b.cmp(&a))
    })
}

/// Trains OIL (all teachers) for every combination and seed, in parallel, and scores each on `validation`.
fn train_all(
    a: &TuneArgs,
    combos: &[Vec<String>],
    setups: &[(Setup, RunConfig)],
    train_tracks: &[Track],
    validation: &[Track],
    teacher_scores: &[(String, TrackScore)],
) -> Result<Vec<Row>> {
    let jobs: Vec<(usize, u64)> = (0..combos.len()).flat_map(|c| (0..a.seeds).map(move |s| (c, s))).collect();
    let multi = MultiProgress::new();
    let style = ProgressStyle::with_template("{spinner} {msg:<40} {pos:>8}/{len} env steps [{elapsed_precise}] {wide_bar}")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    let numbers: Vec<usize> = (1..=NUM_TEACHERS).collect();
    let results: Vec<Result<(TrackScore, Vec<u64>)>> = jobs
        .par_iter()
        .map(|&(c, seed)| {
            let (setup, cfg) = &setups[c];
            let mut cfg = cfg.clone();
            cfg.train.seed = seed;
            let bar = multi.add(ProgressBar::new(cfg.max_env_steps).with_style(style.clone()));
            bar.set_message(format!("#{} seed {seed}", c + 1));
            let t = train(setup, &cfg, Algorithm::Oil, &numbers, train_tracks, None, &mut |s| bar.set_position(s.min(cfg.max_env_steps)))?;
            bar.finish_and_clear();
            let policy = oil_learn::MlpPolicy::new("oil_all", setup.vehicle, t.weights);
            Ok((score_on(&policy, validation, setup)?, t.chosen))
        })
        .collect();
    let mut rows: Vec<Row> =
        combos.iter().map(|c| Row { overrides: c.clone(), seeds: Vec::new(), chosen: vec![0; NUM_TEACHERS] }).collect();
    for (&(c, _), r) in jobs.iter().zip(results) {
        let (s, chosen) = r?;
        let beaten = teacher_scores.iter().map(|(_, t)| beats(&s, t)).collect();
        rows[c].seeds.push((s, beaten));
        for (total, n) in rows[c].chosen.iter_mut().zip(chosen) {
            *total += n;
        }
    }
    Ok(rows)
}

/// The comparison table: the teachers, then each combination over its seeds.
fn table(vehicle: oil_core::VehicleKind, seeds: u64, teacher_scores: &[(String, TrackScore)], rows: &[Row]) -> String {
    let metric = match vehicle {
        oil_core::VehicleKind::Car => "error (m)",
        oil_core::VehicleKind::Uav => "gates (%)",
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| policy | {metric} | time (s) | beats (of {} seeds) | beats every teacher | rounds per seed | t* (share of rounds) |",
        seeds
    );
    let _ = writeln!(md, "|---|---:|---:|---|---:|---:|---|");
    for (name, s) in teacher_scores {
        let _ = writeln!(md, "| {name} | {:.3} | {:.2} | | | | |", quality(s), time_of(s));
    }
    for (i, r) in rows.iter().enumerate() {
        let q: Vec<f64> = r.seeds.iter().map(|(s, _)| quality(s)).collect();
        let t: Vec<f64> = r.seeds.iter().map(|(s, _)| time_of(s)).collect();
        let per_teacher: Vec<String> = teacher_scores
            .iter()
            .enumerate()
            .map(|(k, (name, _))| format!("{name} {}", r.seeds.iter().filter(|(_, b)| b[k]).count()))
            .collect();
        let label = if r.overrides.is_empty() { "defaults".to_string() } else { r.overrides.join(" ") };
        let rounds: u64 = r.chosen.iter().sum();
        let shares: Vec<String> =
            r.chosen.iter().enumerate().map(|(k, n)| format!("t{} {:.0}%", k + 1, 100.0 * *n as f64 / rounds.max(1) as f64)).collect();
        let _ = writeln!(
            md,
            "| #{} {label} | {} | {} | {} | {} of {} | {} | {} |",
            i + 1,
            mean_sd(&q, 3),
            mean_sd(&t, 2),
            per_teacher.join(", "),
            r.seeds_beating_all(),
            seeds,
            rounds / seeds,
            shares.join(" ")
        );
    }
    md
}

/// tune.md and tune.json in `out`.
fn write_out(
    out: &std::path::Path,
    vehicle: oil_core::VehicleKind,
    names: &[&str],
    teacher_scores: &[(String, TrackScore)],
    rows: &[Row],
    md: &str,
) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join("tune.md"), md)?;
    let json = serde_json::json!({
        "vehicle": vehicle.as_str(),
        "validation_tracks": names,
        "teachers": teacher_scores.iter().map(|(n, s)| serde_json::json!({"policy": n, "mean": s})).collect::<Vec<_>>(),
        "combinations": rows.iter().map(|r| serde_json::json!({
            "overrides": r.overrides,
            "seeds": r.seeds.iter().map(|(s, b)| serde_json::json!({"mean": s, "beats": b})).collect::<Vec<_>>(),
            "seeds_beating_every_teacher": r.seeds_beating_all(),
            "observe_phases_won": r.chosen,
        })).collect::<Vec<_>>(),
        "preferred": preferred(rows).map(|i| &rows[i].overrides),
    });
    std::fs::write(out.join("tune.json"), serde_json::to_string_pretty(&json)?)?;
    println!("written: {}/tune.md, tune.json", out.display());
    Ok(())
}

pub fn run(a: TuneArgs) -> Result<()> {
    let base_setup = a.vehicle.setup()?;
    let vehicle = base_setup.vehicle;
    let sweeps: Vec<Sweep> = a.sweeps.iter().map(|s| parse_sweep(s)).collect::<Result<_>>()?;
    let combos = combinations(&sweeps);
    if a.seeds == 0 {
        bail!("--seeds must be at least 1");
    }
    let train_tracks = load_tracks(vehicle, &[], Split::Train)?;
    let validation = validation_tracks(vehicle, a.on, a.validation)?;
    let names: Vec<&str> = validation.iter().map(Track::name).collect();
    println!(
        "oil tune — {vehicle}: {} combination(s) x {} seed(s), OIL (all teachers), scored on {} ({})",
        combos.len(),
        a.seeds,
        match a.on {
            ValidateOn::Generated => format!("{} generated validation tracks, set {VALIDATION_SET}", validation.len()),
            ValidateOn::Train => "the training tracks".to_string(),
        },
        names.join(", ")
    );
    let teachers = base_setup.teachers()?;
    let teacher_scores: Vec<(String, TrackScore)> =
        teachers.iter().map(|t| Ok((t.name().to_string(), score_on(t.as_ref(), &validation, &base_setup)?))).collect::<Result<_>>()?;

    // Each combination's setup, checked before anything trains.
    let setups: Vec<_> = combos
        .iter()
        .map(|c| {
            let mut args = a.vehicle.clone();
            args.overrides.extend(c.iter().cloned());
            let setup = args.setup()?;
            let mut cfg = run_config(&setup).with_context(|| format!("parameters {}", c.join(" ")))?;
            if let Some(s) = a.steps {
                cfg.max_env_steps = s;
            }
            Ok((setup, cfg))
        })
        .collect::<Result<_>>()?;
    let rows = train_all(&a, &combos, &setups, &train_tracks, &validation, &teacher_scores)?;

    let md = table(vehicle, a.seeds, &teacher_scores, &rows);
    println!("\n{md}");
    if let Some(best) = preferred(&rows) {
        let r = &rows[best];
        println!(
            "preferred: #{} {} (beats every teacher in {} of {} seeds, {} (teacher, seed) pairs; rule: seeds beating all, then pairs, then time)",
            best + 1,
            if r.overrides.is_empty() { "defaults".to_string() } else { r.overrides.join(" ") },
            r.seeds_beating_all(),
            a.seeds,
            r.pairs_beaten()
        );
    }
    if let Some(out) = &a.out {
        write_out(out, vehicle, &names, &teacher_scores, &rows, &md)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_parse_and_combine() {
        let a = parse_sweep("supervisor.reward.alpha:=0.5, 0.1").unwrap();
        assert_eq!(a, Sweep { name: "supervisor.reward.alpha".into(), values: vec!["0.5".into(), "0.1".into()] });
        let b = parse_sweep("supervisor.oil.max_rehearsals:=50,10,5").unwrap();
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0], vec!["supervisor.reward.alpha:=0.5".to_string(), "supervisor.oil.max_rehearsals:=50".into()]);
        assert_eq!(c[5], vec!["supervisor.reward.alpha:=0.1".to_string(), "supervisor.oil.max_rehearsals:=5".into()]);
        assert_eq!(combinations(&[]), vec![Vec::<String>::new()]);
        for bad in ["alpha:=1", "supervisor.alpha=1", "supervisor.alpha:=1,,2", ".x:=1"] {
            assert!(parse_sweep(bad).is_err(), "{bad}");
        }
    }

    fn car(e: f64, t: f64) -> TrackScore {
        TrackScore::Car { name: "mean".into(), error_m: e, time_s: t, resets: 0 }
    }

    #[test]
    fn the_rule_prefers_seeds_beating_all_then_pairs_then_time() {
        let row = |o: &str, seeds: Vec<(f64, Vec<bool>)>| Row {
            overrides: vec![o.into()],
            seeds: seeds.into_iter().map(|(t, b)| (car(0.1, t), b)).collect(),
            chosen: Vec::new(),
        };
        let rows = vec![
            row("a", vec![(50.0, vec![true, false]), (50.0, vec![true, true])]),
            row("b", vec![(60.0, vec![true, true]), (60.0, vec![true, true])]),
            row("c", vec![(40.0, vec![true, true]), (40.0, vec![true, false])]),
        ];
        assert_eq!(preferred(&rows), Some(1), "two seeds beating all win over one");
        let rows = vec![rows.into_iter().next().unwrap(), row("d", vec![(40.0, vec![true, false]), (40.0, vec![true, true])])];
        assert_eq!(preferred(&rows), Some(1), "a tie on seeds and pairs goes to the faster");
        assert_eq!(preferred(&[]), None);
    }

    #[test]
    fn validation_tracks_are_never_committed_ones() {
        let v = validation_tracks(oil_core::VehicleKind::Car, ValidateOn::Generated, 2).unwrap();
        let committed: Vec<Track> = load_tracks(oil_core::VehicleKind::Car, &[], Split::Test)
            .unwrap()
            .into_iter()
            .chain(load_tracks(oil_core::VehicleKind::Car, &[], Split::Train).unwrap())
            .collect();
        assert_eq!(v.len(), 2);
        assert!(v.iter().all(|t| !committed.contains(t)));
        let unseen = generate::track_set(oil_core::VehicleKind::Car, generate::UNSEEN_SET, 2).unwrap();
        assert!(unseen.iter().all(|t| !v.contains(t)), "the unseen set is not the validation set");
    }
}
