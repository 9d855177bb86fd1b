//! `oil train`: OIL, behaviour cloning, DAgger or DDPG on the training tracks,
//! writing a model directory (ONNX + safetensors, config, metrics, curve).
//! The output folder is checked first (writable, room for what the run
//! writes). An OIL run keeps a checkpoint in it (`checkpoint.oil`, every
//! `--checkpoint-s` seconds, between rounds); `--resume DIR` continues a
//! killed run from it, with the same flags, to the same model as an
//! uninterrupted run.

use crate::plot::plot_learning_curve;
use crate::setup::{load_tracks, Setup, VehicleArgs, NUM_TEACHERS};
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use oil_core::BoxedPolicy;
use oil_learn::model_dir::{self, ModelInfo};
use oil_nodes::tracks::Split;
use oil_train::{behaviour_cloning, dagger, ddpg, Algorithm, Metrics, OilRun, RunConfig};
use std::path::PathBuf;

#[derive(Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub vehicle: VehicleArgs,
    /// oil, bc, dagger or ddpg.
    #[arg(long, default_value = "oil")]
    pub algo: Algorithm,
    /// Teachers to learn from: a list like 1,3,4, `all`, or `best` (ranked on the training tracks); DDPG uses none.
    #[arg(long, default_value = "all")]
    pub teachers: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Environment-step budget (default: supervisor.max_env_steps, paper 800k).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Training track file (repeatable; default: the 6 committed training tracks).
    #[arg(long = "track")]
    pub tracks: Vec<PathBuf>,
    /// Output model directory.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the OIL run whose output directory is DIR from its checkpoint
    /// (give the flags it was started with; another run's is refused).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// OIL: seconds between checkpoints (0 = after every round).
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_s: f64,
    /// OIL: keep no checkpoint (a killed run starts over).
    #[arg(long)]
    pub no_checkpoints: bool,
}

/// How an OIL run keeps its checkpoint.
pub struct Checkpoints {
    /// The file.
    pub path: PathBuf,
    /// What the run was started with (checked on resume).
    pub run: String,
    /// Between checkpoints; None = none kept.
    pub every: Option<std::time::Duration>,
    /// Continue from the file.
    pub resume: bool,
}

/// The most the output folder will hold: the model files and, for OIL with
/// checkpoints, two checkpoints at once (the old and the new) of a dataset
/// of up to one sample per environment step (MessagePack: 5 bytes a value).
fn bytes_needed(cfg: &RunConfig, vehicle: oil_core::VehicleKind, checkpoints: bool) -> u64 {
    let model = 4_000_000 + 100 * cfg.max_env_steps / 10;
    if !checkpoints {
        return model;
    }
    let per_sample = 5 * (oil_learn::feature_len(vehicle) + vehicle.command_len()) as u64;
    model + 2 * (cfg.max_env_steps * per_sample + 1_000_000)
}

/// The run configuration from the `supervisor` section over the defaults.
pub fn run_config(setup: &Setup) -> Result<RunConfig> {
    Ok(oil_nodes::supervisor::run_config(&setup.file, &setup.overrides, setup.vehicle)?)
}

/// Resolves `--teachers` to 1-based teacher numbers.
pub fn resolve_teachers(setup: &Setup, spec: &str, cfg: &RunConfig, tracks: &[oil_sim::Track]) -> Result<Vec<usize>> {
    let all = || (1..=NUM_TEACHERS).map(|k| oil_nodes::config::teacher(&setup.file, &setup.overrides, setup.vehicle, k)).collect();
    Ok(oil_nodes::supervisor::resolve_teachers(spec, &all, &setup.sim, cfg, tracks)?)
}

