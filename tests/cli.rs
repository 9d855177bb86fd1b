//! The `oil` binary end to end: eval's table and JSON, determinism across
//! runs, trajectory plots, frame rendering and track generation.

mod common;

use serde_json::Value;

#[test]
fn eval_json_has_the_documented_shape_and_is_deterministic() {
    let args = ["eval", "--vehicle", "car", "--policy", "teacher:1", "--json"];
    let a = common::oil_ok(&args);
    assert_eq!(a, common::oil_ok(&args), "two runs differ");
    let v: Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["vehicle"], "car");
    assert_eq!(v["policy"], "teacher1");
    let tracks = v["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 4);
    for t in tracks {
        assert!(t["name"].as_str().unwrap().starts_with("car_test_"));
        assert!(t["error_m"].as_f64().unwrap() > 0.0 && t["time_s"].as_f64().unwrap() > 10.0);
        assert!(t["resets"].is_u64());
    }
    let mean_time: f64 = tracks.iter().map(|t| t["time_s"].as_f64().unwrap()).sum::<f64>() / 4.0;
    assert!((v["mean"]["time_s"].as_f64().unwrap() - mean_time).abs() < 1e-9);

    let u: Value = serde_json::from_str(&common::oil_ok(&["eval", "--vehicle", "uav", "--policy", "teacher:3", "--json"])).unwrap();
    for t in u["tracks"].as_array().unwrap() {
        assert!(t["gates_passed"].as_u64().unwrap() <= t["gates_total"].as_u64().unwrap());
    }
}

#[test]
fn teachers_table_has_every_teacher_and_track() {
    let out = common::oil_ok(&["eval", "--vehicle", "uav", "--policy", "teachers"]);
    for k in 1..=5 {
        assert!(out.contains(&format!("teacher{k} gates")), "{out}");
    }
    for i in 1..=4 {
        assert!(out.contains(&format!("| uav_test_{i} |")), "{out}");
    }
    assert!(out.contains("**Avg.**"));
}

