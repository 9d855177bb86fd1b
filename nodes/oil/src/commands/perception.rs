//! `oil dataset`, `oil train-perception`, `oil perception eval`: the
//! perception network's data, training and waypoint error (library:
//! `oil-perception`).

use crate::setup::{load_tracks, VehicleArgs};
use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use oil_core::{VehicleKind, NUM_WAYPOINTS};
use oil_nodes::tracks::Split;
use oil_perception::architecture::outputs;
use oil_perception::dataset::{check_tracks, generate, track_samples};
use oil_perception::epochs::EpochLoop;
use oil_perception::labels::waypoint_errors;
use oil_perception::{
    announced_samples, dataset_headers, DatasetConfig, DatasetHeader, DatasetReader, DatasetWriter, InputSize, LabelScale, PerceptionModel,
    PerceptionTrainConfig, PerceptionTrainer, TrainKernels, ViewStorage,
};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

fn bar(len: u64, what: &str) -> ProgressBar {
    ProgressBar::new(len).with_style(
        ProgressStyle::with_template(&format!("{{spinner}} {what} {{pos}}/{{len}} [{{elapsed_precise}} < {{eta}}] {{wide_bar}} {{msg}}"))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    )
}

#[derive(Args)]
pub struct DatasetArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Output bag.
    #[arg(long)]
    out: PathBuf,
    /// Tracks to sample: the committed `train` or `test` set.
    #[arg(long, value_enum, default_value_t = Split::Train)]
    split: Split,
    /// Track files instead of a committed set (repeatable).
    #[arg(long = "track")]
    tracks: Vec<PathBuf>,
    /// Also this many tracks generated for the dataset (set --seed: the
    /// same tracks for the same seed, none of them a committed track; each
    /// is `oil track generate --seed S` of the seed in its name): more
    /// variety of scenery than the six training tracks.
    #[arg(long, default_value_t = 0)]
    generated_tracks: usize,
    /// Samples per track.
    #[arg(long, default_value_t = 500)]
    samples_per_track: usize,
    /// Image size: paper (180x320, the default; with --flight-perception
    /// the model's own), small (90x160, for fast runs) or HxW.
    #[arg(long)]
    input: Option<String>,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    gates: GateViewArgs,
    #[command(flatten)]
    flights: FlightArgs,
}

impl DatasetArgs {
    /// The image size asked for: `--input`, else the size the flights'
    /// perception model takes (its views go with its own data), else the paper's.
    fn input(&self) -> Result<InputSize> {
        Ok(match (&self.input, &self.flights.flight_perception) {
            (Some(size), _) => InputSize::parse(size)?,
            (None, Some(model)) => PerceptionModel::file_header(model).context("--flight-perception")?.1,
            (None, None) => InputSize::PAPER,
        })
    }
}

/// Where the UAV's sampled poses are drawn: a share from the approaches to its gates.
#[derive(Args)]
pub struct GateViewArgs {
    /// UAV: share of the sampled poses drawn from the approach to a gate
    /// (0-1; the rest anywhere along the lap), where a flight needs the
    /// line most precisely.
    #[arg(long, default_value_t = 0.0, conflicts_with = "flights")]
    gate_share: f64,
    /// UAV: how far before a gate its approach begins, metres along the racing line.
    #[arg(long, default_value_t = 12.0, conflicts_with = "flights")]
    gate_approach: f32,
}

impl GateViewArgs {
    /// `cfg` with these; a share outside 0-1 or a negative distance is refused.
    fn apply(&self, cfg: DatasetConfig) -> Result<DatasetConfig> {
        if !(0.0..=1.0).contains(&self.gate_share) {
            bail!("--gate-share {}: a share from 0 to 1", self.gate_share);
        }
        if !(self.gate_approach.is_finite() && self.gate_approach >= 0.0) {
            bail!("--gate-approach {}: metres, 0 or more", self.gate_approach);
        }
        Ok(DatasetConfig { gate_share: self.gate_share, gate_approach_m: self.gate_approach, ..cfg })
    }
}

