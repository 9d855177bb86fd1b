//! `oil bench perception`: the perception CNN's cost at the small preset and
//! the paper's 180x320 — training images/s (batch 16, Adam) on our kernels
//! against burn's (the trainer before them) and against PyTorch training
//! the same network on the same cores (`tests/bench/torch_train.py`, run by
//! the bench's own Python: `OIL_TORCH_PYTHON`, default
//! `.venv-bench/bin/python`, made by `tests/bench/setup.sh`; without it
//! PyTorch is skipped and the bench says so), with the time of one epoch
//! over 100,000 views from each; and single-image
//! inference p50/p99 with tract-onnx against onnxruntime on the same ONNX
//! file (one thread each, taking turns round by round), with their ratio
//! and where each spends its time
//! layer by layer (tract timed node by node, onnxruntime by its own
//! profiler). Where tract runs the first convolution one colour channel at
//! a time (wide images), the file's own graph is timed too, as the baseline
//! of that rewrite. `--model FILE` times a model file of one's own instead
//! (no training). onnxruntime runs through the
//! interop Python (`OIL_PYTHON`, default `.venv/bin/python`); without it only
//! tract is reported, and the bench says so.

use super::bench_graph::percentile;
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::VehicleKind;
use oil_perception::architecture::outputs;
use oil_perception::direct_conv::Isa;
use oil_perception::{InputSize, Kernels, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer, TrainKernels};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct PerceptionBenchArgs {
    /// Inference runs per size.
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Training steps (batch 16) per size and round (burn: half as many, once: it is slower).
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// Rounds of training, ours and PyTorch in turns (their medians compared).
    #[arg(long, default_value_t = 3)]
    rounds: usize,
    /// Input sizes (small, paper or HxW).
    #[arg(long, value_delimiter = ',', default_value = "small,paper")]
    sizes: Vec<String>,
    /// Time these ONNX files instead (repeatable): inference only, at each
    /// file's own input size, no training.
    #[arg(long = "model")]
    models: Vec<PathBuf>,
}

/// The onnxruntime timing script (shipped in the binary, so the bench runs from any folder).
const ORT_LATENCY: &str = include_str!("../../../../tests/interop/ort_latency.py");
/// The PyTorch training script, the training baseline.
const TORCH_TRAIN: &str = include_str!("../../../../tests/bench/torch_train.py");

/// The bench's Python with PyTorch.
fn torch_python() -> PathBuf {
    std::env::var_os("OIL_TORCH_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(".venv-bench/bin/python"))
}

/// PyTorch's training images/s and version for `input` (`steps` timed steps
/// on `threads` threads), or why it was not measured.
fn torch_training(input: InputSize, steps: usize, threads: usize) -> Result<(f64, String), String> {
    let py = torch_python();
    let script = std::env::temp_dir().join(format!("oil-torch-train-{}.py", std::process::id()));
    std::fs::write(&script, TORCH_TRAIN).map_err(|e| e.to_string())?;
    let ran = std::process::Command::new(&py)
        .arg(&script)
        .args([input.height, input.width, steps.max(1), threads].map(|v| v.to_string()))
        .output();
    std::fs::remove_file(&script).ok();
    match ran {
        Ok(out) if out.status.success() => {
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).map_err(|e| format!("unreadable answer: {e}"))?;
            let rate = v["images_per_s"].as_f64().ok_or("no images_per_s in its answer")?;
            Ok((rate, v["version"].as_str().unwrap_or("?").to_string()))
        }
        Ok(out) => Err(format!("failed: {}", String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or(""))),
        Err(e) => Err(format!("{} ({e}); run tests/bench/setup.sh or set OIL_TORCH_PYTHON", py.display())),
    }
}

/// The instruction set of the trainer's kernels (gemm picks its kernels
/// at run time, FMA with AVX2 else portable ones; our dense loops the same).
fn gemm_isa() -> &'static str {
    if Isa::Avx2.available() {
        "AVX2+FMA"
    } else {
        "portable"
    }
}