#[test]
fn plots_and_renders_are_pngs_of_the_right_size() {
    let dir = std::env::temp_dir().join(format!("oil-cli-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    common::oil_ok(&["eval", "--vehicle", "car", "--policy", "teacher:2", "--track", "params/tracks/car/test_2.yaml", "--plot", d]);
    let plot = dir.join("teacher2_car_test_2.png");
    let (w, h) = png_size(&plot);
    assert!(w >= 600 && h >= 600);
    let frame = dir.join("frame.png");
    common::oil_ok(&["render", "--vehicle", "uav", "--at", "30", "--out", frame.to_str().unwrap()]);
    assert_eq!(png_size(&frame), (320, 180));
    common::oil_ok(&[
        "render",
        "--vehicle",
        "car",
        "--at",
        "30",
        "-p",
        "simulator.camera.width:=160",
        "-p",
        "simulator.camera.cx:=80",
        "--out",
        frame.to_str().unwrap(),
    ]);
    assert_eq!(png_size(&frame), (160, 180));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_flight_recorder_writes_every_step_and_gate_of_each_run() {
    let dir = std::env::temp_dir().join(format!("oil-cli-trace-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let track = "params/tracks/uav/test_2.yaml";
    let json = common::oil_ok(&["eval", "--vehicle", "uav", "--policy", "teacher:1", "--track", track, "--json", "--trace", d]);
    let score: Value = serde_json::from_str(&json).unwrap();
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let steps = read("teacher1_uav_test_2_steps.csv");
    let mut lines = steps.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 15 + 2 * 15 + 5);
    assert_eq!((header[0], header[15], header[30], header[45]), ("t", "truth1_x", "seen1_x", "throttle"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let time_s = score["tracks"][0]["time_s"].as_f64().unwrap();
    // One row per control step at 60 Hz over the flight; seen = truth without perception; UAV commands only.
    assert!((rows.len() as f64 - time_s * 60.0).abs() < 2.0, "{} rows for {time_s} s", rows.len());
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert_eq!(r[15..30], r[30..45]);
        assert!(r[46].is_empty() && !r[47].is_empty(), "steering empty, aileron set: {r:?}");
    }
    let gates = read("teacher1_uav_test_2_gates.csv");
    let gates: Vec<Vec<&str>> = gates.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(gates.len() as u64, score["tracks"][0]["gates_total"].as_u64().unwrap());
    let passed = gates.iter().filter(|g| g[3] == "1").count() as u64;
    assert_eq!(passed, score["tracks"][0]["gates_passed"].as_u64().unwrap());
    let mut approaches = 0;
    for g in &gates {
        assert_eq!(g.len(), 11, "{g:?}");
        let clearance: f32 = g[6].parse().unwrap();
        assert_eq!(g[3] == "1", clearance >= 0.0, "{g:?}");
        // Ground truth seen: no error on any approach with frames before it.
        if !g[8].is_empty() {
            approaches += 1;
            assert!(g[8..11].iter().all(|v| v.parse::<f64>() == Ok(0.0)), "{g:?}");
        }
    }
    assert!(approaches + 1 >= gates.len(), "every gate but perhaps the first has its approach: {approaches} of {}", gates.len());
    // The table is followed by the approaches' summary: no error from ground truth.
    let table = common::oil_ok(&["eval", "--vehicle", "uav", "--policy", "teacher:1", "--track", track, "--trace", d]);
    assert!(table.contains("### Approaches to the gates"), "{table}");
    assert!(table.contains(&format!("| teacher1 | {approaches} | 0.000 | 0.000 | 0 |  |")), "no gate missed: {table}");
    assert!(table.contains("| missed gates | their mean abs. bias (m) |"), "{table}");
    // A car has no gates file.
    let car =
        common::oil_ok(&["eval", "--vehicle", "car", "--policy", "teacher:1", "--track", "params/tracks/car/test_1.yaml", "--trace", d]);
    assert!(!car.contains("Approaches"), "{car}");
    assert!(dir.join("teacher1_car_test_1_steps.csv").exists() && !dir.join("teacher1_car_test_1_gates.csv").exists());
    std::fs::remove_dir_all(&dir).ok();
}

fn png_size(path: &std::path::Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[1..4], b"PNG");
    (u32::from_be_bytes(bytes[16..20].try_into().unwrap()), u32::from_be_bytes(bytes[20..24].try_into().unwrap()))
}

#[test]
fn track_generate_is_deterministic_and_matches_the_committed_file() {
    let a = common::oil_ok(&["track", "generate", "--vehicle", "car", "--seed", "203", "--name", "car_test_3"]);
    assert_eq!(a, common::read("params/tracks/car/test_3.yaml"));
    let b = common::oil_ok(&["track", "generate", "--vehicle", "uav", "--seed", "77"]);
    assert_eq!(b, common::oil_ok(&["track", "generate", "--vehicle", "uav", "--seed", "77"]));
    assert_ne!(b, common::oil_ok(&["track", "generate", "--vehicle", "uav", "--seed", "78"]));
}

#[test]
fn track_info_reads_each_files_own_vehicle() {
    // regression: a UAV file without --vehicle was refused as "expected a car"
    let out = common::oil_ok(&["track", "info", "--track", "params/tracks/uav/test_2.yaml", "--track", "params/tracks/car/test_1.yaml"]);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert!(lines[0].starts_with("uav_test_2: uav, lap 234 m, 8 gates"), "{out}");
    assert!(lines[1].starts_with("car_test_1: car, lap"), "{out}");
    // naming the vehicle still checks the file against it
    let out = common::oil(&["track", "info", "--vehicle", "car", "--track", "params/tracks/uav/test_2.yaml"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("track is for a uav, expected a car"), "{err}");
    // without files: a vehicle's committed test tracks, the car's by default
    assert_eq!(common::oil_ok(&["track", "info", "--vehicle", "uav"]).lines().filter(|l| l.contains(": uav, lap")).count(), 4);
    assert_eq!(common::oil_ok(&["track", "info"]).lines().filter(|l| l.contains(": car, lap")).count(), 4);
}

#[test]
fn bad_flags_and_params_are_clear_errors() {
    let out = common::oil(&["eval", "--vehicle", "boat"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("boat"));
    let out = common::oil(&["eval", "--policy", "teacher:9"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("teacher 9"));
    let out = common::oil(&["eval", "-p", "simulator.rate_hz:=fast"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("rate_hz"), "{err}");
    // Options with a fixed set of values list them (clap ValueEnum), before anything runs.
    for (args, listed) in [
        (&["launch", "--mode", "fast"][..], "[possible values: lockstep, realtime]"),
        (&["launch", "--vehicle", "boat"][..], "boat"),
        (&["dataset", "--split", "val", "--out", "never.mcap"][..], "[possible values: train, test]"),
    ] {
        let out = common::oil(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(listed), "{args:?}: {err}");
    }
    assert!(!common::root().join("never.mcap").exists());
    // A middleware the nodes do not speak is refused at once, not answered with DDS.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_oil"))
        .args(["node", "teacher_pid"])
        .env("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("RMW_IMPLEMENTATION=rmw_zenoh_cpp") && err.contains("DDS only"), "{err}");
}

/// Regression: the README's perception recipe (`oil dataset --out
/// data/car_train.mcap`) stopped with "data/car_train.mcap.partial: No such
/// file or directory" on a fresh clone, and `oil track generate --out` into
/// a new folder likewise; every command that writes a file creates its folder.
#[test]
fn commands_that_write_a_file_create_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let path = |rel: &str| dir.path().join(rel).display().to_string();
    let out = common::oil_ok(&[
        "dataset",
        "--vehicle",
        "car",
        "--split",
        "test",
        "--samples-per-track",
        "1",
        "--input",
        "64x96",
        "--out",
        &path("data/new/car.mcap"),
    ]);
    assert!(dir.path().join("data/new/car.mcap").is_file(), "{out}");
    common::oil_ok(&["track", "generate", "--vehicle", "uav", "--seed", "7", "--out", &path("tracks/uav/mine.yaml")]);
    assert!(dir.path().join("tracks/uav/mine.yaml").is_file());
    common::oil_ok(&["render", "--vehicle", "car", "--at", "10", "--out", &path("frames/a/frame.png")]);
    assert_eq!(png_size(&dir.path().join("frames/a/frame.png")), (320, 180));
    let blocked = dir.path().join("file");
    std::fs::write(&blocked, b"x").unwrap();
    let out = common::oil(&["track", "generate", "--vehicle", "car", "--seed", "7", "--out", &path("file/t.yaml")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("creating the folder"), "{err}");
}

#[test]
fn benchmarks_run_and_report_rates() {
    let out = common::oil_ok(&["bench", "train", "--phases", "2", "--updates", "20"]);
    assert!(out.contains("observe") && out.contains("updates/s") && out.contains("DDPG") && out.contains("uav"), "{out}");
    let out = common::oil_ok(&["bench", "race", "--vehicle", "car", "--every", "1500", "--steps", "3000"]);
    assert!(out.contains("teacher5") && out.contains("every teacher:") && out.matches(" m ").count() >= 6, "{out}");
    let out = common::oil_ok(&["bench", "sim", "--steps", "2000", "--frames", "5", "--rollout-reps", "1"]);
    assert!(out.contains("steps/s") && out.contains("frames/s") && out.contains("speed-up"), "{out}");
    assert_eq!(out.matches("x one core)").count(), 2, "frames/s on every core against one, each vehicle: {out}");
    // The renderer's kernels: the portable ones against this CPU's best, each vehicle.
    let best = oil_sim::render::Kernels::detect().name();
    assert_eq!(out.matches("camera frames, portable").count(), 2, "{out}");
    assert_eq!(out.matches(&format!("camera frames, {best} ")).count(), if best == "portable" { 4 } else { 2 }, "{out}");
    assert_eq!(out.matches("x portable)").count(), 2, "{out}");
    // 61x260: wide enough for the first convolution one colour channel at a time on tract's kernels;
    // with AVX-512 or AVX2 both sizes run layers on ours, each timed against the file's graph
    let out = common::oil_ok(&["bench", "perception", "--sizes", "64x96,61x260", "--runs", "5", "--steps", "1"]);
    assert!(out.contains("images/s") && out.contains("tract p50") && out.contains("tract / onnxruntime"), "{out}");
    let direct = oil_perception::direct_conv::Isa::detect().is_some();
    // The instruction sets the kernels run on, training and inference.
    let header = if direct { "our AVX" } else { "tract's kernels (no AVX2+FMA here)" };
    assert!(out.lines().any(|l| l.contains("(our kernels: gemm ") && l.contains(header)), "{out}");
    // Training on our kernels against burn's at each size, and against PyTorch (or why it was not measured).
    assert_eq!(out.matches("ours / burn").count(), 2, "{out}");
    assert_eq!(out.matches("ours / PyTorch").count() + out.matches("PyTorch not measured").count(), 2, "{out}");
    let (as_written, per_channel) = if direct { (2, 1) } else { (1, 0) };
    assert_eq!(out.matches("the graph as written (im2col)").count(), as_written, "{out}");
    assert_eq!(out.matches("tract's kernels alone, first convolution per colour channel").count(), per_channel, "{out}");
    assert_eq!(out.matches("on our kernels, AVX").count(), if direct { 2 } else { 0 }, "{out}");
    // On a CPU with AVX-512 the AVX2 plan (as an AVX2-only CPU runs) is timed too, each plan against onnxruntime.
    let avx512 = oil_perception::direct_conv::Isa::detect() == Some(oil_perception::direct_conv::Isa::Avx512);
    assert_eq!(out.matches("our kernels on AVX2+FMA alone").count(), if avx512 { 2 } else { 0 }, "{out}");
    assert_eq!(out.matches("tract / onnxruntime = ").count(), if avx512 { 4 } else { 2 }, "{out}");
    assert_eq!(out.matches("in turns with tract)").count(), 2, "{out}");
    assert_eq!(out.matches("fit_frames:").count(), 2, "a camera frame fitted to each size (or why not): {out}");
    // Rendered views held raw and compressed, at each size: compressed takes less memory.
    let held: Vec<&str> = out.lines().filter(|l| l.contains("views held for training (96 rendered UAV views)")).collect();
    assert_eq!(held.len(), 2, "{out}");
    for l in held {
        let less: f64 = l.split("kB (").nth(1).and_then(|r| r.split('x').next()).and_then(|x| x.parse().ok()).unwrap_or(0.0);
        assert!(less > 1.5 && l.contains("compressed / raw"), "{l}");
    }
    for layer in ["conv0", "conv4", "fc0", "out"] {
        let timed = |l: &str| {
            let v: Vec<&str> = l.split_whitespace().collect();
            v.len() == 4 && v[0] == layer && v[1..].iter().all(|x| x.parse::<f64>().is_ok_and(|x| x > 0.0))
        };
        assert!(out.lines().any(timed), "no {layer} row with tract and onnxruntime times: {out}");
    }
    let out = common::oil_ok(&["bench", "bag", "--frames", "10", "--graph-seconds", "0"]);
    assert!(out.matches("MB/s").count() >= 4, "{out}");
}

#[test]
fn reproduce_writes_tables_results_models_and_figures() {
    let dir = std::env::temp_dir().join(format!("oil-reproduce-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let out = common::oil_ok(&[
        "reproduce",
        "--vehicle",
        "car",
        "--seeds",
        "1",
        "--no-ablations",
        "--steps",
        "3000",
        "--unseen",
        "1",
        "--out",
        d,
    ]);
    assert!(out.contains("Regular baselines") && out.contains("Learned baselines") && out.contains("seed 0: OIL"), "{out}");
    assert!(out.contains("seed 0, 1 unseen tracks: OIL") && out.contains("The claim (OIL (all teachers) beats every teacher"), "{out}");
    let results: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let policies = results[0]["policies"].as_array().unwrap();
    let names: Vec<&str> = policies.iter().map(|p| p["policy"].as_str().unwrap()).collect();
    for n in ["teacher1", "teacher5", "bc_best", "bc_all", "dagger_best", "dagger_all", "ddpg", "oil_best", "oil_all"] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    assert!(results[0]["claim_holds"].is_boolean() && results[0]["dominated_by"].is_array());
    let unseen = &results[0]["unseen"];
    assert_eq!(unseen["tracks"].as_array().unwrap().len(), 1, "{unseen}");
    assert!(unseen["tracks"][0].as_str().unwrap().starts_with("car_seed"), "a generated track: {unseen}");
    assert!(unseen["claim_holds"].is_boolean() && unseen["policies"].as_array().unwrap().len() == policies.len());
    for p in policies {
        assert_eq!(p["tracks"].as_array().unwrap().len(), 4);
    }
    assert!(dir.join("tables.md").exists());
    assert!(dir.join("seed_0/oil_all/model.onnx").exists() && dir.join("seed_0/oil_all/learning_curve.png").exists());
    assert!(dir.join("trajectories/oil_all_car_test_1.png").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn tune_sweeps_on_validation_tracks_and_names_a_preferred_combination() {
    let dir = std::env::temp_dir().join(format!("oil-tune-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let args = ["tune", "--vehicle", "car", "--steps", "2500", "--validation", "1", "--out", d];
    let out = common::oil_ok(&[&args[..], &["--sweep", "supervisor.oil.max_rehearsals:=5,2"]].concat());
    assert!(out.contains("1 generated validation tracks") && out.contains("car_seed10000000"), "{out}");
    assert!(out.contains("#1 supervisor.oil.max_rehearsals:=5") && out.contains("#2 supervisor.oil.max_rehearsals:=2"), "{out}");
    assert!(out.contains("| teacher1 |") && out.contains("preferred: #"), "{out}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("tune.json")).unwrap()).unwrap();
    assert_eq!(v["combinations"].as_array().unwrap().len(), 2);
    assert!(v["preferred"].is_array() && v["validation_tracks"][0] == "car_seed10000000", "{v}");
    let bad = common::oil(&[&args[..], &["--sweep", "alpha=1"]].concat());
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("node.name:=v1,v2"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_dataset_can_add_generated_tracks_to_the_committed_ones() {
    let dir = std::env::temp_dir().join(format!("oil-cli-generated-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("g.mcap").display().to_string();
    let args =
        ["dataset", "--vehicle", "uav", "--split", "test", "--samples-per-track", "2", "--input", "61x61", "--seed", "4", "--out", &out];
    let printed = common::oil_ok(&[&args[..], &["--generated-tracks", "2"]].concat());
    let v: serde_json::Value = serde_json::from_str(printed.lines().last().unwrap()).unwrap();
    assert_eq!((v["tracks"].as_u64(), v["samples"].as_u64()), (Some(6), Some(12)), "4 test tracks and 2 generated: {printed}");
    let too_many = common::oil(&[&args[..], &["--generated-tracks", "10001"]].concat());
    let err = String::from_utf8_lossy(&too_many.stderr);
    assert!(!too_many.status.success() && err.contains("at most 10000 tracks to a set"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dataset_train_perception_and_eval_run_end_to_end() {
    let dir = std::env::temp_dir().join(format!("oil-cli-perception-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let d = |f: &str| dir.join(f).display().to_string();
    let out = common::oil_ok(&["dataset", "--vehicle", "car", "--out", &d("train.mcap"), "--samples-per-track", "6", "--input", "64x96"]);
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["samples"], 36, "6 views on each of the 6 training tracks: {out}");
    common::oil_ok(&[
        "train-perception",
        "--data",
        &d("train.mcap"),
        "--out",
        &d("model"),
        "--epochs",
        "2",
        "--batch-size",
        "12",
        "--lr-schedule",
        "cosine",
    ]);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("model/perception.json")).unwrap()).unwrap();
    assert_eq!(summary["config"]["cosine_updates"], 6, "2 epochs of 3 batches: {summary}");
    // By default each waypoint coordinate is standardised: the far waypoints spread more.
    let spread: Vec<f64> = summary["label_scale"]["std"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(spread.len(), 10, "{summary}");
    assert!(spread[8] > spread[0], "the fifth waypoint's x spreads more than the first's: {spread:?}");
    for f in ["perception.onnx", "metrics.csv", "loss_curve.png", "perception.json"] {
        assert!(dir.join("model").join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("model/metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "a header and a row per epoch: {csv}");
    let out = common::oil_ok(&["perception", "eval", "--model", &d("model/perception.onnx"), "--samples-per-track", "3"]);
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["views"], 12);
    assert_eq!(v["per_waypoint_m"].as_array().unwrap().len(), 5);
    assert_eq!(v["per_axis_m"]["y"].as_array().unwrap().len(), 5, "{v}");
    assert!(v["mean_error_m"].as_f64().unwrap().is_finite());
    // The model over the images of a bag, against the waypoints recorded with them.
    let out = common::oil_ok(&["bag", "eval", &d("train.mcap"), "--perception", &d("model/perception.onnx")]);
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["pairs"], 36, "{out}");
    let wrong = common::oil(&["bag", "eval", "bags/car_camera.mcap", "--perception", &d("model/perception.onnx")]);
    let err = String::from_utf8_lossy(&wrong.stderr);
    assert!(err.contains("refused all 119 images") && err.contains("320x180 image, expected 96x64"), "{err}");
    // The protocol driven from predicted waypoints (one test track; this tiny model drives badly).
    let out = common::oil_ok(&[
        "eval",
        "--vehicle",
        "car",
        "--policy",
        "teacher:1",
        "--perception",
        &d("model/perception.onnx"),
        "--track",
        "params/tracks/car/test_1.yaml",
    ]);
    assert!(out.contains("waypoints from the perception network") && out.contains("teacher1"), "{out}");
    // A dataset of another vehicle's model, or a missing file, is a clear error.
    let bad = common::oil(&["eval", "--vehicle", "uav", "--policy", "teacher:1", "--perception", &d("model/perception.onnx")]);
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("the perception model is for the car"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let missing = common::oil(&["train-perception", "--data", &d("nope.mcap"), "--out", &d("m2")]);
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.mcap"));
    // Data bigger than the memory left is refused from the bags' metadata, before any is read.
    let file = std::fs::File::create(dir.join("huge.mcap")).unwrap();
    let mut bag = oil_bag::BagWriter::new(std::io::BufWriter::new(file), &oil_bag::BagOptions::default()).unwrap();
    let meta = [("vehicle", "car"), ("height", "64"), ("width", "96"), ("samples", "1000000000000")];
    bag.write_metadata("oil_dataset", meta.into_iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()).unwrap();
    bag.finish().unwrap();
    let huge = common::oil(&["train-perception", "--data", &d("train.mcap"), "--data", &d("huge.mcap"), "--out", &d("m6")]);
    let err = String::from_utf8_lossy(&huge.stderr);
    assert!(err.contains("1000000000036 views of 64x96 need 18472") && err.contains("GB is available"), "{err}");
    assert!(!huge.status.success() && !dir.join("m6").exists(), "nothing written");
    // Training goes on from the exported network (here with the shape loss); one of another size is refused.
    common::oil_ok(&[
        "train-perception",
        "--data",
        &d("train.mcap"),
        "--out",
        &d("m4"),
        "--epochs",
        "1",
        "--init",
        &d("model/perception.onnx"),
        "--shape-weight",
        "0.5",
        "--hard-share",
        "0.25",
    ]);
    assert!(dir.join("m4/perception.onnx").exists());
    let config: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m4/perception.json")).unwrap()).unwrap();
    assert_eq!(config["config"]["shape_weight"], 0.5, "{config}");
    assert_eq!(config["config"]["hard_share"], 0.25, "{config}");
    common::oil_ok(&["dataset", "--vehicle", "car", "--out", &d("small.mcap"), "--samples-per-track", "1", "--input", "61x61"]);
    let other = common::oil(&["train-perception", "--data", &d("small.mcap"), "--out", &d("m5"), "--init", &d("model/perception.onnx")]);
    assert!(
        String::from_utf8_lossy(&other.stderr).contains("takes 64x96 images with 10 outputs, the data is car 61x61"),
        "{}",
        String::from_utf8_lossy(&other.stderr)
    );
    let schedule = common::oil(&["train-perception", "--data", &d("train.mcap"), "--out", &d("m3"), "--lr-schedule", "step"]);
    let err = String::from_utf8_lossy(&schedule.stderr);
    assert!(err.contains("invalid value 'step' for '--lr-schedule") && err.contains("[possible values: constant, cosine]"), "{err}");
    let scale = common::oil(&["train-perception", "--data", &d("train.mcap"), "--out", &d("m6"), "--label-scale", "log"]);
    let err = String::from_utf8_lossy(&scale.stderr);
    assert!(err.contains("invalid value 'log' for '--label-scale") && err.contains("[possible values: standardise, uniform]"), "{err}");
    let shape = common::oil(&["train-perception", "--data", &d("train.mcap"), "--out", &d("m8"), "--shape-weight", "nan"]);
    assert!(String::from_utf8_lossy(&shape.stderr).contains("--shape-weight NaN: a weight of zero or more"));
    for share in ["0", "1.5", "nan"] {
        let bad = common::oil(&["train-perception", "--data", &d("train.mcap"), "--out", &d("m9"), &format!("--hard-share={share}")]);
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(err.contains("a share above 0 and at most 1") && err.contains("--hard-share"), "{err}");
    }

    // Views from flights: a teacher driving from this model's waypoints on a
    // test track, every 40th frame kept with its ground truth ...
    let model = d("model/perception.onnx");
    let flight = [
        "--track",
        "params/tracks/car/test_1.yaml",
        "--flights",
        "teacher:1",
        "--flight-perception",
        &model,
        "--flight-every",
        "40",
        "--flight-turn-every",
        "10",
    ];
    let flights_bag = d("flights.mcap");
    // (no --input: the views come at the size the flights' model takes)
    let flights = [&["dataset", "--vehicle", "car", "--out", &flights_bag][..], &flight[..]].concat();
    let out = common::oil_ok(&flights);
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let flown = v["samples"].as_u64().unwrap();
    assert!(flown > 5 && v["input"] == "64x96", "{out}");
    // ... trained on beside the sampled views ...
    common::oil_ok(&["train-perception", "--data", &d("train.mcap"), "--data", &flights_bag, "--out", &d("m7"), "--epochs", "1"]);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("m7/perception.json")).unwrap()).unwrap();
    assert_eq!(summary["samples"].as_u64().unwrap(), 36 + flown, "{summary}");
    let mixed = common::oil(&["train-perception", "--data", &d("train.mcap"), "--data", &d("small.mcap"), "--out", &d("m8")]);
    assert!(
        String::from_utf8_lossy(&mixed.stderr).contains("small.mcap holds car 61x61 images"),
        "{}",
        String::from_utf8_lossy(&mixed.stderr)
    );
    // ... timed as a file of one's own ...
    let out = common::oil_ok(&["bench", "perception", "--model", &model, "--runs", "3"]);
    assert!(out.contains("perception.onnx (64x96") && out.contains("tract / onnxruntime") && !out.contains("training"), "{out}");
    // ... and the error measured on the views the driver flies through.
    let out = common::oil_ok(&[&["perception", "eval", "--model", &model][..], &flight[..]].concat());
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["views"].as_u64().unwrap(), flown, "the same flight, the same views: {out}");
    assert!(v["source"].as_str().unwrap().contains("teacher:1's flights") && out.contains("teacher1@car_test_1"), "{out}");
    let lone = common::oil(&["dataset", "--vehicle", "car", "--out", &d("x.mcap"), "--flight-every", "3"]);
    assert!(String::from_utf8_lossy(&lone.stderr).contains("--flights"), "{}", String::from_utf8_lossy(&lone.stderr));
    let never = common::oil(&["dataset", "--vehicle", "car", "--out", &d("x.mcap"), "--flights", "teacher:1", "--flight-every", "0"]);
    assert!(String::from_utf8_lossy(&never.stderr).contains("--flight-every"), "{}", String::from_utf8_lossy(&never.stderr));
    let flat = common::oil(&["dataset", "--vehicle", "car", "--out", &d("x.mcap"), "--flights", "teacher:1", "--flight-turn-angle", "0"]);
    let err = String::from_utf8_lossy(&flat.stderr);
    assert!(err.contains("--flight-turn-angle 0: a positive number of degrees"), "{err}");
    let share = common::oil(&["dataset", "--vehicle", "uav", "--out", &d("x.mcap"), "--gate-share", "1.5"]);
    let err = String::from_utf8_lossy(&share.stderr);
    assert!(err.contains("--gate-share 1.5: a share from 0 to 1"), "{err}");
    let back = common::oil(&["dataset", "--vehicle", "uav", "--out", &d("x.mcap"), "--gate-share", "0.5", "--gate-approach=-2"]);
    let err = String::from_utf8_lossy(&back.stderr);
    assert!(err.contains("--gate-approach -2: metres, 0 or more"), "{err}");
    let flown = common::oil(&["dataset", "--vehicle", "uav", "--out", &d("x.mcap"), "--gate-share", "0.5", "--flights", "teacher:1"]);
    let err = String::from_utf8_lossy(&flown.stderr);
    assert!(err.contains("--gate-share") && err.contains("--flights"), "{err}");
    assert!(!std::path::Path::new(&d("x.mcap")).exists() && !std::path::Path::new(&d("x.mcap.partial")).exists(), "nothing written");
    let missing = common::oil(&[
        "dataset",
        "--vehicle",
        "car",
        "--out",
        &d("x.mcap"),
        "--flights",
        "teacher:1",
        "--flight-perception",
        &d("none.onnx"),
    ]);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("--flight-perception") && err.contains("none.onnx"), "{err}");
    let uav_model =
        common::oil(&["dataset", "--vehicle", "uav", "--out", &d("x.mcap"), "--flights", "teacher:1", "--flight-perception", &model]);
    let err = String::from_utf8_lossy(&uav_model.stderr);
    assert!(err.contains("--flight-perception") && err.contains("the perception model is for the car, not the uav"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_vehicle_binary_depends_on_neither_burn_nor_plotters() {
    // What `cargo build -p oil-vehicle` links: the nodes a vehicle runs, without the training stack.
    let out = std::process::Command::new(env!("CARGO"))
        .args(["tree", "--locked", "-p", "oil-vehicle", "-e", "normal", "--prefix", "none"])
        .current_dir(common::root())
        .output()
        .expect("running cargo tree");
    assert!(out.status.success(), "cargo tree: {}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    for name in ["oil-nodes", "oil-ros", "tract-onnx", "rustdds"] {
        assert!(tree.lines().any(|l| l.starts_with(&format!("{name} "))), "oil-vehicle should link {name}:\n{tree}");
    }
    // Nor the Foxglove SDK (and its tokio server): the live view is the `oil` binary's bridge.
    for name in ["burn", "plotters", "oil-train", "indicatif", "foxglove"] {
        let found: Vec<&str> = tree.lines().filter(|l| l.starts_with(&format!("{name} ")) || l.starts_with(&format!("{name}-"))).collect();
        assert!(found.is_empty(), "oil-vehicle links {found:?}");
    }
}