/// Views from flights instead of sampled poses.
#[derive(Args)]
pub struct FlightArgs {
    /// Instead of sampling poses, keep the frames this driver sees while it
    /// runs the scoring protocol on each track (teacher:K, teacher:1,3,
    /// teachers, model:DIR): the states it really reaches.
    #[arg(long)]
    flights: Option<String>,
    /// With --flights: drive from the waypoints this perception model
    /// predicts, so the views follow the states its errors lead to (the
    /// labels stay ground truth).
    #[arg(long, requires = "flights")]
    flight_perception: Option<PathBuf>,
    /// With --flights: keep every K-th control step's frame.
    #[arg(long, default_value_t = 5, requires = "flights", value_parser = clap::value_parser!(u32).range(1..))]
    flight_every: u32,
    /// With --flights: keep a frame only while the line's first waypoint is
    /// within this many degrees of straight ahead (drops spins and crashes).
    #[arg(long, default_value_t = oil_perception::KeepViews::DEFAULT_MAX_ANGLE_DEG, requires = "flights")]
    flight_max_angle: f32,
    /// With --flights: in corners (the line's last waypoint at least
    /// --flight-turn-angle off straight ahead) keep every K-th frame instead
    /// (default: --flight-every), so the corners weigh more.
    #[arg(long, requires = "flights", value_parser = clap::value_parser!(u32).range(1..))]
    flight_turn_every: Option<u32>,
    /// With --flights: what counts as a corner for --flight-turn-every, degrees.
    #[arg(long, default_value_t = oil_perception::KeepViews::DEFAULT_TURN_ANGLE_DEG, requires = "flights")]
    flight_turn_angle: f32,
}

impl FlightArgs {
    /// Every how many steps a corner's frame is kept.
    fn turn_every(&self) -> u32 {
        self.flight_turn_every.unwrap_or(self.flight_every)
    }

    /// The views to keep at `input`; an angle that is not a positive number of degrees is refused.
    fn keep(&self, input: InputSize) -> Result<oil_perception::KeepViews> {
        for (flag, deg) in [("--flight-max-angle", self.flight_max_angle), ("--flight-turn-angle", self.flight_turn_angle)] {
            if !(deg.is_finite() && deg > 0.0) {
                bail!("{flag} {deg}: a positive number of degrees");
            }
        }
        Ok(oil_perception::KeepViews {
            input,
            every: self.flight_every as usize,
            max_angle_deg: self.flight_max_angle,
            turn_every: self.turn_every() as usize,
            turn_angle_deg: self.flight_turn_angle,
        })
    }

    /// How the views were kept, for a dataset's metadata.
    fn metadata(&self) -> [(String, String); 4] {
        [
            ("flight_every".to_string(), self.flight_every.to_string()),
            ("flight_max_angle_deg".to_string(), self.flight_max_angle.to_string()),
            ("flight_turn_every".to_string(), self.turn_every().to_string()),
            ("flight_turn_angle_deg".to_string(), self.flight_turn_angle.to_string()),
        ]
    }
}

/// Flies every (driver, track) pair and hands each flight with its kept
/// views to `sink` in that order, as (driver, track, flight). Flights run in
/// parallel a batch of one per thread at a time, so only one batch's images
/// are in memory (a flights dataset at 180x320 is gigabytes); a progress
/// bar counts flights.
fn for_each_flight(
    setup: &crate::setup::Setup,
    tracks: &[oil_sim::Track],
    a: &FlightArgs,
    spec: &str,
    input: InputSize,
    sink: &mut dyn FnMut(&str, &str, oil_perception::Flight) -> Result<()>,
) -> Result<()> {
    use rayon::prelude::*;
    let perception = setup.perception_model(a.flight_perception.as_deref()).context("--flight-perception")?;
    let policies = setup.policies(spec)?;
    let keep = a.keep(input)?;
    let mut jobs: Vec<_> = policies.iter().flat_map(|p| tracks.iter().map(move |t| (p.boxed_clone(), t))).collect();
    let pb = bar(jobs.len() as u64, "flights");
    while !jobs.is_empty() {
        let batch: Vec<_> = jobs.drain(..rayon::current_num_threads().clamp(1, jobs.len())).collect();
        let flown: Vec<_> = batch
            .into_par_iter()
            .map(|(mut policy, track)| {
                let flight = oil_perception::fly(track, &setup.sim, &setup.protocol, policy.as_mut(), perception.as_ref(), Some(keep));
                super::eval::warn_perception_failures(&flight, track);
                if flight.facing_away > 0 {
                    tracing::info!(
                        policy = policy.name(),
                        track = track.name(),
                        views = flight.facing_away,
                        "views dropped: the vehicle faced more than --flight-max-angle away from the line"
                    );
                }
                pb.inc(1);
                (policy.name().to_string(), track.name().to_string(), flight)
            })
            .collect();
        for (policy, track, flight) in flown {
            sink(&policy, &track, flight)?;
        }
    }
    pb.finish_and_clear();
    Ok(())
}

