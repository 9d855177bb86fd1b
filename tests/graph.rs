//! The ROS 2 nodes over DDS, on loopback only (ROS_LOCALHOST_ONLY=1, each test
//! in its own domain): a lockstep simulator driven by a PID teacher node
//! drives exactly as the same teacher does in process; a Cyclone DDS peer
//! (PyPI `cyclonedds`) receives our Odometry, Path and Image with the right
//! fields; a Cyclone camera drives our perception node through a remap and
//! the waypoints that come back equal our own inference (also from a
//! camera's larger bgr8 frames, fitted to the model); every node's
//! `/diagnostics` reaches a Cyclone peer with its rates; a Cyclone client
//! calls the nodes' parameter services (both service mappings), retunes a
//! teacher and is refused what cannot change; bad arguments are clear errors. The Python peer comes from
//! `OIL_PYTHON` (default `.venv/bin/python`, made by tests/setup.sh); without
//! it the test fails, it is never skipped.

mod common;

use common::{cyclone_peer, finish, oil_node};

use oil_core::VehicleKind;
use oil_msgs::topics;
use oil_sim::Simulator;
use serde_json::Value;
use std::process::Command;
use std::time::Duration;

#[test]
fn lockstep_simulator_and_teacher_over_dds_drive_like_in_process() {
    let steps = 1500;
    let teacher = oil_node(61, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=3", "-r", "/teacher_1/cmd:=/cmd"])
        .spawn()
        .unwrap();
    let max = format!("max_steps:={steps}");
    let sim = oil_node(61, &["simulator", "--ros-args", "-p", &max, "-p", "track:=car_test_2"]).spawn().unwrap();
    let summary = finish(sim, Duration::from_secs(120), "simulator");
    let t = finish(teacher, Duration::from_secs(30), "teacher");
    assert_eq!(summary["steps"], steps);
    assert_eq!(summary["safe_commands"], 0);
    assert_eq!(t["commands"], steps, "{t}");
    // The same teacher in process, on the same track and configuration.
    let track = common::tracks(VehicleKind::Car, "test").remove(1);
    let mut sim = Simulator::new(&track, common::sim_config(VehicleKind::Car));
    let mut teacher = common::teachers(VehicleKind::Car).remove(0);
    let (mut progress, mut error) = (0.0f64, 0.0f64);
    for _ in 0..steps {
        let o = sim.observe();
        let info = sim.step(teacher.act(&o, sim.dt()));
        progress += info.progress_m as f64;
        error += info.error_m as f64;
        assert!(!info.terminal);
    }
    let (p, e) = (summary["progress_m"].as_f64().unwrap(), summary["mean_error_m"].as_f64().unwrap());
    assert!((p - progress).abs() < 1e-6 * progress, "over DDS {p} m, in process {progress} m");
    assert!((e - error / steps as f64).abs() < 1e-6, "over DDS {e} m, in process {} m", error / steps as f64);
    assert!(progress > 100.0);
}

#[test]
fn a_cyclone_vehicle_drives_our_teacher_through_remapped_topics() {
    let domain = 64u16;
    let teacher = oil_node(
        domain,
        &[
            "teacher_pid",
            "--ros-args",
            "-p",
            "teacher_id:=1",
            "-p",
            "max_idle_s:=4",
            "-r",
            "/odom:=/real/odom",
            "-r",
            "/waypoints:=/real/path",
        ],
    )
    .spawn()
    .unwrap();
    let frames = 20;
    let peer = cyclone_peer("cyclone_drive.py", &[domain.to_string(), frames.to_string()]);
    let seen = finish(peer, Duration::from_secs(90), "cyclone vehicle");
    let t = finish(teacher, Duration::from_secs(30), "teacher");
    let stamps: Vec<u64> = seen["stamps"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert!(stamps.len() >= frames - 2, "commands came back for frames {stamps:?} of 1..={frames} ({t})");
    assert!(stamps.iter().all(|s| (1..=frames as u64).contains(s)));
    // The lane bends left, so the teacher steers left (positive), every time.
    let steering: Vec<f64> = seen["steering"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(steering.iter().all(|s| *s > 0.0 && *s <= 1.0), "{steering:?}");
}

#[test]
fn a_cyclone_peer_receives_odometry_waypoints_and_images() {
    let domain = 62u16;
    let listener = cyclone_peer("cyclone_listen.py", &[domain.to_string(), "8".to_string()]);
    // Realtime with nobody driving: the watchdog holds the car braked at the start.
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "camera:=true", "-p", "max_steps:=300"])
        .spawn()
        .unwrap();
    let summary = finish(sim, Duration::from_secs(60), "simulator");
    assert_eq!(summary["steps"], 300);
    assert!(summary["safe_commands"].as_u64().unwrap() > 250, "{summary}");
    let seen = finish(listener, Duration::from_secs(60), "cyclone listener");
    for topic in ["odom", "waypoints", "image"] {
        assert!(seen[topic].as_u64().unwrap() > 10, "the Cyclone peer got too few {topic} samples: {seen}");
    }
    let o = &seen["odom_last"];
    assert_eq!(o["frame_id"], "odom");
    assert_eq!(o["child_frame_id"], "base_link");
    assert_eq!(o["covariance_len"], 36);
    assert!(o["qw"].as_f64().unwrap().abs() > 0.0 && o["stamp"].as_f64().unwrap() > 0.0, "{o}");
    let w = &seen["waypoints_last"];
    assert_eq!(w["frame_id"], "base_link");
    assert_eq!(w["poses"], 5);
    let xs: Vec<f64> = w["x"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(xs.windows(2).all(|p| p[1] > p[0]), "waypoints ahead, nearest first: {xs:?}");
    let i = &seen["image_last"];
    assert_eq!((i["width"].as_u64(), i["height"].as_u64()), (Some(320), Some(180)));
    assert_eq!(i["encoding"], "rgb8");
    assert_eq!(i["step"], 960);
    assert_eq!(i["bytes"], 320 * 180 * 3);
    assert!(i["mean"].as_f64().unwrap() > 5.0, "a rendered frame is not black: {i}");
}

#[test]
fn bad_node_arguments_are_clear_errors() {
    for (args, needle) in [
        (vec!["simulator", "--ros-args", "-p", "mode:=fast"], "expected `lockstep` or `realtime`"),
        (vec!["simulator", "--ros-args", "-p", "track:=nowhere"], "no car track `nowhere`"),
        (vec!["simulator", "--ros-args", "-r", "oops"], "NAME:=VALUE"),
        (vec!["teacher_pid", "--ros-args", "-p", "teacher_id:=9"], "teacher 9 does not exist"),
        (vec!["warp_drive"], "unknown node"),
        (vec!["perception", "--ros-args"], "parameter model:=FILE"),
        // Each node's own parameters are typed: a wrong value names the parameter and its source.
        (vec!["teacher_pid", "--ros-args", "-p", "max_idle_s:=soon"], "command line (-p): parameter `max_idle_s`"),
        (vec!["control", "--ros-args", "-p", "max_idle_s:=[1, 2]"], "command line (-p): parameter `max_idle_s`"),
        (
            vec!["perception", "--ros-args", "-p", "model:=x.onnx", "-p", "kernels:=fast"],
            "unknown variant `fast`, expected one of `fastest`",
        ),
        (vec!["publish_model", "--ros-args", "-p", "version:=-1"], "command line (-p): parameter `version`"),
    ] {
        let out = oil_node(63, &args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle), "{args:?}: {err}");
    }
    // The same from a parameter file's section for the node, which the error names.
    let dir = tempfile::tempdir().unwrap();
    for (node, extra, section, needle) in [
        ("control", "vehicle:=car", "control:\n  ros__parameters:\n    max_idle_s: soon\n", "parameter `max_idle_s`"),
        ("teacher_pid", "teacher_id:=2", "teacher_2:\n  ros__parameters:\n    max_idle_s: [1]\n", "parameter `max_idle_s`"),
        ("perception", "model:=x.onnx", "/**:\n  ros__parameters:\n    fit_frames: 3\n", "parameter `fit_frames`"),
    ] {
        let file = dir.path().join(format!("{node}.yaml"));
        std::fs::write(&file, section).unwrap();
        let f = file.to_str().unwrap();
        let out = oil_node(63, &[node, "--ros-args", "--params-file", f, "-p", extra]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(&format!("{f}: {needle}")), "{node}: {err}");
    }
}

#[test]
fn a_teachers_node_parameters_in_its_section_are_not_taken_for_gains() {
    // teacher_1's section holds its gains and, as ROS 2 reads it, the node's own parameters.
    let mut yaml = common::read("params/car.yaml");
    yaml = yaml.replacen("teacher_1:\n  ros__parameters:\n", "teacher_1:\n  ros__parameters:\n    max_idle_s: 1.5\n", 1);
    assert!(yaml.contains("max_idle_s: 1.5"), "params/car.yaml has a teacher_1 section");
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("car.yaml");
    std::fs::write(&file, yaml).unwrap();
    let start = std::time::Instant::now();
    let teacher = oil_node(92, &["teacher_pid", "--ros-args", "--params-file", file.to_str().unwrap()]).spawn().unwrap();
    let summary = finish(teacher, Duration::from_secs(20), "teacher_pid with max_idle_s from its section");
    assert_eq!(summary["node"], "teacher_1");
    assert!(start.elapsed() < Duration::from_secs(15), "max_idle_s 1.5 from the file ended the idle node");
}

#[test]
fn the_control_node_refuses_a_wrong_model_and_hot_swaps_a_good_one() {
    let base = std::env::temp_dir().join(format!("oil-graph-models-{}", std::process::id()));
    let (car, uav) = (base.join("car"), base.join("uav"));
    for (vehicle, dir) in [("car", &car), ("uav", &uav)] {
        common::oil_ok(&["train", "--vehicle", vehicle, "--algo", "bc", "--steps", "2000", "--out", dir.to_str().unwrap()]);
    }
    let domain = 65u16;
    let control = oil_node(domain, &["control", "--ros-args", "-p", "max_idle_s:=3", "-r", "/control/cmd:=/cmd"]).spawn().unwrap();
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=420"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let wrong = format!("model:={}", uav.display());
    let bad = oil_node(domain, &["publish_model", "--ros-args", "-p", &wrong, "-p", "version:=1", "-p", "hold_s:=1"]).spawn().unwrap();
    finish(bad, Duration::from_secs(30), "publish_model (uav)");
    let good_model = format!("model:={}", car.display());
    let good =
        oil_node(domain, &["publish_model", "--ros-args", "-p", &good_model, "-p", "version:=2", "-p", "hold_s:=2"]).spawn().unwrap();
    finish(good, Duration::from_secs(30), "publish_model (car)");
    let summary = finish(sim, Duration::from_secs(60), "simulator");
    let c = finish(control, Duration::from_secs(30), "control");
    assert_eq!(c["models_refused"], 1, "{c}");
    assert_eq!(c["models_loaded"], 1, "{c}");
    assert_eq!(c["model_version"], 2, "{c}");
    let (sent, safe) = (c["commands"].as_u64().unwrap(), c["safe_commands"].as_u64().unwrap());
    assert!(safe > 0 && sent > safe + 60, "the model drove after the swap: {c}");
    assert!(summary["progress_m"].as_f64().unwrap() > 1.0, "{summary}");
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn the_latency_benchmark_answers_every_frame() {
    let out = Command::new(env!("CARGO_BIN_EXE_oil"))
        .args(["bench", "graph", "--seconds", "1", "--rates", "30"])
        .env("ROS_DOMAIN_ID", "66")
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("p99") && text.contains("30/30 answered"),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn launch_runs_the_graph_as_processes_and_in_process_with_the_same_result() {
    let run = |domain: &str, extra: &[&str]| -> Value {
        let text = common::launch(domain, &[&["--steps", "300", "--driver", "teacher:3"], extra].concat());
        let line = text.lines().find(|l| l.contains("\"node\":\"simulator\"")).unwrap_or_else(|| panic!("no simulator summary: {text}"));
        assert_eq!(text.lines().filter(|l| l.contains("\"commands\"")).count(), 5, "five teacher summaries: {text}");
        serde_json::from_str(line.trim_start_matches("[simulator] ")).unwrap()
    };
    let processes = run("67", &[]);
    let threads = run("68", &["--in-process"]);
    assert_eq!(processes["steps"], 300);
    assert_eq!(processes["safe_commands"], 0);
    assert_eq!(processes["progress_m"], threads["progress_m"]);
    assert_eq!(processes["mean_error_m"], threads["mean_error_m"]);
}

#[test]
fn our_nodes_follow_a_cyclone_published_clock() {
    let dir = std::env::temp_dir().join(format!("oil-graph-clock-{}", std::process::id()));
    common::oil_ok(&["train", "--vehicle", "car", "--algo", "bc", "--steps", "1000", "--out", dir.to_str().unwrap()]);
    let domain = 69u16;
    let peer = cyclone_peer("cyclone_clock.py", &[domain.to_string(), "20".to_string()]);
    let model = format!("model:={}", dir.display());
    let publisher =
        oil_node(domain, &["publish_model", "--ros-args", "-p", &model, "-p", "version:=7", "-p", "use_sim_time:=true", "-p", "hold_s:=3"])
            .spawn()
            .unwrap();
    let ours = finish(publisher, Duration::from_secs(40), "publish_model");
    let seen = finish(peer, Duration::from_secs(40), "cyclone clock");
    assert_eq!(ours["stamp_s"], 4242.5, "{ours}");
    assert_eq!(seen["models"], 1, "{seen}");
    assert_eq!(seen["stamp"], 4242.5, "the model is stamped with the peer's /clock: {seen}");
    assert_eq!((seen["version"].as_u64(), seen["vehicle"].as_str(), seen["format"].as_str()), (Some(7), Some("car"), Some("onnx")));
    assert_eq!(seen["bytes"].as_u64(), Some(std::fs::metadata(dir.join("model.onnx")).unwrap().len()));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_supervisor_retrains_online_and_the_control_node_drives_each_new_model() {
    let domain = 70u16;
    // The control node must outlive the supervisor's last model: on a busy
    // machine training takes longer than the simulator's 10 s run, and a
    // control node that stopped 3 s after its last frame (as this test once
    // had it) missed the last model. It is stopped with SIGINT once the
    // supervisor is done and the latched model has had time to load.
    let control = oil_node(domain, &["control", "--ros-args", "-p", "max_idle_s:=0", "-r", "/control/cmd:=/cmd"]).spawn().unwrap();
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=600"]).spawn().unwrap();
    let history = std::env::temp_dir().join(format!("oil-supervisor-{}.mcap", std::process::id()));
    let bag = format!("bag:={}", history.display());
    let supervisor =
        oil_node(domain, &["supervisor", "--ros-args", "-p", "max_env_steps:=40000", "-p", "publish_every:=12000", "-p", &bag])
            .spawn()
            .unwrap();
    let s = finish(supervisor, Duration::from_secs(120), "supervisor");
    let summary = finish(sim, Duration::from_secs(60), "simulator");
    std::thread::sleep(Duration::from_secs(3));
    common::interrupt(&control);
    let c = finish(control, Duration::from_secs(30), "control");
    let published = s["models_published"].as_u64().unwrap();
    assert!(published >= 2 && s["env_steps"].as_u64().unwrap() >= 40_000, "{s}");
    // It waited for the control node's answer to its last model before leaving: without
    // that, a busy control node could drop the last model's fragments after the writer
    // had gone (seen once in CI: models_loaded 2 of 3 published).
    assert_eq!(s["last_model_taken"], true, "{s}");
    assert_eq!(s["advantages"].as_array().unwrap().len() as u64, published, "one OilStatus per model: {s}");
    // Models are latched with depth 1: a model superseded before the control
    // node took it is skipped (only the newest matters); it ends on the last.
    let loaded = c["models_loaded"].as_u64().unwrap();
    assert!(loaded >= 2 && loaded <= published, "the control node swapped in new models while it drove: {c}");
    assert_eq!(c["model_version"].as_u64(), Some(published), "{c}");
    assert_eq!(summary["steps"], 600);
    assert!(summary["progress_m"].as_f64().unwrap() > 1.0, "the learned controller drove: {summary}");
    // The supervisor's bag holds every model and status it published, in order.
    let msgs = oil_bag::BagReader::open(&history).unwrap().read_all().unwrap();
    let versions: Vec<u32> = msgs
        .iter()
        .filter(|m| m.topic == topics::CONTROL_MODEL.name)
        .map(|m| m.decode::<oil_msgs::oil_msgs::ControlModel>().unwrap().version)
        .collect();
    assert_eq!(versions, (1..=published as u32).collect::<Vec<_>>());
    assert_eq!(msgs.iter().filter(|m| m.topic == topics::OIL_STATUS.name).count() as u64, published);
    std::fs::remove_file(&history).ok();
}

#[test]
fn a_teacher_drives_from_the_perception_node_over_dds() {
    use oil_perception::dataset::camera_for;
    use oil_perception::{InputSize, PerceptionTrainConfig, PerceptionTrainer};
    let domain = 77u16;
    let model = std::env::temp_dir().join(format!("oil-graph-perception-{}.onnx", std::process::id()));
    let t = PerceptionTrainer::new(InputSize::SMALL, 10, PerceptionTrainConfig::default()).unwrap();
    std::fs::write(&model, t.to_onnx(VehicleKind::Car, "graph test").unwrap()).unwrap();
    let cam = camera_for(&oil_sim::camera::CameraConfig::car(), InputSize::SMALL);
    let camera_params: Vec<String> = [
        format!("camera.width:={}", cam.width),
        format!("camera.height:={}", cam.height),
        format!("camera.fx:={}", cam.fx),
        format!("camera.fy:={}", cam.fy),
        format!("camera.cx:={}", cam.cx),
        format!("camera.cy:={}", cam.cy),
    ]
    .into();
    let m = format!("model:={}", model.display());
    let perception = oil_node(domain, &["perception", "--ros-args", "-p", &m, "-p", "max_idle_s:=3"]).spawn().unwrap();
    let teacher = oil_node(
        domain,
        &[
            "teacher_pid",
            "--ros-args",
            "-p",
            "teacher_id:=1",
            "-p",
            "max_idle_s:=3",
            "-r",
            "/teacher_1/cmd:=/cmd",
            "-r",
            "/waypoints:=/perception/waypoints",
        ],
    )
    .spawn()
    .unwrap();
    let mut sim_args = vec!["simulator", "--ros-args", "-p", "max_steps:=60", "-p", "camera:=true"];
    for p in &camera_params {
        sim_args.extend(["-p", p.as_str()]);
    }
    let sim = oil_node(domain, &sim_args).spawn().unwrap();
    let summary = finish(sim, Duration::from_secs(120), "simulator");
    let t = finish(teacher, Duration::from_secs(30), "teacher");
    let p = finish(perception, Duration::from_secs(30), "perception");
    assert_eq!(summary["steps"], 60, "{summary}");
    assert!(p["published"].as_u64().unwrap() >= 60, "the perception node answered every frame: {p}");
    assert_eq!(p["dropped"], 0, "{p}");
    assert!(t["commands"].as_u64().unwrap() >= 60, "the teacher drove from predicted waypoints: {t}");
    // A wrong-sized camera is dropped with a reason and the node keeps running.
    let perception = oil_node(domain + 1, &["perception", "--ros-args", "-p", &m, "-p", "max_idle_s:=2"]).spawn().unwrap();
    let sim = oil_node(domain + 1, &["simulator", "--ros-args", "-p", "max_steps:=180", "-p", "camera:=true", "-p", "mode:=realtime"])
        .spawn()
        .unwrap();
    finish(sim, Duration::from_secs(60), "simulator");
    let out = perception.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("320x180 image, expected 160x90"), "{err}");
    std::fs::remove_file(&model).ok();
}

#[test]
fn a_cyclone_camera_drives_our_perception_node_through_a_remap() {
    cyclone_camera_drives_perception(79, (96, 64, "rgb8"), false, "fastest");
}

#[test]
fn a_real_cameras_larger_bgr_frames_are_fitted_to_the_model() {
    // twice the model's size, blue first: what a USB camera driver may publish; on tract's
    // kernels alone (the answers agree with ours within the tolerance below)
    cyclone_camera_drives_perception(86, (192, 128, "bgr8"), true, "tract");
}

/// A Cyclone DDS camera publishes `frames` (width, height, encoding) on its
/// own topic; our perception node (64x96 car model, `fit_frames` and
/// `kernels` as given) is remapped onto it and must answer each with the
/// waypoints the model predicts for that frame here.
fn cyclone_camera_drives_perception(domain: u16, (width, height, encoding): (u32, u32, &str), fit: bool, kernels: &str) {
    use oil_perception::{InputSize, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer};
    let input = InputSize { height: 64, width: 96 };
    let t = PerceptionTrainer::new(input, 10, PerceptionTrainConfig { seed: 3, ..Default::default() }).unwrap();
    let bytes = t.to_onnx(VehicleKind::Car, "cyclone camera").unwrap();
    let model_file = std::env::temp_dir().join(format!("oil-cyclone-camera-{}-{domain}.onnx", std::process::id()));
    std::fs::write(&model_file, &bytes).unwrap();
    let (m, f, k) = (format!("model:={}", model_file.display()), format!("fit_frames:={fit}"), format!("kernels:={kernels}"));
    let args =
        ["perception", "--ros-args", "-p", &m, "-p", "max_idle_s:=6", "-p", &f, "-p", &k, "-r", "/camera/image_raw:=/real_cam/image"];
    let node = oil_node(domain, &args).spawn().unwrap();
    let frames = 5;
    let peer = cyclone_peer(
        "cyclone_camera.py",
        &[domain.to_string(), frames.to_string(), width.to_string(), height.to_string(), encoding.to_string()],
    );
    let seen = finish(peer, Duration::from_secs(90), "cyclone camera");
    let p = finish(node, Duration::from_secs(30), "perception");
    let got = seen["frames"].as_object().unwrap();
    assert!(got.len() >= frames - 1, "waypoints came back for {} of {frames} frames ({p})", got.len());
    let ours = p["on_our_kernels"].as_array().unwrap();
    let expect_ours = kernels == "fastest" && oil_perception::direct_conv::Isa::detect().is_some();
    assert_eq!(!ours.is_empty(), expect_ours, "kernels:={kernels}: {p}");
    let model = PerceptionModel::from_bytes(&bytes).unwrap();
    for (k, poses) in got {
        let k: usize = k.parse().unwrap();
        let data: Vec<u8> = (0..(width * height * 3) as usize).map(|i| ((31 * i + 17 * k) % 251) as u8).collect();
        let frame = oil_msgs::sensor_msgs::Image { width, height, encoding: encoding.into(), step: width * 3, data, ..Default::default() };
        let want = if fit { model.predict_camera_frame(&frame) } else { model.predict_image(&frame) }.unwrap();
        let poses = poses.as_array().unwrap();
        assert_eq!(poses.len(), 5);
        for (w, q) in want.0.iter().zip(poses) {
            let (x, y) = (q[0].as_f64().unwrap(), q[1].as_f64().unwrap());
            assert!(
                (x - w.x as f64).abs() < 1e-4 && (y - w.y as f64).abs() < 1e-4,
                "frame {k}: ({x}, {y}) over DDS, ({}, {}) here",
                w.x,
                w.y
            );
        }
    }
    std::fs::remove_file(&model_file).ok();
}

/// Every OilStatus and ControlModel in a supervisor's bag, in order.
fn supervisor_history(bag: &std::path::Path) -> (Vec<oil_msgs::oil_msgs::OilStatus>, Vec<oil_msgs::oil_msgs::ControlModel>) {
    let msgs = oil_bag::BagReader::open(bag).unwrap().read_all().unwrap();
    let status = msgs.iter().filter(|m| m.topic == topics::OIL_STATUS.name).map(|m| m.decode().unwrap()).collect();
    let models = msgs.iter().filter(|m| m.topic == topics::CONTROL_MODEL.name).map(|m| m.decode().unwrap()).collect();
    (status, models)
}

/// The paper's protocol on the car's first test track for a network the control node drove with.
fn car_score(model: &oil_msgs::oil_msgs::ControlModel) -> oil_sim::protocol::TrackScore {
    let mut policy =
        oil_learn::OnnxPolicy::from_bytes("model", VehicleKind::Car, &model.data, oil_learn::feature_len(VehicleKind::Car)).unwrap();
    let track = &common::tracks(VehicleKind::Car, "test")[0];
    let protocol =
        common::params(VehicleKind::Car).params_for("/evaluator").overlay_on(&oil_sim::protocol::ProtocolConfig::default()).unwrap();
    oil_sim::protocol::evaluate(track, &common::sim_config(VehicleKind::Car), &protocol, &mut policy).score
}

#[test]
fn launching_the_car_graph_trains_oil_over_topics_like_in_process() {
    // The whole graph as processes: simulator (lockstep), five teachers, the
    // control node and the supervisor choosing whose command reaches /cmd.
    let budget = 24_000u64;
    let history = std::env::temp_dir().join(format!("oil-graph-oil-{}.mcap", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_oil"))
        .args(["launch", "--driver", "oil", "--steps", &budget.to_string(), "--domain", "81", "--history", history.to_str().unwrap()])
        .env("ROS_LOCALHOST_ONLY", "1")
        .current_dir(common::root())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let summary_of = |node: &str| -> Value {
        let prefix = format!("[{node}] ");
        let line =
            text.lines().rev().find(|l| l.starts_with(&prefix) && l.contains('{')).unwrap_or_else(|| panic!("no {node} summary: {text}"));
        serde_json::from_str(line.trim_start_matches(&prefix)).unwrap()
    };
    let (sup, sim, control) = (summary_of("supervisor"), summary_of("simulator"), summary_of("control"));
    assert_eq!(sup["rollouts"], "graph");
    let env_steps = sup["env_steps"].as_u64().unwrap();
    assert!(env_steps >= budget, "{sup}");
    // Every environment step was a simulator step over DDS, and the control node drove every model.
    assert_eq!(sup["graph_steps"].as_u64(), Some(env_steps), "{sup}");
    assert_eq!(sim["steps"].as_u64(), Some(env_steps), "{sim}");
    assert_eq!(sim["rejected_commands"], 0);
    let published = sup["models_published"].as_u64().unwrap();
    assert!(published >= 5, "{sup}");
    assert_eq!(control["models_loaded"].as_u64(), Some(published), "{control}");
    assert_eq!(control["models_refused"], 0);

    let (status, models) = supervisor_history(&history);
    assert_eq!(models.iter().map(|m| m.version).collect::<Vec<_>>(), (1..=published as u32).collect::<Vec<_>>());
    let rounds = sup["rounds"].as_u64().unwrap();
    assert_eq!(status.iter().filter(|s| s.phase == "observe").count() as u64, rounds);
    assert_eq!(status.iter().filter(|s| s.phase == "act").count() as u64, rounds);
    assert_eq!(status.iter().filter(|s| s.phase == "rehearse").count() as u64, published - 1, "a new model after every rehearsal");

    // The same algorithm in process, same seed and budget: the same choices and values
    // (the graph's learner runs in tract, the in-process one in plain Rust: equal to ~1e-6,
    // so the values agree closely, not bit for bit).
    let dir = std::env::temp_dir().join(format!("oil-graph-oil-inproc-{}", std::process::id()));
    common::oil_ok(&["train", "--vehicle", "car", "--algo", "oil", "--steps", &budget.to_string(), "--out", dir.to_str().unwrap()]);
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect()).collect();
    // metrics.csv: a row per rehearsal (a finite loss), or one for a round that needed none.
    let graph_rows: Vec<&oil_msgs::oil_msgs::OilStatus> = status
        .iter()
        .enumerate()
        .filter(|(i, s)| s.phase == "rehearse" || (s.phase == "observe" && status.get(i + 1).is_some_and(|n| n.phase == "act")))
        .map(|(_, s)| s)
        .collect();
    assert_eq!(graph_rows.len(), rows.len(), "{csv}");
    for (k, (g, r)) in graph_rows.iter().zip(&rows).take(12).enumerate() {
        assert_eq!(g.env_steps as f64, r[0], "row {k}: env steps");
        assert_eq!(g.selected_teacher as f64, r[7], "row {k}: t*");
        assert!((g.teacher_values[g.selected_teacher as usize] - r[4]).abs() < 1e-3, "row {k}: V(t*) {} vs {}", g.teacher_values[0], r[4]);
        assert!((g.learner_value - r[5]).abs() < 0.02 * r[5].abs().max(1.0), "row {k}: V(learner) {} vs {}", g.learner_value, r[5]);
    }

    // OilStatus shows the learner catching up: in most rounds that rehearsed,
    // the advantage after rehearsing is above the one observed first.
    let (mut rehearsed, mut rose) = (0, 0);
    for round in 1..=rounds as u32 {
        let of: Vec<&oil_msgs::oil_msgs::OilStatus> = status.iter().filter(|s| s.round == round).collect();
        let observed = of.iter().find(|s| s.phase == "observe").unwrap().advantage;
        let best = of.iter().filter(|s| s.phase == "rehearse").map(|s| s.advantage).fold(f64::NEG_INFINITY, f64::max);
        if best.is_finite() {
            rehearsed += 1;
            rose += (best > observed) as u32;
        }
    }
    assert!(rehearsed >= 3 && rose * 3 >= rehearsed * 2, "advantage rose in {rose} of {rehearsed} rehearsed rounds");

    // And the control node's driving, scored by the paper's protocol on a test
    // track, is better with the last network than with the first.
    let (first, last) = (car_score(&models[0]), car_score(&models[models.len() - 1]));
    let (
        oil_sim::protocol::TrackScore::Car { time_s: t0, resets: r0, .. },
        oil_sim::protocol::TrackScore::Car { time_s: t1, resets: r1, .. },
    ) = (&first, &last)
    else {
        panic!("car scores");
    };
    assert!(t1 < t0 && r1 <= r0, "first network {first:?}, last {last:?}");
    std::fs::remove_file(&history).ok();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_cyclone_peer_reads_our_logs_on_rosout() {
    let domain = 82u16;
    let listener = cyclone_peer("cyclone_rosout.py", &[domain.to_string(), "8".to_string()]);
    std::thread::sleep(Duration::from_millis(1500));
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=40"]).spawn().unwrap();
    let summary = finish(sim, Duration::from_secs(30), "simulator");
    assert_eq!(summary["steps"], 40);
    let seen = finish(listener, Duration::from_secs(30), "cyclone rosout");
    let logs = seen["logs"].as_array().unwrap();
    let ours: Vec<&Value> = logs.iter().filter(|l| l["name"] == "simulator").collect();
    let find = |text: &str| ours.iter().find(|l| l["msg"].as_str().unwrap().contains(text)).copied();
    let running = find("simulator running").unwrap_or_else(|| panic!("no start record: {seen}"));
    assert_eq!(running["level"], 20, "INFO: {running}");
    assert!(running["msg"].as_str().unwrap().contains("mode=realtime"), "the fields come along: {running}");
    assert!(running["file"].as_str().unwrap().ends_with("simulator.rs"), "{running}");
    let stopped = find("simulator stopped").unwrap_or_else(|| panic!("no stop record: {seen}"));
    assert!(stopped["msg"].as_str().unwrap().contains("steps=40"), "{stopped}");
    assert!(stopped["stamp"].as_f64().unwrap() >= running["stamp"].as_f64().unwrap());
}

#[test]
fn every_node_reports_its_rates_and_loop_time_on_diagnostics_to_a_cyclone_peer() {
    let domain = 97u16;
    let listener = cyclone_peer("cyclone_diagnostics.py", &[domain.to_string(), "9".to_string()]);
    std::thread::sleep(Duration::from_millis(1500));
    let teacher =
        oil_node(domain, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=3", "-r", "/teacher_1/cmd:=/cmd"])
            .spawn()
            .unwrap();
    // Four seconds at 60 Hz: three full report windows.
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=240"]).spawn().unwrap();
    let summary = finish(sim, Duration::from_secs(30), "simulator");
    finish(teacher, Duration::from_secs(30), "teacher");
    let seen = finish(listener, Duration::from_secs(30), "cyclone diagnostics");
    let of = |name: &str| -> Vec<Value> {
        seen["statuses"].as_array().unwrap().iter().filter(|s| s["name"] == format!("{name}: node")).cloned().collect()
    };
    let rate = |s: &Value, key: &str| -> f64 { s["values"][key].as_str().unwrap_or_else(|| panic!("no {key}: {s}")).parse().unwrap() };
    let (sim, teacher) = (of("simulator"), of("teacher_1"));
    assert!(sim.len() >= 3 && teacher.len() >= 2, "a report a second from each: {seen}");
    // A full window in the middle of the run, when the teacher drove every frame.
    let full = &sim[1];
    assert_eq!((full["level"].as_u64(), full["hardware_id"].as_str()), (Some(0), Some("car")), "{full}");
    // A frame sent again is answered again: its commands come on top of 60 Hz
    // (CI: 76.8 Hz in /cmd in a window that resent 24 frames).
    let resent_in_window = rate(full, "resent_frames") - rate(&sim[0], "resent_frames");
    for key in ["out /odom [Hz]", "out /waypoints [Hz]", "in /cmd [Hz]"] {
        let hz = rate(full, key);
        let most = if key == "in /cmd [Hz]" { 75.0 + resent_in_window } else { 75.0 };
        assert!((40.0..=most).contains(&hz), "{key} = {hz} Hz, 60 expected ({resent_in_window} frames resent): {full}");
    }
    // A frame's tick and its command's arrival each wake the loop.
    assert!(rate(full, "handled [Hz]") >= 40.0, "{full}");
    assert!(rate(full, "loop p99 [ms]") > 0.0 && rate(full, "loop max [ms]") >= rate(full, "loop p99 [ms]"), "{full}");
    assert_eq!(full["values"]["mode"], "realtime");
    let t = &teacher[1];
    for key in ["in /odom [Hz]", "in /waypoints [Hz]", "out /cmd [Hz]"] {
        let hz = rate(t, key);
        assert!((40.0..=75.0).contains(&hz), "teacher {key} = {hz} Hz: {t}");
    }
    // The last report, as the simulator stops, has its totals.
    let last = sim.last().unwrap();
    assert_eq!(last["values"]["steps"].as_str(), Some(summary["steps"].to_string().as_str()), "{last}");
}

/// `cyclone_params.py`: a Cyclone client calls `node`'s parameter services with `mapping`.
fn call_parameters(domain: u16, node: &str, mapping: &str, calls: Value) -> Value {
    let peer = cyclone_peer("cyclone_params.py", &[domain.to_string(), node.to_string(), mapping.to_string(), calls.to_string()]);
    finish(peer, Duration::from_secs(60), "cyclone parameter client")
}

#[test]
fn ros2_param_services_answer_a_cyclone_client_refuse_what_cannot_change_and_retune_a_teacher_at_once() {
    let domain = 98u16;
    let teacher = oil_node(domain, &["teacher_pid", "--ros-args", "-p", "teacher_id:=3", "-p", "max_idle_s:=25"]).spawn().unwrap();
    let calls = serde_json::json!([
        ["list"],
        ["get", "steer_kp", "teacher_id", "vehicle", "nothing"],
        ["describe", "steer_kp", "teacher_id"],
        ["set", "steer_kp", 3.5],
        ["get", "steer_kp"],
        ["set", "teacher_id", 2],
        ["set", "steer_kp", "fast"],
        ["set", "min_speed", -4.0],
        ["set", "nothing", 1.0],
        ["get", "steer_kp", "min_speed"],
    ]);
    let seen = call_parameters(domain, "/teacher_3", "enhanced", calls);
    let r = &seen["results"];
    let names: Vec<&str> = r[0]["names"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    for n in ["steer_kp", "steer_ki", "cruise_speed", "teacher_id", "max_idle_s", "vehicle", "use_sim_time", "name"] {
        assert!(names.contains(&n), "`ros2 param list /teacher_3` lacks {n}: {names:?}");
    }
    let car = common::params(VehicleKind::Car);
    let kp = car.params_for("/teacher_3").get("steer_kp").unwrap().as_f64().unwrap();
    assert_eq!(r[1]["values"][0], serde_json::json!({"type": 3, "value": kp}), "{seen}");
    assert_eq!(r[1]["values"][1], serde_json::json!({"type": 2, "value": 3}));
    assert_eq!(r[1]["values"][2], serde_json::json!({"type": 4, "value": "car"}));
    assert_eq!(r[1]["values"][3]["type"], 0, "an unknown name is NOT_SET");
    let (gain, id) = (&r[2]["descriptors"][0], &r[2]["descriptors"][1]);
    assert!(gain["read_only"] == false && id["read_only"] == true, "{seen}");
    assert!(gain["description"].as_str().unwrap().contains("params/car.yaml"), "where the value came from: {gain}");
    let ok = |k: usize| r[k]["results"][0]["successful"].as_bool().unwrap();
    let reason = |k: usize| r[k]["results"][0]["reason"].as_str().unwrap().to_string();
    assert!(ok(3), "a gain changes at once: {seen}");
    assert_eq!(r[4]["values"][0]["value"], 3.5);
    assert!(!ok(5) && reason(5).contains("restart it with -p teacher_id:="), "{seen}");
    assert!(!ok(6) && reason(6).contains("is a double, not a string"), "{seen}");
    assert!(!ok(7) && reason(7).contains("min_speed"), "the teacher's own check refuses it: {seen}");
    assert!(!ok(8) && reason(8).contains("no parameter `nothing`"), "{seen}");
    assert_eq!(r[9]["values"][0]["value"], 3.5, "a refused set changes nothing");
    let latency: Vec<f64> = seen["latency_ms"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    eprintln!("parameter service round trips (ms; the client polls every 2 ms): {latency:?}");
    // The node kept running through the bad requests, and its log says what changed.
    std::thread::sleep(Duration::from_millis(200));
    common::interrupt(&teacher);
    finish(teacher, Duration::from_secs(30), "teacher");
    // The bag recorder answers too, read only.
    let bag = std::env::temp_dir().join(format!("oil-params-{}.mcap", std::process::id()));
    let recorder = common::oil_on(domain).args(["bag", "record", "-o", bag.to_str().unwrap(), "--duration", "20"]).spawn().unwrap();
    let seen = call_parameters(domain, "/recorder", "enhanced", serde_json::json!([["list"], ["set", "output", "elsewhere.mcap"]]));
    let names = seen["results"][0]["names"].as_array().unwrap();
    assert!(names.iter().any(|n| n == "output") && names.iter().any(|n| n == "topics"), "{seen}");
    assert_eq!(seen["results"][1]["results"][0]["successful"], false, "{seen}");
    common::interrupt(&recorder);
    finish(recorder, Duration::from_secs(30), "recorder");
    std::fs::remove_file(&bag).ok();
}

#[test]
fn parameter_services_speak_rmw_cyclonedds_request_headers_when_rmw_implementation_says_so() {
    let domain = 99u16;
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=900"])
        .env("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")
        .spawn()
        .unwrap();
    let calls = serde_json::json!([
        ["get", "watchdog_s", "mode"],
        ["set", "watchdog_s", 0.2],
        ["set", "watchdog_s", 0.0],
        ["set", "mode", "lockstep"],
        ["get", "watchdog_s"]
    ]);
    let seen = call_parameters(domain, "/simulator", "cyclone", calls);
    let r = &seen["results"];
    assert_eq!(r[0]["values"][0]["value"], 0.08, "{seen}");
    assert_eq!(r[0]["values"][1]["value"], "realtime");
    assert_eq!(r[1]["results"][0]["successful"], true, "the watchdog changes while it runs: {seen}");
    let refused = r[2]["results"][0]["reason"].as_str().unwrap();
    assert!(refused.contains("watchdog_s:=`0`"), "checked as the parameter file is: {refused}");
    assert!(r[3]["results"][0]["reason"].as_str().unwrap().contains("restart it with -p mode:="), "{seen}");
    assert_eq!(r[4]["values"][0]["value"], 0.2);
    common::interrupt(&sim);
    let summary = finish(sim, Duration::from_secs(30), "simulator");
    assert_eq!(summary["mode"], "realtime");
}

#[test]
fn the_simulators_services_pause_step_and_reset_it_refuse_bad_requests_and_its_events_say_what_happened() {
    let domain = 100u16;
    let track = common::tracks(VehicleKind::Car, "test").remove(0);
    let oil_sim::Track::Car(car) = &track else { unreachable!() };
    let at = car.centerline().point_at(200.0);
    let yaw = car.centerline().heading_at(200.0) as f64;
    let pose = serde_json::json!({"at_pose": true, "position": {"x": at.x, "y": at.y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": (yaw / 2.0).sin(), "w": (yaw / 2.0).cos()}});
    let calls = serde_json::json!([
        ["wait", 1.5],
        ["pause", true],
        ["wait", 0.5],
        ["step", 30],
        ["wait", 0.5],
        ["step", 0],
        ["reset", {"track": "nowhere"}],
        ["reset", {"progress_m": 100.0, "lateral_m": 1.0}],
        ["reset", {"progress_m": 100.0, "lateral_m": 50.0}],
        ["reset", pose],
        ["pause", false],
        ["step", 5],
        ["wait", 1.0],
    ]);
    let client = cyclone_peer("cyclone_sim.py", &[domain.to_string(), calls.to_string()]);
    let teacher =
        oil_node(domain, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=20", "-r", "/teacher_1/cmd:=/cmd"])
            .spawn()
            .unwrap();
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime"]).spawn().unwrap();
    let seen = finish(client, Duration::from_secs(90), "cyclone simulator client");
    common::interrupt(&sim);
    let summary = finish(sim, Duration::from_secs(30), "simulator");
    common::interrupt(&teacher);
    finish(teacher, Duration::from_secs(30), "teacher");
    let r = &seen["results"];
    let steps = |k: usize| r[k]["steps"].as_i64().unwrap();
    assert!(steps(0) > 30, "it ran before the pause: {seen}");
    assert!(r[1]["success"] == true && steps(2) - steps(1) <= 1, "paused, it does not step: {seen}");
    assert_eq!((r[3]["success"].as_bool(), r[3]["stepped"].as_u64()), (Some(true), Some(30)), "{seen}");
    assert!((29..=31).contains(&(steps(3) - steps(2))), "30 frames stepped: {seen}");
    assert!(steps(4) - steps(3) <= 1, "and paused again: {seen}");
    assert!(r[5]["success"] == false && r[5]["message"].as_str().unwrap().contains("frames 0"), "{seen}");
    assert!(r[6]["success"] == false && r[6]["message"].as_str().unwrap().contains("no car track `nowhere`"), "{seen}");
    assert!(r[7]["success"] == true && (r[7]["progress_m"].as_f64().unwrap() - 100.0).abs() < 0.5, "{seen}");
    assert!(r[8]["success"] == false && r[8]["message"].as_str().unwrap().contains("off the"), "{seen}");
    assert!(r[9]["success"] == true && (r[9]["progress_m"].as_f64().unwrap() - 200.0).abs() < 1.0, "placed at the pose: {seen}");
    assert!(r[10]["success"] == true && r[11]["success"] == false, "a running simulation is not stepped: {seen}");
    assert!(steps(12) - steps(10) > 20, "it runs again: {seen}");
    let kinds: Vec<&str> = seen["events"].as_array().unwrap().iter().map(|e| e["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds.iter().filter(|k| **k == "reset").count(), 2, "{kinds:?}");
    assert!(kinds.contains(&"paused") && kinds.contains(&"resumed"), "{kinds:?}");
    assert!(summary["steps"].as_u64().unwrap() > 60, "{summary}");
    let ms: Vec<f64> = [1, 6, 7, 10].iter().map(|k| r[*k]["ms"].as_f64().unwrap()).collect();
    eprintln!("service round trips (ms; pause, reset refused, reset, resume; the client polls every 2 ms): {ms:?}");
}

#[test]
fn a_foxglove_websocket_client_subscribes_to_the_live_graph_and_decodes_odometry_and_camera_frames() {
    let domain = 101u16;
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    // An idle limit, so that a bridge left behind by a failed test ends on its own.
    let bridge =
        oil_node(domain, &["foxglove_bridge", "--ros-args", "-p", &format!("port:={port}"), "-p", "max_idle_s:=30"]).spawn().unwrap();
    let py = common::python();
    let client = Command::new(&py)
        .arg(common::root().join("tests/interop/foxglove_client.py"))
        .args([format!("ws://127.0.0.1:{port}"), "20".into(), "40".into(), "/odom".into(), "/camera/image_raw".into()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "camera:=true", "-p", "max_steps:=600"])
        .spawn()
        .unwrap();
    let seen = finish(client, Duration::from_secs(60), "foxglove client");
    common::interrupt(&sim);
    finish(sim, Duration::from_secs(30), "simulator");
    common::interrupt(&bridge);
    let summary = finish(bridge, Duration::from_secs(30), "foxglove bridge");
    assert_eq!(seen["subprotocol"], "foxglove.sdk.v1", "{seen}");
    let channels = seen["channels"].as_array().unwrap();
    let odom = channels.iter().find(|c| c["topic"] == "/odom").unwrap_or_else(|| panic!("/odom not advertised: {seen}"));
    assert_eq!((odom["encoding"].as_str(), odom["schemaEncoding"].as_str()), (Some("cdr"), Some("ros2msg")));
    assert_eq!(odom["schemaName"], "nav_msgs/msg/Odometry");
    assert!(channels.iter().any(|c| c["topic"] == "/track/markers"), "the whole catalogue: {seen}");
    let got = &seen["got"];
    let odoms = got["/odom"].as_array().unwrap();
    assert_eq!(odoms.len(), 20, "{seen}");
    assert!(odoms.iter().all(|o| o["frame_id"] == "odom" && o["child_frame_id"] == "base_link"), "{seen}");
    // In order (a realtime frame is sent again while its command is missing: the same stamp twice).
    assert!(odoms.windows(2).all(|w| w[1]["stamp"].as_f64() >= w[0]["stamp"].as_f64()), "in order: {seen}");
    assert!(odoms.last().unwrap()["stamp"].as_f64() > odoms[0]["stamp"].as_f64(), "live: {seen}");
    let images = got["/camera/image_raw"].as_array().unwrap();
    assert!(!images.is_empty(), "camera frames: {seen}");
    let (w, h) = (images[0]["width"].as_u64().unwrap(), images[0]["height"].as_u64().unwrap());
    assert_eq!((images[0]["encoding"].as_str(), images[0]["frame_id"].as_str()), (Some("rgb8"), Some("camera_optical_frame")));
    assert_eq!(images[0]["bytes"].as_u64(), Some(w * h * 3));
    assert!(summary["forwarded"].as_u64().unwrap() >= 20, "{summary}");
    let refused = common::oil(&["launch", "--foxglove", "--secure", "/nonexistent"]);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not with --secure"), "{}", String::from_utf8_lossy(&refused.stderr));
}

#[test]
fn a_cyclone_car_with_a_camera_drives_our_perception_and_control_nodes() {
    use oil_core::{Observation, Policy};
    use oil_perception::{InputSize, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer};
    let domain = 83u16;
    let input = InputSize { height: 64, width: 96 };
    let t = PerceptionTrainer::new(input, 10, PerceptionTrainConfig { seed: 4, ..Default::default() }).unwrap();
    let bytes = t.to_onnx(VehicleKind::Car, "cyclone car").unwrap();
    let model_file = std::env::temp_dir().join(format!("oil-cyclone-car-{}.onnx", std::process::id()));
    std::fs::write(&model_file, &bytes).unwrap();
    let control_dir = std::env::temp_dir().join(format!("oil-cyclone-car-control-{}", std::process::id()));
    common::oil_ok(&["train", "--vehicle", "car", "--algo", "bc", "--steps", "2000", "--out", control_dir.to_str().unwrap()]);
    // The real car's topics, remapped onto ours.
    let m = format!("model:={}", model_file.display());
    let perception =
        oil_node(domain, &["perception", "--ros-args", "-p", &m, "-p", "max_idle_s:=8", "-r", "/camera/image_raw:=/real_cam/image"])
            .spawn()
            .unwrap();
    let c = format!("model:={}", control_dir.display());
    let control = oil_node(
        domain,
        &[
            "control",
            "--ros-args",
            "-p",
            &c,
            "-p",
            "max_idle_s:=8",
            "-r",
            "/waypoints:=/perception/waypoints",
            "-r",
            "/odom:=/real_vehicle/odom",
        ],
    )
    .spawn()
    .unwrap();
    let frames = 5;
    let peer = cyclone_peer(
        "cyclone_vehicle_camera.py",
        &[domain.to_string(), frames.to_string(), input.width.to_string(), input.height.to_string()],
    );
    let seen = finish(peer, Duration::from_secs(90), "cyclone car");
    let p = finish(perception, Duration::from_secs(30), "perception");
    let ctl = finish(control, Duration::from_secs(30), "control");
    let got = seen["frames"].as_object().unwrap();
    assert!(got.len() >= frames - 1, "commands came back for {} of {frames} frames (perception {p}, control {ctl})", got.len());
    // What the two nodes must have computed from the peer's pixels and odometry.
    let model = PerceptionModel::from_bytes(&bytes).unwrap();
    let onnx = std::fs::read(control_dir.join("model.onnx")).unwrap();
    let mut policy =
        oil_learn::OnnxPolicy::from_bytes("control", VehicleKind::Car, &onnx, oil_learn::feature_len(VehicleKind::Car)).unwrap();
    let dt = common::sim_config(VehicleKind::Car).dt();
    for (k, cmd) in got {
        let k: usize = k.parse().unwrap();
        let rgb: Vec<u8> = (0..input.pixels()).map(|i| ((13 * i + 29 * k) % 241) as u8).collect();
        let waypoints = model.predict_rgb(&rgb, input.width as u32, input.height as u32).unwrap();
        let yaw = 0.05 * k as f64;
        let odom = oil_msgs::nav_msgs::Odometry {
            pose: oil_msgs::geometry_msgs::PoseWithCovariance {
                pose: oil_msgs::geometry_msgs::Pose {
                    position: oil_msgs::geometry_msgs::Point { x: k as f64, y: 0.5 * k as f64, z: 0.0 },
                    orientation: oil_msgs::geometry_msgs::Quaternion { x: 0.0, y: 0.0, z: (yaw / 2.0).sin(), w: (yaw / 2.0).cos() },
                },
                ..Default::default()
            },
            twist: oil_msgs::geometry_msgs::TwistWithCovariance {
                twist: oil_msgs::geometry_msgs::Twist {
                    linear: oil_msgs::geometry_msgs::Vector3 { x: 6.0 + 0.5 * k as f64, y: 0.0, z: 0.0 },
                    angular: oil_msgs::geometry_msgs::Vector3 { x: 0.0, y: 0.0, z: 0.02 * k as f64 },
                },
                ..Default::default()
            },
            ..Default::default()
        };
        let obs = Observation { waypoints, state: oil_ros::convert::vehicle_state(&odom) };
        let want = policy.act(&obs, dt).to_vec();
        let cmd: Vec<f64> = cmd.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert!(
            (cmd[0] - want[0] as f64).abs() < 1e-4 && (cmd[1] - want[1] as f64).abs() < 1e-4,
            "frame {k}: throttle/steering {cmd:?} over DDS, {want:?} here"
        );
    }
    assert_eq!(ctl["safe_commands"], 0, "every frame had a usable observation: {ctl}");
    std::fs::remove_file(&model_file).ok();
    std::fs::remove_dir_all(&control_dir).ok();
}

#[test]
fn the_graph_supervisor_names_the_node_that_does_not_answer() {
    // Teachers 1 and 2 are asked for; only teacher 1 runs.
    let domain = 84u16;
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "max_steps:=0"]).spawn().unwrap();
    let control = oil_node(domain, &["control", "--ros-args", "-p", "max_idle_s:=20"]).spawn().unwrap();
    let teacher = oil_node(domain, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=20"]).spawn().unwrap();
    let history = std::env::temp_dir().join(format!("oil-graph-silent-{}.mcap", std::process::id()));
    let bag = format!("bag:={}", history.display());
    let out = oil_node(
        domain,
        &[
            "supervisor",
            "--ros-args",
            "-p",
            "rollouts:=graph",
            "-p",
            "teachers:=1,2",
            "-p",
            "timeout_s:=4",
            "-p",
            "max_env_steps:=2000",
            "-p",
            &bag,
        ],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the supervisor cannot run without teacher 2");
    assert!(err.contains("nothing from teacher_2 (/teacher_2/cmd) within 4.0 s"), "{err}");
    // Its bag is finished all the same, with the first model in it.
    let info = common::oil_ok(&["bag", "info", history.to_str().unwrap()]);
    assert!(info.contains(topics::CONTROL_MODEL.name) && !info.contains("recover"), "{info}");
    let (_, models) = supervisor_history(&history);
    assert_eq!(models.iter().map(|m| m.version).collect::<Vec<_>>(), vec![1]);
    std::fs::remove_file(&history).ok();
    for c in [&sim, &control, &teacher] {
        common::interrupt(c);
    }
    for (c, what) in [(sim, "simulator"), (control, "control"), (teacher, "teacher")] {
        finish(c, Duration::from_secs(20), what);
    }
}

/// CPU time (user + system) of process `pid` so far, in seconds.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("reading /proc/PID/stat");
    // The fields after the command name, which is in parentheses and may hold spaces.
    let after = &stat[stat.rfind(')').expect("stat has a command name") + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    // SAFETY: sysconf has no memory effects.
    ticks / unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64
}

#[test]
fn a_command_that_does_not_decode_is_dropped_with_its_topic_named_and_the_simulator_drives_on() {
    // Bad input from outside: a Cyclone peer sends, under CarControl's type
    // name, samples that hold only a header. Each is dropped with a warning
    // that names the topic; the simulator steps on with the safe command.
    let domain = 102u16;
    let peer = cyclone_peer("cyclone_malformed.py", &[domain.to_string(), "6".to_string()]);
    std::thread::sleep(Duration::from_millis(1500));
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=180"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = sim.wait_with_output().unwrap();
    let sent = finish(peer, Duration::from_secs(30), "cyclone malformed");
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{stderr}{stdout}");
    let summary: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert!(sent["sent"].as_u64().unwrap() > 100, "{sent}");
    assert_eq!(summary["steps"], 180, "{summary}");
    assert_eq!(summary["answered"], 0, "nothing that does not decode drives: {summary}");
    assert!(
        stderr.contains("sample dropped: could not be read") && stderr.contains("taking from /cmd"),
        "the warning names the topic: {stderr}"
    );
}

#[test]
fn idle_nodes_sleep_in_the_executor_instead_of_polling() {
    // Before the executor each of these used 8% of a core doing nothing (a
    // 50 us sleep loop); now they block until an input arrives. A loose bound,
    // not a benchmark: 3% of a core over 4 s, in a debug build.
    let nodes: Vec<(&str, std::process::Child)> = [
        ("teacher_pid", vec!["teacher_pid", "--ros-args", "-p", "vehicle:=car"]),
        ("control", vec!["control", "--ros-args", "-p", "vehicle:=car"]),
        ("simulator (lockstep, no driver)", vec!["simulator", "--ros-args", "-p", "vehicle:=car"]),
    ]
    .into_iter()
    .map(|(what, args)| (what, oil_node(91, &args).spawn().unwrap()))
    .collect();
    std::thread::sleep(Duration::from_secs(2));
    let before: Vec<f64> = nodes.iter().map(|(_, c)| cpu_seconds(c.id())).collect();
    std::thread::sleep(Duration::from_secs(4));
    let used: Vec<(&str, f64)> = nodes.iter().zip(&before).map(|((what, c), b)| (*what, (cpu_seconds(c.id()) - b) / 4.0)).collect();
    for (what, child) in nodes {
        common::interrupt(&child);
        finish(child, Duration::from_secs(10), what);
    }
    for (what, share) in used {
        assert!(share < 0.03, "{what} idles at {:.1}% of a core", share * 100.0);
    }
}