pub fn run(a: TrainArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let mut cfg = run_config(&setup)?;
    cfg.train.seed = a.seed;
    if let Some(s) = a.steps {
        cfg.max_env_steps = s;
    }
    let tracks = load_tracks(setup.vehicle, &a.tracks, Split::Train)?;
    let out = a.out.clone().or_else(|| a.resume.clone()).context("--out DIR or --resume DIR")?;
    if a.resume.is_some() && a.algo != Algorithm::Oil {
        bail!("--resume: only OIL runs keep checkpoints ({} runs are short: start it again)", a.algo);
    }
    if !(a.checkpoint_s.is_finite() && a.checkpoint_s >= 0.0) {
        bail!("--checkpoint-s {}: seconds, 0 or more", a.checkpoint_s);
    }
    let keep = a.algo == Algorithm::Oil && !a.no_checkpoints;
    crate::run_dir::check_out_dir(&out, bytes_needed(&cfg, setup.vehicle, keep))?;
    let path = crate::run_dir::checkpoint_path(&out);
    if a.resume.is_some() && !path.exists() {
        let finished = if out.join("model.json").exists() { " (model.json is there: the run finished)" } else { "" };
        bail!("--resume {}: no checkpoint {}{finished}", out.display(), path.display());
    }
    let numbers = if a.algo == Algorithm::Ddpg { Vec::new() } else { resolve_teachers(&setup, &a.teachers, &cfg, &tracks)? };
    let names: Vec<&str> = tracks.iter().map(|t| t.name()).collect();
    let run = serde_json::json!({ "vehicle": setup.vehicle, "algo": a.algo.to_string(), "teachers": numbers, "tracks": names, "run": cfg, "simulator": setup.sim });
    let checkpoints = Checkpoints {
        path,
        run: run.to_string(),
        every: keep.then(|| std::time::Duration::from_secs_f64(a.checkpoint_s)),
        resume: a.resume.is_some(),
    };
    let bar = ProgressBar::new(cfg.max_env_steps).with_style(
        ProgressStyle::with_template("{spinner} {msg} {pos}/{len} env steps [{elapsed_precise}<{eta_precise}] {wide_bar}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} {}", a.algo, setup.vehicle));
    let trained =
        train(&setup, &cfg, a.algo, &numbers, &tracks, Some(&checkpoints), &mut |steps| bar.set_position(steps.min(cfg.max_env_steps)))?;
    bar.finish_and_clear();
    let (weights, info) = (&trained.weights, &trained.info);
    let config = serde_json::json!({ "run": cfg, "simulator": setup.sim, "protocol": setup.protocol });
    model_dir::save(&out, info, weights, &config, &trained.metrics.to_csv())?;
    plot_learning_curve(&trained.metrics, &format!("{} {} (seed {})", a.algo, setup.vehicle, a.seed), &out.join("learning_curve.png"))?;
    // The model is written: the run is over, and its checkpoint of no more use.
    if checkpoints.path.exists() {
        std::fs::remove_file(&checkpoints.path).with_context(|| format!("removing {}", checkpoints.path.display()))?;
    }
    println!(
        "{} on {}: {} env steps, {} updates, {} samples -> {}",
        a.algo,
        setup.vehicle,
        info.env_steps,
        info.updates,
        info.samples,
        out.display()
    );
    if !trained.chosen.is_empty() {
        let counts: Vec<String> = info.teachers.iter().zip(&trained.chosen).map(|(k, n)| format!("teacher{k} {n}")).collect();
        println!("observe phases won by: {}", counts.join(", "));
    }
    Ok(())
}

/// A trained controller and what it took.
pub struct Trained {
    pub weights: oil_learn::MlpWeights,
    pub info: ModelInfo,
    pub metrics: Metrics,
    /// OIL: times each teacher was chosen as t*.
    pub chosen: Vec<u64>,
}

/// OIL's run, round by round, keeping its checkpoint as `checkpoints` says
/// (and resuming from it when told to).
fn run_oil(run: &mut OilRun, checkpoints: Option<&Checkpoints>, tick: &mut dyn FnMut(u64)) -> Result<()> {
    let Some(c) = checkpoints else {
        return run.run(&mut |r| tick(r.env_steps)).context("OIL training");
    };
    if c.resume {
        let bytes = std::fs::read(&c.path).with_context(|| format!("reading {}", c.path.display()))?;
        run.resume_from(&bytes, &c.run).with_context(|| format!("resuming from {}", c.path.display()))?;
        eprintln!("resuming from {} at {} env steps (round {})", c.path.display(), run.env_steps, run.rounds);
        tick(run.env_steps);
    }
    let mut last = std::time::Instant::now();
    while run.env_steps < run.cfg.max_env_steps {
        // One round: every round takes steps, so this ends after the next.
        run.run_until(run.env_steps + 1, &mut |r| tick(r.env_steps)).context("OIL training")?;
        if let Some(every) = c.every {
            if run.env_steps < run.cfg.max_env_steps && last.elapsed() >= every {
                let bytes = run.checkpoint(&c.run).context("making the checkpoint")?;
                crate::run_dir::write_atomic(&c.path, &bytes)?;
                tracing::debug!(env_steps = run.env_steps, bytes = bytes.len(), "checkpoint written");
                last = std::time::Instant::now();
            }
        }
    }
    Ok(())
}