/// `--lr-schedule`: how the learning rate moves over a perception training run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LrSchedule {
    /// The learning rate throughout.
    Constant,
    /// A half cosine from the learning rate down to 1% of it over the whole run.
    Cosine,
}

/// `--train-kernels`: what the network's training steps run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrainKernelsArg {
    /// Ours: im2col and gemm products, a batch's images on all cores (faster).
    Ours,
    /// burn's CPU backend with autodiff (the reference; the same numbers within float rounding).
    Burn,
}

/// `--label-scale`: the scale the network learns the waypoints in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LabelScaleArg {
    /// Each coordinate as (value - mean) / spread over the training data.
    #[value(alias = "standardize")]
    Standardise,
    /// Plain metres / 10.
    Uniform,
}

pub fn dataset(a: DatasetArgs) -> Result<()> {
    let setup = a.vehicle.setup()?;
    let mut tracks = load_tracks(setup.vehicle, &a.tracks, a.split)?;
    tracks.extend(oil_sim::track::generate::track_set(setup.vehicle, a.seed, a.generated_tracks)?);
    let cfg = a.gates.apply(DatasetConfig {
        input: a.input()?,
        samples_per_track: a.samples_per_track,
        seed: a.seed,
        ..DatasetConfig::default()
    })?;
    oil_nodes::out_path::create_parent(&a.out)?;
    let start = Instant::now();
    let n = match &a.flights.flights {
        None => {
            let pb = bar((tracks.len() * cfg.samples_per_track) as u64, "rendering");
            let n = generate(setup.vehicle, &tracks, &setup.sim, &cfg, &a.out, &mut |k| pb.set_position(k))?;
            pb.finish_and_clear();
            n
        }
        Some(spec) => {
            check_tracks(setup.vehicle, &tracks)?;
            let mut w = DatasetWriter::create(&a.out, setup.vehicle, cfg.input)?;
            let (mut flown, mut facing_away) = (Vec::new(), 0u64);
            for_each_flight(&setup, &tracks, &a.flights, spec, cfg.input, &mut |policy, track, flight| {
                for s in &flight.samples {
                    w.write(s)?;
                }
                flown.push(format!("{policy}@{track}:{}", flight.samples.len()));
                facing_away += flight.facing_away;
                Ok(())
            })?;
            let perception = a.flights.flight_perception.as_ref().map(|p| p.display().to_string());
            let mut meta = BTreeMap::from([
                ("source".to_string(), "flights".to_string()),
                ("flights".to_string(), spec.clone()),
                ("flight_perception".to_string(), perception.unwrap_or_else(|| "ground truth".to_string())),
                ("tracks".to_string(), tracks.iter().map(|t| t.name()).collect::<Vec<_>>().join(",")),
                ("flown".to_string(), flown.join(",")),
                ("facing_away".to_string(), facing_away.to_string()),
            ]);
            meta.extend(a.flights.metadata());
            w.finish(meta)?
        }
    };
    let size = std::fs::metadata(&a.out).map(|m| m.len()).unwrap_or(0);
    println!(
        "{}",
        serde_json::json!({ "out": a.out.display().to_string(), "samples": n, "input": cfg.input.to_string(), "tracks": tracks.len(), "bytes": size, "seconds": start.elapsed().as_secs_f64() })
    );
    Ok(())
}