/// Training images/s of `steps` steps (after one warm-up) on `kernels`;
/// also the trainer, for the inference part of the bench.
fn training(input: InputSize, kernels: TrainKernels, steps: usize, x: &[f32], y: &[f32]) -> Result<(f64, PerceptionTrainer)> {
    let cfg = PerceptionTrainConfig { seed: 1, kernels, ..PerceptionTrainConfig::default() };
    let batch = cfg.batch_size;
    let mut trainer = PerceptionTrainer::new(input, outputs(VehicleKind::Car), cfg)?;
    trainer.step(x.to_vec(), y.to_vec(), batch)?; // warm-up
    let start = Instant::now();
    for _ in 0..steps {
        trainer.step(x.to_vec(), y.to_vec(), batch)?;
    }
    Ok(((steps * batch) as f64 / start.elapsed().as_secs_f64(), trainer))
}

fn python() -> PathBuf {
    std::env::var_os("OIL_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from(".venv/bin/python"))
}

pub fn run(a: PerceptionBenchArgs) -> Result<()> {
    if !a.models.is_empty() {
        println!("oil bench perception — the given files, inference on one thread");
        for file in &a.models {
            let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
            let model = PerceptionModel::from_bytes(&bytes).with_context(|| file.display().to_string())?;
            let input = model.input();
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
            let x: Vec<f32> = (0..input.pixels()).map(|_| rng.random::<f32>()).collect();
            let label = format!("{} ({input}, {:.1} MB)", file.display(), bytes.len() as f64 / 1e6);
            time_inference(&label, &model, &bytes, file, &x, a.runs)?;
        }
        return Ok(());
    }
    let threads = rayon::current_num_threads();
    let inference = match Isa::detect() {
        Some(isa) => format!("our {} kernels", isa_name(Some(isa))),
        None => "tract's kernels (no AVX2+FMA here)".to_string(),
    };
    println!(
        "oil bench perception — car outputs, batch 16 training on {threads} threads (our kernels: gemm {}), inference on one thread ({inference})",
        gemm_isa()
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    for size in &a.sizes {
        let input = InputSize::parse(size)?;
        let batch = PerceptionTrainConfig::default().batch_size;
        let x: Vec<f32> = (0..batch * input.pixels()).map(|_| rng.random::<f32>()).collect();
        let y: Vec<f32> = (0..batch * 10).map(|_| rng.random_range(-5.0..30.0)).collect();
        // Ours and PyTorch take turns, round by round, so a slow spell of
        // the machine falls on both alike; the medians are compared.
        let (mut ours, mut torch, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
        let mut torch_version = Err(String::new());
        let mut trainer = None;
        for _ in 0..a.rounds.max(1) {
            let (rate, t) = training(input, TrainKernels::Ours, a.steps, &x, &y)?;
            ours.push(rate);
            trainer = Some(t);
            if torch_version.as_ref().is_err_and(|why: &String| !why.is_empty()) {
                continue;
            }
            match torch_training(input, a.steps, threads) {
                Ok((t, version)) => {
                    ratios.push(rate / t);
                    torch.push(t);
                    torch_version = Ok(version);
                }
                Err(why) => torch_version = Err(why),
            }
        }
        let Some(trainer) = trainer else { bail!("no training round ran") };
        let ours = percentile(&mut ours, 0.5);
        let (burn, _) = training(input, TrainKernels::Burn, a.steps.div_ceil(2).max(1), &x, &y)?;
        let epoch = |rate: f64| format!("{:.0} min", 100_000.0 / rate / 60.0);
        println!(
            "{input} training: ours {ours:.1} images/s (median of {} rounds); burn {burn:.1} (ours / burn {:.2}x); one epoch of 100,000 views {} on ours, {} on burn",
            a.rounds.max(1),
            ours / burn,
            epoch(ours),
            epoch(burn)
        );
        match torch_version {
            Ok(version) => {
                let torch = percentile(&mut torch, 0.5);
                let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
                println!(
                    "  PyTorch {version} on {threads} threads: {torch:.1} images/s (median); ours / PyTorch {:.2}x (rounds {lo:.2}-{hi:.2}x; one epoch {})",
                    ours / torch,
                    epoch(torch)
                )
            }
            Err(why) => println!("  PyTorch not measured: {why}"),
        }
        let bytes = trainer.to_onnx(VehicleKind::Car, "bench")?;
        let file = std::env::temp_dir().join(format!("oil-bench-perception-{}-{input}.onnx", std::process::id()));
        std::fs::write(&file, &bytes)?;
        let model = PerceptionModel::from_bytes(&bytes)?;
        let label = format!("{input}: {:.1} MB ONNX", bytes.len() as f64 / 1e6);
        let timed = time_inference(&label, &model, &bytes, &file, &x[..input.pixels()], a.runs);
        std::fs::remove_file(&file).ok();
        timed?;
        time_fit(input, a.runs)?;
        time_held_views(input, batch as f64 * 1e3 / ours)?;
    }
    Ok(())
}

/// Rendered UAV views held raw and compressed (`--hold-views`): the memory
/// a view takes each way, and the time to make a training batch of 16 from
/// them, beside a training step's `step_ms` (from the bench's own rate).
fn time_held_views(input: InputSize, step_ms: f64) -> Result<()> {
    use oil_perception::DatasetConfig;
    let tracks = oil_nodes::tracks::load_tracks(VehicleKind::Uav, &[], oil_nodes::tracks::Split::Train)?;
    let sim = oil_sim::SimConfig::for_vehicle(VehicleKind::Uav);
    let cfg = DatasetConfig { input, samples_per_track: 16, gate_share: 0.5, seed: 7, ..DatasetConfig::default() };
    let bag = std::env::temp_dir().join(format!("oil-bench-views-{}-{input}.mcap", std::process::id()));
    let timed = oil_perception::dataset::generate(VehicleKind::Uav, &tracks, &sim, &cfg, &bag, &mut |_| {})
        .map_err(anyhow::Error::from)
        .and_then(|_| held_views(&bag, step_ms));
    std::fs::remove_file(&bag).ok();
    timed
}

/// [`time_held_views`] over the dataset bag `bag`.
fn held_views(bag: &Path, step_ms: f64) -> Result<()> {
    use oil_perception::{dataset_headers, DatasetReader, ViewStorage};
    let headers = dataset_headers(&[bag])?;
    let mut held = Vec::new();
    for storage in [ViewStorage::Raw, ViewStorage::Compressed] {
        let t = Instant::now();
        let data = DatasetReader::read_all(&[bag], &headers, storage, |_| {})?;
        let read_ms = t.elapsed().as_secs_f64() * 1e3 / data.len() as f64;
        let batches: Vec<Vec<usize>> = (0..data.len()).collect::<Vec<_>>().chunks(16).map(|c| c.to_vec()).collect();
        let mut times = Vec::new();
        for _ in 0..5 {
            for b in &batches {
                let t = Instant::now();
                std::hint::black_box(data.batch(b)?);
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        held.push((data.view_bytes() as f64 / data.len() as f64 / 1e3, read_ms, percentile(&mut times, 0.5)));
    }
    let ((raw_kb, raw_read, raw_batch), (kb, read, batch)) = (held[0], held[1]);
    println!(
        "  views held for training ({} rendered UAV views): raw {raw_kb:.1} kB a view, compressed {kb:.1} kB ({:.1}x less); read {raw_read:.2} / {read:.2} ms a view; a batch of 16 made in {raw_batch:.2} / {batch:.2} ms (compressed / raw {:.2}x; the difference {:.1}% of a {step_ms:.0} ms training step)",
        headers[0].samples.unwrap_or(0),
        raw_kb / kb,
        batch / raw_batch,
        100.0 * (batch - raw_batch) / step_ms
    );
    Ok(())
}

/// The instructions a plan's layers run on, as the bench prints them.
fn isa_name(isa: Option<Isa>) -> &'static str {
    match isa {
        Some(Isa::Avx512) => "AVX-512",
        Some(Isa::Avx2) => "AVX2+FMA",
        None => "tract's",
    }
}

/// A plan timed beside the model's own: ours on other instructions, or a
/// baseline of tract's kernels alone.
struct OtherPlan {
    what: &'static str,
    model: PerceptionModel,
    baseline: bool,
}

/// Rounds in which tract and onnxruntime take turns: each runs `runs /
/// ROUNDS` images, then the other, so a slow spell of the machine falls on
/// both alike.
const ROUNDS: usize = 10;

/// onnxruntime timing on request (`ort_latency.py --serve`, in its own
/// process on the interop Python): it waits while tract runs.
struct OrtPeer {
    child: std::process::Child,
    stdin: std::process::ChildStdin,
    stdout: std::io::BufReader<std::process::ChildStdout>,
    version: String,
    script: PathBuf,
}

impl OrtPeer {
    /// Starts it on `file`, or says why not.
    fn start(file: &Path) -> Result<OrtPeer, String> {
        use std::process::Stdio;
        let py = python();
        let script = std::env::temp_dir().join(format!("oil-ort-latency-{}.py", std::process::id()));
        std::fs::write(&script, ORT_LATENCY).map_err(|e| format!("writing {}: {e}", script.display()))?;
        let spawned = std::process::Command::new(&py)
            .arg(&script)
            .arg(file)
            .arg("--serve")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn();
        let mut child = match spawned {
            Ok(child) => child,
            Err(e) => {
                std::fs::remove_file(&script).ok();
                return Err(format!("{} ({e}); run tests/setup.sh or set OIL_PYTHON", py.display()));
            }
        };
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else { unreachable!("both were piped") };
        let mut peer = OrtPeer { child, stdin, stdout: std::io::BufReader::new(stdout), version: String::new(), script };
        let hello = peer.answer()?;
        peer.version = hello["version"].as_str().unwrap_or("?").to_string();
        Ok(peer)
    }

    /// The next JSON line it prints, or why there is none (its last error line).
    fn answer(&mut self) -> Result<serde_json::Value, String> {
        use std::io::{BufRead, Read};
        let mut line = String::new();
        let read = self.stdout.read_line(&mut line);
        if matches!(read, Ok(n) if n > 0) {
            let v: serde_json::Value = serde_json::from_str(&line).map_err(|e| format!("unreadable answer {line:?}: {e}"))?;
            return match v.get("error").and_then(|e| e.as_str()) {
                Some(error) => Err(error.to_string()),
                None => Ok(v),
            };
        }
        let mut err = String::new();
        if let Some(stderr) = self.child.stderr.as_mut() {
            stderr.read_to_string(&mut err).ok();
        }
        Err(format!("failed: {}", err.lines().last().unwrap_or("it closed its output")))
    }

    fn ask(&mut self, request: &str) -> Result<serde_json::Value, String> {
        use std::io::Write;
        writeln!(self.stdin, "{request}").and_then(|_| self.stdin.flush()).map_err(|e| format!("failed: {e}"))?;
        self.answer()
    }

    /// Milliseconds of each of `runs` runs.
    fn times(&mut self, runs: usize) -> Result<Vec<f64>, String> {
        let v = self.ask(&runs.to_string())?;
        v["ms"].as_array().map(|ms| ms.iter().filter_map(|t| t.as_f64()).collect()).ok_or_else(|| "no times in its answer".into())
    }

    /// Mean milliseconds per layer over `runs` profiled runs.
    fn layers(&mut self, runs: usize) -> Result<serde_json::Map<String, serde_json::Value>, String> {
        let v = self.ask(&format!("layers {runs}"))?;
        v["layers_ms"].as_object().cloned().ok_or_else(|| "no layers in its answer".into())
    }
}

impl Drop for OrtPeer {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
        std::fs::remove_file(&self.script).ok();
    }
}

/// Times `model` (loaded from `bytes`, the contents of `file`) on the image
/// `one`: tract's p50/p99 and per layer; on a CPU with AVX-512, the same
/// file on our AVX2 kernels as well (what an AVX2-only CPU runs); where
/// `model` rewrites layers (our kernels, or tract's with the first
/// convolution per colour channel), the file's graph on tract's kernels
/// alone as the baseline; and onnxruntime's on the same file. Round by round
/// ([`ROUNDS`]) each plan, then onnxruntime, runs its share of the images
/// back to back, so a slow spell of the machine falls on all alike and no
/// plan runs with another's weights in its caches. Printed under `label`.
fn time_inference(label: &str, model: &PerceptionModel, bytes: &[u8], file: &Path, one: &[f32], runs: usize) -> Result<()> {
    let mut others: Vec<OtherPlan> = Vec::new();
    if model.isa() == Some(Isa::Avx512) {
        let model = PerceptionModel::from_bytes_with(bytes, Kernels::Avx2)?;
        others.push(OtherPlan { what: "our kernels on AVX2+FMA alone (as on an AVX2-only CPU)", model, baseline: false });
    }
    if !model.direct_layers().is_empty() {
        let tract_only = PerceptionModel::from_bytes_with(bytes, Kernels::Tract)?;
        if tract_only.first_conv_per_channel() {
            others.push(OtherPlan {
                what: "tract's kernels alone, first convolution per colour channel",
                model: tract_only,
                baseline: true,
            });
        }
    }
    if !model.direct_layers().is_empty() || model.first_conv_per_channel() {
        let model = PerceptionModel::from_bytes_as_written(bytes)?;
        others.push(OtherPlan { what: "tract's kernels alone, the graph as written (im2col)", model, baseline: true });
    }
    // our plans come first (the model's own, then ours on other instructions): each is compared with
    // onnxruntime round by round; the baselines after them are compared with the model
    let ours = 1 + others.iter().filter(|o| !o.baseline).count();
    let models: Vec<&PerceptionModel> = std::iter::once(model).chain(others.iter().map(|o| &o.model)).collect();
    let mut ort = OrtPeer::start(file);
    let mut times = vec![Vec::with_capacity(runs); models.len()];
    let mut ort_times = Vec::with_capacity(runs);
    // per round, each of our plans' p50 over onnxruntime's
    let mut round_ratios = vec![Vec::new(); ours];
    let per_round = runs.max(1).div_ceil(ROUNDS);
    let mut left = runs.max(1);
    while left > 0 {
        let n = per_round.min(left);
        left -= n;
        let mut p50s = Vec::new();
        for (m, t) in models.iter().zip(&mut times) {
            m.run(one)?; // its weights back into the caches
            let mut round: Vec<f64> = (0..n)
                .map(|_| {
                    let start = Instant::now();
                    m.run(one).map(|_| start.elapsed().as_secs_f64() * 1e3)
                })
                .collect::<Result<_, _>>()?;
            t.extend_from_slice(&round);
            p50s.push(percentile(&mut round, 0.5));
        }
        if let Ok(peer) = ort.as_mut() {
            match peer.times(n + 1) {
                Ok(t) => {
                    let mut round = t[1..].to_vec();
                    let o50 = percentile(&mut round, 0.5);
                    round_ratios.iter_mut().zip(&p50s).for_each(|(r, p)| r.push(p / o50));
                    ort_times.extend_from_slice(&round);
                }
                Err(why) => ort = Err(why),
            }
        }
    }
    let timed: Vec<(f64, f64)> = times.iter_mut().map(|t| (percentile(t, 0.5), percentile(t, 0.99))).collect();
    let (p50, p99) = timed[0];
    let how = match (model.direct_layers(), model.first_conv_per_channel()) {
        ([], true) => " (first convolution per colour channel)".to_string(),
        ([], false) => String::new(),
        (direct, _) => format!(" ({} on our kernels, {})", direct.join(", "), isa_name(model.isa())),
    };
    println!("{label}; tract p50 {p50:.2} ms, p99 {p99:.2} ms{how}");
    let tract_layers = model.layer_times(one, runs)?;
    let layer_ms = |layers: &[(String, f64)], name: &str| layers.iter().find(|(l, _)| l == name).map(|(_, ms)| *ms).unwrap_or(f64::NAN);
    let rewritten: Vec<String> = match model.direct_layers() {
        [] => vec!["conv0".to_string()],
        direct => direct.to_vec(),
    };
    for (OtherPlan { what, model: other, baseline }, &(b50, b99)) in others.iter().zip(&timed[1..]) {
        let other_layers = other.layer_times(one, runs)?;
        if !baseline {
            let per_layer: Vec<String> = rewritten.iter().map(|l| format!("{l} {:.3} ms", layer_ms(&other_layers, l))).collect();
            println!("  {what}: p50 {b50:.2} ms, p99 {b99:.2} ms; {}", per_layer.join(", "));
            continue;
        }
        let per_layer: Vec<String> =
            rewritten.iter().map(|l| format!("{l} {:.3} -> {:.3} ms", layer_ms(&other_layers, l), layer_ms(&tract_layers, l))).collect();
        println!(
            "  {what}: p50 {b50:.2} ms, p99 {b99:.2} ms; this plan {:.2}x faster (p50), {:.2}x (p99); {}",
            b50 / p50,
            b99 / p99,
            per_layer.join(", ")
        );
    }
    let mut ort_layers = serde_json::Map::new();
    match ort.as_mut() {
        Ok(peer) => {
            let (o50, o99) = (percentile(&mut ort_times, 0.5), percentile(&mut ort_times, 0.99));
            println!(
                "  onnxruntime {} p50 {o50:.2} ms, p99 {o99:.2} ms ({} rounds in turns with tract)",
                peer.version,
                round_ratios[0].len()
            );
            let plans = std::iter::once(model.isa()).chain(others.iter().filter(|o| !o.baseline).map(|o| o.model.isa()));
            for ((isa, &(t50, t99)), ratios) in plans.zip(&timed).zip(&round_ratios) {
                let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
                println!(
                    "  tract / onnxruntime = {:.2} (p50), {:.2} (p99) on {}; p50 by round {lo:.2}-{hi:.2}",
                    t50 / o50,
                    t99 / o99,
                    isa_name(isa)
                );
            }
            match peer.layers(runs) {
                Ok(layers) => ort_layers = layers,
                Err(why) => println!("  onnxruntime's layers not measured: {why}"),
            }
        }
        Err(why) => println!("  onnxruntime not measured: {why}"),
    }
    print_layers(&tract_layers, &ort_layers);
    Ok(())
}

/// p50/p99 of fitting a 1280x720 bgr8 frame (a common real camera's) to
/// `input` (`fit_frames:=true` on the perception node), against converting
/// a frame of the model's own size (the same run).
fn time_fit(input: InputSize, runs: usize) -> Result<()> {
    use oil_msgs::sensor_msgs::Image;
    let frame = |w: usize, h: usize| Image {
        width: w as u32,
        height: h as u32,
        encoding: "bgr8".into(),
        step: 3 * w as u32,
        data: (0..w * h * 3).map(|i| (i * 31 % 251) as u8).collect(),
        ..Default::default()
    };
    let (hd, own) = (frame(1280, 720), frame(input.width, input.height));
    if let Err(e) = oil_perception::camera_frame::fit(&hd, input) {
        println!("  fit_frames: 1280x720 not timed at {input}: {e}");
        return Ok(());
    }
    let mut p = Vec::new();
    for img in [&hd, &own] {
        let mut times: Vec<f64> = (0..runs.max(1))
            .map(|_| {
                let t = Instant::now();
                let _ = oil_perception::camera_frame::fit(img, input);
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        p.push((percentile(&mut times, 0.5), percentile(&mut times, 0.99)));
    }
    println!(
        "  fit_frames: a 1280x720 bgr8 frame to {input} p50 {:.2} ms, p99 {:.2} ms (a {input} one {:.3} / {:.3} ms)",
        p[0].0, p[0].1, p[1].0, p[1].1
    );
    Ok(())
}

/// Mean milliseconds per layer, tract beside onnxruntime's profiler (each
/// profiled in its own runs, so the sums sit a little above the p50s); a
/// layer only one runtime has (onnxruntime's layout reorders) gets a dash.
fn print_layers(tract: &[(String, f64)], ort: &serde_json::Map<String, serde_json::Value>) {
    let mut names: Vec<&str> = tract.iter().map(|(l, _)| l.as_str()).collect();
    names.extend(ort.keys().map(String::as_str).filter(|k| !tract.iter().any(|(l, _)| l == k)));
    println!("  per layer, mean ms:");
    println!("    {:<14} {:>8} {:>12} {:>6}", "layer", "tract", "onnxruntime", "ratio");
    let fmt = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "-".into());
    for name in names {
        let t = tract.iter().find(|(l, _)| l == name).map(|(_, ms)| *ms);
        let o = ort.get(name).and_then(|v| v.as_f64());
        let ratio = t.zip(o).map(|(t, o)| format!("{:.2}", t / o)).unwrap_or_else(|| "-".into());
        println!("    {:<14} {:>8} {:>12} {:>6}", name, fmt(t), fmt(o), ratio);
    }
}
