//! Interop with real peers: an ONNX file exported by `oil train` passes the
//! ONNX checker and onnxruntime computes the same commands as our tract-onnx
//! runtime and the plain forward pass, within 1e-5, and on the perception CNN
//! within 1e-4; the ROS 2 readers rosbags
//! and mcap-ros2-support decode every one of our messages from its CDR bytes
//! with only our definition texts. The Python peer comes from
//! `OIL_PYTHON` (default `.venv/bin/python`, made by .ci/run); without it the
//! test fails, it is never skipped.

mod common;

use common::python;
use oil_core::VehicleKind;
use oil_learn::{MlpWeights, OnnxPolicy};

#[test]
fn onnxruntime_agrees_with_tract_on_a_trained_model() {
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run .ci/run, or set OIL_PYTHON to a Python with onnxruntime)", py.display());
    for vehicle in VehicleKind::ALL {
        let dir = std::env::temp_dir().join(format!("oil-interop-{}-{vehicle}", std::process::id()));
        let d = dir.to_str().unwrap();
        common::oil_ok(&["train", "--vehicle", vehicle.as_str(), "--algo", "bc", "--steps", "3000", "--out", d]);
        let bytes = std::fs::read(dir.join("model.onnx")).unwrap();
        let st = std::fs::read(dir.join("model.safetensors")).unwrap();
        let (weights, meta): (MlpWeights, _) = oil_learn::store::from_safetensors(&st).unwrap();
        assert!(meta.contains_key("oil"));
        let n = weights.inputs();
        let tract = OnnxPolicy::from_bytes("m", vehicle, &bytes, n).unwrap();
        let inputs: Vec<Vec<f32>> = (0..32).map(|i| (0..n).map(|k| ((i * 7 + k * 3) % 11) as f32 / 5.0 - 1.0).collect()).collect();
        let mut outputs = Vec::new();
        for x in &inputs {
            let t = tract.run(x).unwrap();
            let p = weights.forward(x);
            for (a, b) in t.iter().zip(&p) {
                assert!((a - b).abs() < 1e-5, "tract {t:?} vs plain {p:?}");
            }
            outputs.push(t);
        }
        let cases = dir.join("cases.json");
        std::fs::write(&cases, serde_json::json!({ "inputs": inputs, "outputs": outputs }).to_string()).unwrap();
        if let Err(why) = onnxruntime_check(&py, &dir.join("model.onnx"), &cases, "1e-5") {
            panic!("onnxruntime disagrees for the {vehicle} model: {why}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn onnxruntime_agrees_with_tract_on_the_perception_network() {
    use oil_perception::{InputSize, Kernels, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer};
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run .ci/run, or set OIL_PYTHON)", py.display());
    // 61x260: wide enough that tract's kernels run the first convolution one colour channel at a time
    let wide = InputSize { height: 61, width: 260 };
    for (vehicle, input) in VehicleKind::ALL.into_iter().map(|v| (v, InputSize { height: 64, width: 96 })).chain([(VehicleKind::Uav, wide)])
    {
        let t = PerceptionTrainer::new(
            input,
            oil_perception::architecture::outputs(vehicle),
            PerceptionTrainConfig { seed: 9, ..Default::default() },
        )
        .unwrap();
        let bytes = t.to_onnx(vehicle, "interop").unwrap();
        // with AVX-512 or AVX2 the layers run on our kernels (checked here against onnxruntime),
        // and on a CPU with AVX-512 the AVX2 kernels too, as an AVX2-only CPU runs them;
        // without either, the wide image's first convolution per colour channel on tract's
        use oil_perception::direct_conv::Isa;
        let plans = [Kernels::Fastest].into_iter().chain((Isa::detect() == Some(Isa::Avx512)).then_some(Kernels::Avx2));
        let (h, w) = (input.height, input.width);
        let xs: Vec<Vec<f32>> = (0..3).map(|i| (0..input.pixels()).map(|k| ((k * 31 + i * 17) % 255) as f32 / 255.0).collect()).collect();
        let images: Vec<Vec<Vec<Vec<f32>>>> = xs
            .iter()
            .map(|x| (0..3).map(|c| (0..h).map(|r| x[c * h * w + r * w..c * h * w + (r + 1) * w].to_vec()).collect()).collect())
            .collect();
        let dir = std::env::temp_dir().join(format!("oil-interop-perception-{}-{vehicle}-{input}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("perception.onnx"), &bytes).unwrap();
        for kernels in plans {
            let model = PerceptionModel::from_bytes_with(&bytes, kernels).unwrap();
            match Isa::detect() {
                Some(best) => {
                    assert!(
                        ["conv0", "fc0", "out"].iter().all(|l| model.direct_layers().iter().any(|d| d == l)),
                        "{:?}",
                        model.direct_layers()
                    );
                    assert_eq!(model.isa(), Some(if kernels == Kernels::Avx2 { Isa::Avx2 } else { best }));
                }
                None => assert_eq!(model.first_conv_per_channel(), input == wide),
            }
            let outputs: Vec<Vec<f32>> = xs.iter().map(|x| model.run(x).unwrap()).collect();
            let cases = dir.join(format!("cases-{kernels:?}.json"));
            std::fs::write(&cases, serde_json::json!({ "inputs": images, "outputs": outputs }).to_string()).unwrap();
            if let Err(why) = onnxruntime_check(&py, &dir.join("perception.onnx"), &cases, "1e-4") {
                panic!("onnxruntime disagrees with tract ({kernels:?}) on the {vehicle} perception model at {input}: {why}");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}

/// Runs `onnx_check.py` (the ONNX checker, then onnxruntime on each case of
/// `cases` against the outputs recorded there, within `tolerance`); what it
/// printed if it failed.
fn onnxruntime_check(py: &std::path::Path, model: &std::path::Path, cases: &std::path::Path, tolerance: &str) -> Result<(), String> {
    let out = std::process::Command::new(py)
        .arg(common::root().join("tests/interop/onnx_check.py"))
        .arg(model)
        .arg(cases)
        .arg(tolerance)
        .output()
        .map_err(|e| format!("{}: {e}", py.display()))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
    }
}

fn write_case<M: oil_msgs::Message>(dir: &std::path::Path, stem: &str, m: &M, index: &mut Vec<serde_json::Value>) {
    std::fs::write(dir.join(format!("{stem}.cdr")), oil_msgs::encode(m).unwrap()).unwrap();
    std::fs::write(dir.join(format!("{stem}.msg")), M::SCHEMA.full_text()).unwrap();
    std::fs::write(dir.join(format!("{stem}.json")), serde_json::to_string(m).unwrap()).unwrap();
    index.push(serde_json::json!({ "type": M::SCHEMA.name, "stem": stem }));
}

#[test]
fn ros2_readers_decode_every_message_with_our_definitions() {
    use oil_msgs::builtin_interfaces::Time;
    use oil_msgs::covariance::Covariance;
    use oil_msgs::geometry_msgs::*;
    use oil_msgs::nav_msgs::{Odometry, Path};
    use oil_msgs::oil_msgs::{
        CarControl, ControlModel, ModelStatus, OilStatus, RolloutRequest, RolloutResult, RolloutWorker, SimControl, SimControlResult,
        SimStep, TrackInfo, UavControl,
    };
    use oil_msgs::rosgraph_msgs::Clock;
    use oil_msgs::sensor_msgs::{CameraInfo, Image};
    use oil_msgs::std_msgs::{ColorRGBA, Header};
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run tests/setup.sh)", py.display());
    let dir = std::env::temp_dir().join(format!("oil-msgs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let h = Header::new(Time { sec: 17, nanosec: 250_000_000 }, "base_link");
    let pose = Pose { position: Point { x: 4.5, y: -1.25, z: 0.0 }, orientation: Quaternion::from_euler(0.0, 0.1, -0.7) };
    let mut index = Vec::new();
    write_case(&dir, "clock", &Clock { clock: Time { sec: 3, nanosec: 5 } }, &mut index);
    let pixels: Vec<u8> = (0..320 * 180 * 3).map(|i| (i * 7 % 251) as u8).collect();
    write_case(&dir, "image", &Image::rgb8(h.clone(), 320, 180, pixels), &mut index);
    write_case(&dir, "camera_info", &CameraInfo::pinhole(h.clone(), 320, 180, 180.5), &mut index);
    write_case(
        &dir,
        "odometry",
        &Odometry {
            header: Header::new(h.stamp, "odom"),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance { pose, covariance: Covariance::diagonal([0.01, 0.02, 0.03, 0.04, 0.05, 0.06]) },
            twist: TwistWithCovariance {
                twist: Twist { linear: Vector3 { x: 12.5, y: -0.3, z: 0.0 }, angular: Vector3 { x: 0.0, y: 0.0, z: 0.25 } },
                covariance: Covariance::default(),
            },
        },
        &mut index,
    );
    let poses =
        (0..5).map(|i| PoseStamped { header: h.clone(), pose: Pose { position: Point { x: 5.0 * i as f64, y: 0.5, z: 0.0 }, ..pose } });
    write_case(&dir, "path", &Path { header: h.clone(), poses: poses.collect() }, &mut index);
    write_case(&dir, "car_control", &CarControl { header: h.clone(), throttle: 0.75, steering: -0.125 }, &mut index);
    write_case(
        &dir,
        "uav_control",
        &UavControl { header: h.clone(), throttle: 0.5, aileron: 0.25, elevator: -0.5, rudder: 1.0 },
        &mut index,
    );
    write_case(
        &dir,
        "track_info",
        &TrackInfo { header: h.clone(), name: "test_1".into(), vehicle: "car".into(), lap_length_m: 812.5, width_m: 9.0, gates: 0 },
        &mut index,
    );
    write_case(
        &dir,
        "control_model",
        &ControlModel {
            header: h.clone(),
            format: "onnx".into(),
            version: 3,
            vehicle: "car".into(),
            feature_version: 1,
            data: vec![8, 0, 18, 3],
        },
        &mut index,
    );
    write_case(
        &dir,
        "sim_control",
        &SimControl { header: h.clone(), request_id: 7, op: "reset".into(), snapshot_id: 1, track: "car_train_3".into(), progress_m: 42.5 },
        &mut index,
    );
    write_case(
        &dir,
        "sim_control_result",
        &SimControlResult {
            header: h.clone(),
            request_id: 7,
            op: "restore".into(),
            snapshot_id: 1,
            ok: false,
            message: "no snapshot 1".into(),
            track: "car_train_3".into(),
            progress_m: 101.25,
            lap_length_m: 950.5,
        },
        &mut index,
    );
    write_case(
        &dir,
        "sim_step",
        &SimStep {
            header: h.clone(),
            progress_m: 0.25,
            error_m: 0.5,
            forward_speed: 14.75,
            terminal: true,
            reason: "OffRoad".into(),
            rejected: false,
        },
        &mut index,
    );
    write_case(&dir, "model_status", &ModelStatus { header: h.clone(), version: 9, active: true, message: String::new() }, &mut index);
    // The rollout workers' messages, as a ROS 2 tool on the same LAN would read them.
    write_case(
        &dir,
        "rollout_request",
        &RolloutRequest {
            header: h.clone(),
            worker: "/rollout_worker_2@lab-7:4711".into(),
            job_id: 1 << 40,
            track: "car_train_3".into(),
            snapshot: (0..=255).collect(),
            teacher: 0,
            model_version: 17,
            steps: 300,
            label_with: vec![1, 3, 5],
        },
        &mut index,
    );
    write_case(
        &dir,
        "rollout_result",
        &RolloutResult {
            header: h.clone(),
            worker: "/rollout_worker_2@lab-7:4711".into(),
            job_id: 1 << 40,
            ok: true,
            message: String::new(),
            steps: 2,
            progress_m: 0.75,
            error_sum_m: 0.125,
            forward_speed_sum: 24.5,
            terminal: false,
            states: (0..52).map(|k| k as f32 * 0.5).collect(),
            labels: vec![0.25, -0.5, 1.0, 0.0],
        },
        &mut index,
    );
    write_case(
        &dir,
        "rollout_worker",
        &RolloutWorker {
            header: h.clone(),
            worker: "/rollout_worker_2@lab-7:4711".into(),
            vehicle: "car".into(),
            config_digest: 0x8000_0000_0000_0001,
            model_version: 17,
            queued: 2,
            done: 1234,
        },
        &mut index,
    );
    write_case(
        &dir,
        "oil_status",
        &OilStatus {
            header: h.clone(),
            round: 12,
            phase: "rehearse".into(),
            teacher_names: (1..=5).map(|k| format!("teacher{k}")).collect(),
            teacher_values: vec![10.5, -15000.0, 11.25, 9.0, 8.5],
            selected_teacher: 2,
            learner_value: 7.5,
            advantage: -3.75,
            env_steps: 5_000_000_000,
        },
        &mut index,
    );
    write_case(
        &dir,
        "tf",
        &oil_msgs::tf2_msgs::TFMessage {
            transforms: vec![TransformStamped {
                header: Header::new(h.stamp, "odom"),
                child_frame_id: "base_link".into(),
                transform: Transform { translation: Vector3 { x: 1.5, y: -2.0, z: 0.25 }, rotation: pose.orientation },
            }],
        },
        &mut index,
    );
    // Markers as the simulator draws a track (every marker type we use), and a texture and mesh filled in.
    let track = oil_nodes::tracks::committed_tracks(oil_core::VehicleKind::Uav).unwrap().remove(0);
    let mut markers = oil_nodes::markers::track_markers(&track, h.stamp);
    markers.markers.truncate(12);
    let m = &mut markers.markers[1];
    m.colors = vec![ColorRGBA { r: 0.25, g: 0.5, b: 0.75, a: 1.0 }];
    m.texture.format = "png".into();
    m.texture.data = vec![137, 80, 78, 71];
    m.uv_coordinates = vec![oil_msgs::visualization_msgs::UVCoordinate { u: 0.5, v: 0.25 }];
    m.mesh_file = oil_msgs::visualization_msgs::MeshFile { filename: "gate.stl".into(), data: vec![1, 2, 3] };
    m.lifetime = oil_msgs::builtin_interfaces::Duration { sec: 2, nanosec: 500 };
    m.frame_locked = true;
    write_case(&dir, "markers", &markers, &mut index);
    write_case(
        &dir,
        "diagnostics",
        &oil_msgs::diagnostic_msgs::DiagnosticArray {
            header: h.clone(),
            status: vec![oil_msgs::diagnostic_msgs::DiagnosticStatus {
                level: oil_msgs::diagnostic_msgs::level::WARN,
                name: "simulator: health".into(),
                message: "2 safe commands".into(),
                hardware_id: "car".into(),
                values: vec![oil_msgs::diagnostic_msgs::KeyValue { key: "loop_time_p99_ms".into(), value: "0.42".into() }],
            }],
        },
        &mut index,
    );
    std::fs::write(dir.join("index.json"), serde_json::to_string(&index).unwrap()).unwrap();
    let out = std::process::Command::new(&py).arg(common::root().join("tests/interop/check_msgs.py")).arg(&dir).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "a ROS 2 reader disagrees with our encoding: {text}");
    assert_eq!(text.matches("ok ").count(), index.len(), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}