#[derive(Args)]
pub struct TrainPerceptionArgs {
    /// Dataset bag from `oil dataset` (repeatable: the bags are trained on
    /// as one, e.g. sampled poses and views from flights).
    #[arg(long = "data", required = true)]
    data: Vec<PathBuf>,
    /// Held-out dataset for the per-epoch test loss (e.g. `oil dataset --split test`).
    #[arg(long)]
    test_data: Option<PathBuf>,
    /// Output folder: perception.onnx (after every epoch), metrics.csv, loss_curve.png, perception.json.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 10)]
    epochs: usize,
    #[arg(long, default_value_t = 16)]
    batch_size: usize,
    /// Adam's learning rate (with `--lr-schedule cosine`, its peak).
    #[arg(long, default_value_t = 1e-4)]
    learning_rate: f64,
    /// constant, or cosine: a half cosine from the learning rate down to 1%
    /// of it over the whole run (usually a lower final loss than constant).
    #[arg(long, value_enum, default_value_t = LrSchedule::Constant)]
    lr_schedule: LrSchedule,
    #[arg(long, default_value_t = 0.5)]
    dropout: f64,
    /// standardise: learn each waypoint coordinate as (value - mean) / spread
    /// over the training data, so the near waypoints a controller steers by
    /// weigh in the loss as much as the far ones; uniform: plain metres / 10.
    /// The exported model gives metres either way; with --init the file's own
    /// scale is kept.
    #[arg(long, value_enum, default_value_t = LabelScaleArg::Standardise)]
    label_scale: LabelScaleArg,
    /// Add this times the squared error (m²) of the path's bends — the
    /// horizontal second differences from the vehicle through the waypoints,
    /// which a driver's corner speed reads — to the loss. 0: the paper's L2
    /// on positions alone, which predicts sharp corners gentler than they are.
    #[arg(long, default_value_t = 0.0)]
    shape_weight: f32,
    /// Online hard-example mining: take each minibatch's gradient from this
    /// share of it, the samples with the largest loss (1: all of them).
    /// Below 1 the few views the network reads worst — the approaches a
    /// tight gate is lost on — count as much as the many it reads well.
    #[arg(long, default_value_t = 1.0)]
    hard_share: f64,
    /// The kernels the training steps run on.
    #[arg(long, value_enum, default_value_t = TrainKernelsArg::Ours)]
    train_kernels: TrainKernelsArg,
    /// How the views are held in memory: auto (raw where they fit easily,
    /// else compressed), raw, or compressed (zstd, each view on its own:
    /// about a sixth of the memory; the same bytes, the same training).
    #[arg(long, value_enum, default_value_t = HoldViews::Auto)]
    hold_views: HoldViews,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Go on training this network (a perception.onnx written by
    /// train-perception, for the same vehicle and input size) instead of a
    /// fresh one: resume a stopped run, or fine-tune with a decaying rate.
    #[arg(long)]
    init: Option<PathBuf>,
}

/// Reads the training datasets and the test set into memory with a progress
/// bar, held as `hold` says, after checking from their metadata and their
/// files' sizes that they fit in the memory this machine has left.
fn read_datasets(
    paths: &[&std::path::Path],
    test: Option<&std::path::Path>,
    hold: HoldViews,
) -> Result<(DatasetReader, Option<DatasetReader>)> {
    let headers = dataset_headers(paths)?;
    let samples = announced_samples(&headers);
    let test_header = test.map(DatasetHeader::read).transpose()?;
    let all = samples.saturating_add(test_header.and_then(|h| h.samples).unwrap_or(0));
    let raw = headers[0].bytes_for(all);
    let raw_views = all.saturating_mul(headers[0].input.pixels() as u64);
    let label_bytes = raw.saturating_sub(raw_views);
    let bag_bytes =
        paths.iter().copied().chain(test).map(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)).fold(0, u64::saturating_add);
    let what = format!("{all} views of {}", headers[0].input);
    let need = ViewsNeed { raw, compressed: compressed_estimate(bag_bytes, label_bytes) };
    let (storage, needed) = choose_storage(hold, need, crate::memory::available(), &what)?;
    tracing::info!("reading {what} ({}, {:.1} GB) from {} datasets", storage.as_str(), needed as f64 / 1e9, paths.len());
    let bar = bar(samples, "views read");
    let data = DatasetReader::read_all(paths, &headers, storage, |n| bar.set_position(n))?;
    bar.finish_and_clear();
    let test = match (test, test_header) {
        (Some(p), Some(h)) => Some(DatasetReader::read_all(&[p], &[h], storage, |_| {})?),
        _ => None,
    };
    let held = data.view_bytes() + test.as_ref().map_or(0, |t| t.view_bytes());
    tracing::info!("{what} held in {:.2} GB ({}; raw {:.2} GB)", held as f64 / 1e9, storage.as_str(), raw_views as f64 / 1e9);
    Ok((data, test))
}

/// `--hold-views`: how training holds the views in memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum HoldViews {
    /// Raw where they take at most four fifths of the memory left, else compressed.
    Auto,
    /// As rgb8, 173 kB a view at 180x320: nothing to undo when a batch is made.
    Raw,
    /// Each view compressed on its own with zstd: about a sixth of that,
    /// a fraction of a millisecond to undo per view.
    Compressed,
}

/// The memory the views need, held either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ViewsNeed {
    raw: u64,
    compressed: u64,
}