/// Trains `algo` from the teachers numbered `numbers` on `tracks`; OIL keeps
/// (or resumes from) `checkpoints`.
pub fn train(
    setup: &Setup,
    cfg: &RunConfig,
    algo: Algorithm,
    numbers: &[usize],
    tracks: &[oil_sim::Track],
    checkpoints: Option<&Checkpoints>,
    tick: &mut dyn FnMut(u64),
) -> Result<Trained> {
    let teachers: Vec<BoxedPolicy> = numbers.iter().map(|k| setup.teacher(*k)).collect::<Result<_>>()?;
    let (weights, metrics, env_steps, updates, samples, chosen) = match algo {
        Algorithm::Oil => {
            let mut run = OilRun::new(setup.vehicle, cfg.clone(), setup.sim.clone(), tracks.to_vec(), teachers);
            run_oil(&mut run, checkpoints, tick)?;
            tracing::info!(chosen = ?run.chosen, "times each teacher was t*");
            let l = &run.learner;
            (l.trainer.weights(), run.metrics, run.env_steps, l.trainer.updates(), l.data.len(), run.chosen)
        }
        Algorithm::Bc | Algorithm::Dagger => {
            let r = if algo == Algorithm::Bc {
                behaviour_cloning(setup.vehicle, cfg, &setup.sim, tracks, &teachers, tick)
            } else {
                dagger(setup.vehicle, cfg, &setup.sim, tracks, &teachers, tick)
            };
            let l = &r.learner;
            (l.trainer.weights(), r.metrics, r.env_steps, l.trainer.updates(), l.data.len(), Vec::new())
        }
        Algorithm::Ddpg => {
            let r = ddpg(setup.vehicle, cfg, &setup.sim, tracks, tick);
            tracing::info!(episodes = r.episodes, "DDPG episodes");
            (r.actor, r.metrics, r.env_steps, r.updates, r.samples, Vec::new())
        }
    };
    let info = ModelInfo {
        vehicle: setup.vehicle,
        algorithm: algo.to_string(),
        teachers: numbers.to_vec(),
        seed: cfg.train.seed,
        env_steps,
        updates,
        samples,
        inputs: weights.inputs(),
        outputs: weights.outputs(),
        feature_version: oil_learn::FEATURE_VERSION,
    };
    Ok(Trained { weights, info, metrics, chosen })
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_core::VehicleKind;
    use oil_params::ParamFile;

    #[test]
    fn the_supervisor_nodes_own_parameters_in_its_section_are_not_taken_for_oils_configuration() {
        // As ROS 2 reads a parameter file, the supervisor section holds the node's
        // parameters (rollouts, bag, ...) beside OIL's; every command reads OIL's from it.
        let text = "supervisor:\n  ros__parameters:\n    rollouts: graph\n    bag: run.mcap\n    max_env_steps: 1234\n    oil:\n      rollout_steps: 77\n";
        let file = ParamFile::parse(text, "mine.yaml").unwrap();
        let setup = Setup::from_file(VehicleKind::Car, file, Vec::new()).unwrap();
        let cfg = run_config(&setup).unwrap();
        assert_eq!((cfg.max_env_steps, cfg.oil.rollout_steps), (1234, 77));
        let bad = ParamFile::parse("supervisor:\n  ros__parameters:\n    rollout_stepz: 3\n", "mine.yaml").unwrap();
        let err = run_config(&Setup::from_file(VehicleKind::Car, bad, Vec::new()).unwrap()).unwrap_err().to_string();
        assert!(err.contains("rollout_stepz"), "an unknown name is still refused: {err}");
    }
}