/// The bytes views held compressed need, estimated from their bags' sizes:
/// a bag is mostly its views, zstd-compressed many to a chunk, and a view
/// compressed on its own packs a little less tightly (27.5 kB against a
/// bag's 25.5 kB for a 180x320 UAV view), so a quarter more, plus the labels.
/// A bag written uncompressed overestimates: on the safe side.
fn compressed_estimate(bag_bytes: u64, label_bytes: u64) -> u64 {
    bag_bytes.saturating_add(bag_bytes / 4).saturating_add(label_bytes)
}

/// How to hold the views, and the bytes that takes: what was asked, if it
/// fits in `available`; for `auto`, raw while it takes at most four fifths
/// of it (room for the network and the batches), else compressed.
fn choose_storage(hold: HoldViews, need: ViewsNeed, available: Option<u64>, what: &str) -> Result<(ViewStorage, u64)> {
    let gb = |b: u64| b as f64 / 1e9;
    let Some(available) = available else {
        let storage = if hold == HoldViews::Compressed { ViewStorage::Compressed } else { ViewStorage::Raw };
        let needed = if storage == ViewStorage::Raw { need.raw } else { need.compressed };
        tracing::warn!("cannot tell the memory left (no /proc/meminfo): reading {what}, {:.1} GB", gb(needed));
        return Ok((storage, needed));
    };
    match hold {
        HoldViews::Raw => crate::memory::check_fits(what, need.raw, available).map(|_| (ViewStorage::Raw, need.raw)),
        HoldViews::Compressed => {
            crate::memory::check_fits(&format!("{what}, compressed,"), need.compressed, available).map(|_| (ViewStorage::Compressed, need.compressed))
        }
        HoldViews::Auto if need.raw <= available / 5 * 4 => Ok((ViewStorage::Raw, need.raw)),
        HoldViews::Auto if need.compressed <= available => Ok((ViewStorage::Compressed, need.compressed)),
        HoldViews::Auto => bail!(
            "{what} need {:.1} GB of memory raw, about {:.1} GB compressed, and {:.1} GB is available: give fewer datasets (or a machine with more memory)",
            gb(need.raw),
            gb(need.compressed),
            gb(available)
        ),
    }
}

pub fn train(a: TrainPerceptionArgs) -> Result<()> {
    let paths: Vec<&std::path::Path> = a.data.iter().map(|p| p.as_path()).collect();
    let (data, test) = read_datasets(&paths, a.test_data.as_deref(), a.hold_views)?;
    if data.is_empty() {
        bail!("{}: no samples", a.data.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    if let Some(t) = &test {
        if (t.vehicle, t.input) != (data.vehicle, data.input) {
            bail!("the test data is {} {}, the training data {} {}", t.vehicle, t.input, data.vehicle, data.input);
        }
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let cfg = train_config(&a, data.len())?;
    let mut trainer = new_trainer(&a, &data, &cfg)?;
    let mut csv = std::fs::File::create(a.out.join("metrics.csv"))?;
    writeln!(csv, "epoch,updates,images,seconds,train_loss,test_loss")?;
    let mut epochs = EpochLoop::new(&data, test.as_ref());
    let pb = bar((a.epochs * epochs.batches(cfg.batch_size)) as u64, "training");
    let mut curve = Vec::new();
    for _ in 1..=a.epochs {
        let r = epochs.run_epoch(&mut trainer, &mut || pb.inc(1))?;
        let test = r.test_loss;
        pb.set_message(format!(
            "epoch {}: loss {:.4}{}",
            r.epoch,
            r.train_loss,
            test.map(|t| format!(", test {t:.4}")).unwrap_or_default()
        ));
        let test_text = test.map(|t| t.to_string()).unwrap_or_default();
        writeln!(csv, "{},{},{},{:.1},{},{test_text}", r.epoch, r.updates, r.images, r.seconds, r.train_loss)?;
        curve.push((r.seconds, r.train_loss, test));
        let onnx = trainer.to_onnx(data.vehicle, &format!("OIL perception, {} {}, epoch {}", data.vehicle, data.input, r.epoch))?;
        std::fs::write(a.out.join("perception.onnx"), onnx)?;
    }
    pb.finish_and_clear();
    crate::plot::plot_loss_curve(&curve, &format!("perception {} {}", data.vehicle, data.input), &a.out.join("loss_curve.png"))?;
    let secs = curve.last().map(|c| c.0).unwrap_or(0.0);
    let summary = serde_json::json!({
        "vehicle": data.vehicle.as_str(),
        "input": data.input.to_string(),
        "samples": data.len(),
        "views_held": { "storage": data.storage().as_str(), "bytes": data.view_bytes() },
        "data": a.data.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "epochs": a.epochs,
        "updates": trainer.updates(),
        "config": cfg,
        "label_scale": { "mean": trainer.label_scale().mean, "std": trainer.label_scale().std },
        "seconds": secs,
        "images_per_s": (a.epochs * data.len()) as f64 / secs.max(1e-9),
        "train_loss": curve.last().map(|c| c.1),
        "test_loss": curve.last().and_then(|c| c.2),
    });
    std::fs::write(a.out.join("perception.json"), serde_json::to_string_pretty(&summary)?)?;
    println!("{summary}");
    Ok(())
}

/// The trainer's configuration from the flags, checked; `samples` sizes the cosine schedule.
fn train_config(a: &TrainPerceptionArgs, samples: usize) -> Result<PerceptionTrainConfig> {
    let batch_size = a.batch_size.max(1);
    let cosine_updates = match a.lr_schedule {
        LrSchedule::Constant => 0,
        LrSchedule::Cosine => (a.epochs * samples.div_ceil(batch_size)) as u64,
    };
    if !(a.shape_weight.is_finite() && a.shape_weight >= 0.0) {
        bail!("--shape-weight {}: a weight of zero or more", a.shape_weight);
    }
    if !(a.hard_share > 0.0 && a.hard_share <= 1.0) {
        bail!("--hard-share {}: a share above 0 and at most 1", a.hard_share);
    }
    Ok(PerceptionTrainConfig {
        learning_rate: a.learning_rate,
        batch_size,
        dropout: a.dropout,
        seed: a.seed,
        cosine_updates,
        shape_weight: a.shape_weight,
        hard_share: a.hard_share,
        kernels: match a.train_kernels {
            TrainKernelsArg::Ours => TrainKernels::Ours,
            TrainKernelsArg::Burn => TrainKernels::Burn,
        },
    })
}

/// A fresh network (its label scale fitted to `data` or uniform), or `--init`'s, checked to fit `data`.
fn new_trainer(a: &TrainPerceptionArgs, data: &DatasetReader, cfg: &PerceptionTrainConfig) -> Result<PerceptionTrainer> {
    let Some(p) = &a.init else {
        let fresh = PerceptionTrainer::new(data.input, outputs(data.vehicle), cfg.clone())?;
        return Ok(match a.label_scale {
            LabelScaleArg::Standardise => fresh.with_label_scale(LabelScale::fit(data.labels(), outputs(data.vehicle))?)?,
            LabelScaleArg::Uniform => fresh,
        });
    };
    let bytes = std::fs::read(p).with_context(|| format!("reading --init {}", p.display()))?;
    let t = PerceptionTrainer::from_onnx(&bytes, cfg.clone()).with_context(|| format!("--init {}", p.display()))?;
    if (t.input(), t.outputs()) != (data.input, outputs(data.vehicle)) {
        bail!(
            "--init {} takes {} images with {} outputs, the data is {} {}",
            p.display(),
            t.input(),
            t.outputs(),
            data.vehicle,
            data.input
        );
    }
    Ok(t)
}

#[derive(Subcommand)]
pub enum PerceptionCommand {
    /// Render an auto-labelled dataset (images + ground-truth waypoints) into a bag.
    Dataset(DatasetArgs),
    /// Train the perception CNN on datasets; export ONNX.
    Train(TrainPerceptionArgs),
    /// Waypoint error of a model on freshly rendered views of the test tracks.
    Eval(PerceptionEvalArgs),
}

/// Runs `oil perception ...`.
pub fn run(cmd: PerceptionCommand) -> Result<()> {
    match cmd {
        PerceptionCommand::Dataset(a) => dataset(a),
        PerceptionCommand::Train(a) => train(a),
        PerceptionCommand::Eval(a) => eval(a),
    }
}

#[derive(Args)]
pub struct PerceptionEvalArgs {
    /// The model (perception.onnx).
    #[arg(long)]
    model: PathBuf,
    /// Track files (repeatable; default: the committed test tracks of the model's vehicle).
    #[arg(long = "track")]
    tracks: Vec<PathBuf>,
    /// Views per track.
    #[arg(long, default_value_t = 100)]
    samples_per_track: usize,
    /// Seed of the views (another than the training data's).
    #[arg(long, default_value_t = 1000)]
    seed: u64,
    /// The error on the approaches to the UAV's gates (e.g. `--gate-share 1`).
    #[command(flatten)]
    gates: GateViewArgs,
    /// ROS 2 parameter file for the camera (default: embedded).
    #[arg(long)]
    params: Option<PathBuf>,
    /// The error on the views a driver sees on its flights over the tracks
    /// (`--flights`, e.g. driving from this model with `--flight-perception`)
    /// instead of on sampled poses.
    #[command(flatten)]
    flights: FlightArgs,
}

/// What `oil perception eval` says its sampled views are.
fn sampled_source(vehicle: VehicleKind, cfg: &DatasetConfig) -> String {
    match vehicle {
        VehicleKind::Uav if cfg.gate_share > 0.0 => {
            format!("sampled poses, {:.0}% on the last {} m before a gate", cfg.gate_share * 100.0, cfg.gate_approach_m)
        }
        _ => "sampled poses".to_string(),
    }
}

pub fn eval(a: PerceptionEvalArgs) -> Result<()> {
    let model = PerceptionModel::from_file(&a.model)?;
    let vehicle = model.vehicle();
    let setup = VehicleArgs { vehicle, params: a.params.clone(), overrides: Vec::new() }.setup()?;
    let tracks = load_tracks(vehicle, &a.tracks, Split::Test)?;
    let cfg = a.gates.apply(DatasetConfig {
        input: model.input(),
        samples_per_track: a.samples_per_track,
        seed: a.seed,
        ..DatasetConfig::default()
    })?;
    let mut tally = ErrorTally::default();
    match &a.flights.flights {
        None => {
            for (i, t) in tracks.iter().enumerate() {
                tally.score(&model, t.name().to_string(), &track_samples(t, &setup.sim, &cfg, i))?;
            }
        }
        Some(spec) => for_each_flight(&setup, &tracks, &a.flights, spec, model.input(), &mut |policy, track, flight| {
            tally.score(&model, format!("{policy}@{track}"), &flight.samples)
        })?,
    }
    let source = match &a.flights.flights {
        None => sampled_source(vehicle, &cfg),
        Some(spec) => flights_source(spec, &a.flights),
    };
    println!("{} model {}, {} views on {} test tracks from {source}", vehicle, model.input(), tally.n, tracks.len());
    if a.flights.flights.is_some() {
        for t in &tally.per_track {
            println!(
                "  {}: {} views, {:.3} m",
                t["track"].as_str().unwrap_or("?"),
                t["views"],
                t["mean_error_m"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    println!("{}", tally.report(vehicle, model.input(), &source));
    Ok(())
}

/// Where the views of `--flights SPEC` come from, in words.
fn flights_source(spec: &str, f: &FlightArgs) -> String {
    let corners = match f.turn_every() {
        k if k != f.flight_every => format!(", every {k} in corners"),
        _ => String::new(),
    };
    let seeing = f.flight_perception.as_ref().map(|p| format!("seeing through {}", p.display())).unwrap_or("ground truth".into());
    format!("{spec}'s flights (every {} steps a view{corners}, {seeing})", f.flight_every)
}

/// A perception model's waypoint errors and latency over groups of views.
#[derive(Default)]
struct ErrorTally {
    per_index: [f64; NUM_WAYPOINTS],
    /// Mean absolute error along x (ahead), y (left) and z (up) per
    /// waypoint: which direction the network gets wrong.
    per_axis: [[f64; NUM_WAYPOINTS]; 3],
    per_track: Vec<serde_json::Value>,
    n: usize,
    latency: Vec<f64>,
}

impl ErrorTally {
    /// One group of views (a track's sampled poses, or one flight), called `name`.
    fn score(&mut self, model: &PerceptionModel, name: String, samples: &[oil_perception::Sample]) -> Result<()> {
        let (vehicle, input) = (model.vehicle(), model.input());
        let mut sum = 0.0f64;
        for s in samples {
            let t = Instant::now();
            let w = model.predict_rgb(&s.rgb, input.width as u32, input.height as u32)?;
            self.latency.push(t.elapsed().as_secs_f64() * 1e3);
            for (acc, e) in self.per_index.iter_mut().zip(waypoint_errors(vehicle, &w, &s.waypoints)) {
                *acc += e;
                sum += e;
            }
            for (k, (p, g)) in w.0.iter().zip(&s.waypoints.0).enumerate() {
                self.per_axis[0][k] += (p.x - g.x).abs() as f64;
                self.per_axis[1][k] += (p.y - g.y).abs() as f64;
                self.per_axis[2][k] += (p.z - g.z).abs() as f64;
            }
            self.n += 1;
        }
        let mean = sum / (samples.len().max(1) * NUM_WAYPOINTS) as f64;
        self.per_track.push(serde_json::json!({ "track": name, "views": samples.len(), "mean_error_m": mean }));
        Ok(())
    }

    /// Prints the per-waypoint lines; returns the summary JSON.
    fn report(&mut self, vehicle: VehicleKind, input: InputSize, source: &str) -> serde_json::Value {
        let n = self.n.max(1) as f64;
        let per_index: Vec<f64> = self.per_index.iter().map(|e| e / n).collect();
        let per_axis = self.per_axis.map(|a| a.map(|e| e / n));
        self.latency.sort_by(|a, b| a.total_cmp(b));
        let latency = &self.latency;
        let pct = |p: f64| latency.get(((latency.len().max(1) - 1) as f64 * p) as usize).copied().unwrap_or(f64::NAN);
        for (k, e) in per_index.iter().enumerate() {
            println!("  waypoint {}: {e:.3} m (|x| {:.3}, |y| {:.3}, |z| {:.3})", k + 1, per_axis[0][k], per_axis[1][k], per_axis[2][k]);
        }
        let mean = per_index.iter().sum::<f64>() / NUM_WAYPOINTS as f64;
        println!("  mean: {mean:.3} m; tract inference p50 {:.2} ms, p99 {:.2} ms", pct(0.5), pct(0.99));
        serde_json::json!({ "vehicle": vehicle.as_str(), "input": input.to_string(), "source": source, "views": self.n, "mean_error_m": mean, "per_waypoint_m": per_index, "per_axis_m": { "x": per_axis[0], "y": per_axis[1], "z": per_axis[2] }, "tracks": self.per_track, "latency_ms_p50": pct(0.5), "latency_ms_p99": pct(0.99) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_are_held_raw_while_they_fit_easily_then_compressed_then_refused() {
        const GB: u64 = 1_000_000_000;
        // 274,523 views of 180x320: 47.5 GB raw, ~7.8 GB of bags.
        let big = ViewsNeed { raw: 47_500_000_000, compressed: compressed_estimate(7_800_000_000, 55_000_000) };
        assert_eq!(big.compressed, 9_805_000_000);
        let auto = |need, available| choose_storage(HoldViews::Auto, need, Some(available), "views");
        assert_eq!(auto(big, 20 * GB).unwrap(), (ViewStorage::Compressed, big.compressed));
        let small = ViewsNeed { raw: 8 * GB, compressed: 2 * GB };
        assert_eq!(auto(small, 20 * GB).unwrap(), (ViewStorage::Raw, 8 * GB));
        // Raw would fit, but not with room to spare: compressed.
        assert_eq!(auto(small, 9 * GB).unwrap(), (ViewStorage::Compressed, 2 * GB));
        let err = auto(big, 8 * GB).unwrap_err().to_string();
        assert!(err.contains("47.5 GB of memory raw, about 9.8 GB compressed, and 8.0 GB is available"), "{err}");
        // Asked for, either way is refused only where it does not fit.
        assert_eq!(choose_storage(HoldViews::Raw, small, Some(9 * GB), "v").unwrap(), (ViewStorage::Raw, 8 * GB));
        assert!(choose_storage(HoldViews::Raw, big, Some(20 * GB), "v").is_err());
        assert_eq!(choose_storage(HoldViews::Compressed, small, Some(20 * GB), "v").unwrap(), (ViewStorage::Compressed, 2 * GB));
        let err = choose_storage(HoldViews::Compressed, big, Some(9 * GB), "9 views").unwrap_err().to_string();
        assert!(err.contains("9 views, compressed, need 9.8 GB"), "{err}");
        // Where the memory left cannot be told, as asked (auto: raw).
        assert_eq!(choose_storage(HoldViews::Auto, big, None, "v").unwrap(), (ViewStorage::Raw, big.raw));
        assert_eq!(choose_storage(HoldViews::Compressed, big, None, "v").unwrap(), (ViewStorage::Compressed, big.compressed));
    }

    #[test]
    fn the_eval_says_when_its_views_are_drawn_near_the_gates() {
        let even = DatasetConfig::default();
        assert_eq!(sampled_source(VehicleKind::Uav, &even), "sampled poses");
        let gates = DatasetConfig { gate_share: 0.5, gate_approach_m: 8.0, ..DatasetConfig::default() };
        assert_eq!(sampled_source(VehicleKind::Uav, &gates), "sampled poses, 50% on the last 8 m before a gate");
        // The car has no gates: the share draws nothing for it.
        assert_eq!(sampled_source(VehicleKind::Car, &gates), "sampled poses");
    }
}
