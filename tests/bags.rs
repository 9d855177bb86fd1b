//! ROS 2 MCAP bags end to end: bags we write are read by the Python `mcap` +
//! `mcap-ros2-support` and `rosbags` readers with the same field values; a
//! recorder on the live graph finishes its file on SIGINT, and one killed
//! with SIGKILL leaves a file that `oil bag recover` rescues; play -> record
//! keeps every message in order with its timing; `oil bag eval` scores the
//! recorded drive; bad files are clear errors. DDS on loopback, each test in
//! its own domain (71-78). The Python peer comes from `OIL_PYTHON` (default
//! `.venv/bin/python`, made by tests/setup.sh); without it the tests fail.

mod common;

use common::{finish, interrupt, oil_node, oil_on, python};
use oil_bag::{BagInfo, BagOptions, BagReader, BagWriter, Compression, QosDescription};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion};
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{CarControl, ControlModel, OilStatus, TrackInfo, UavControl};
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::std_msgs::Header;
use oil_msgs::{topics, Message};
use serde_json::Value;
use std::path::Path as FsPath;
use std::time::Duration;

/// A fresh scratch folder, removed again when dropped.
fn temp(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("oil-bags-{name}-")).tempdir().expect("scratch folder")
}

/// Runs check_bag.py on `bag` (with the expected values if given); returns the message count it read.
fn python_reads(bag: &FsPath, expected: Option<&FsPath>) -> usize {
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run tests/setup.sh, or set OIL_PYTHON)", py.display());
    let mut c = std::process::Command::new(&py);
    c.arg(common::root().join("tests/interop/check_bag.py")).arg(bag);
    if let Some(e) = expected {
        c.arg(e);
    }
    let out = c.output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "a Python bag reader disagrees with {}: {text}", bag.display());
    text.trim().strip_prefix("ok ").and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{text}"))
}

struct Expected(Vec<Value>);

impl Expected {
    fn write<M: Message>(&mut self, w: &mut BagWriter<std::io::BufWriter<std::fs::File>>, ch: u16, topic: &str, m: &M, log: u64) {
        w.write(ch, m, log, log - 1).unwrap();
        self.0.push(
            serde_json::json!({ "topic": topic, "type": M::SCHEMA.name, "log_time": log, "value": serde_json::to_value(m).unwrap() }),
        );
    }
}

#[test]
fn python_readers_decode_every_message_of_our_bags_with_the_values_we_wrote() {
    let d = temp("python");
    let reliable = QosDescription { reliable: true, transient_local: false, depth: 10 };
    let latched = QosDescription { reliable: true, transient_local: true, depth: 1 };
    let sensor = QosDescription { reliable: false, transient_local: false, depth: 5 };
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let bag = d.path().join(format!("all_{}.mcap", compression.mcap_name()));
        let mut w = BagWriter::create(&bag, &BagOptions { compression, ..BagOptions::default() }).unwrap();
        let mut e = Expected(Vec::new());
        let h = |i: u64, frame: &str| Header { stamp: Time::from_nanos(i as i64 * 50_000_000 + 7), frame_id: frame.into() };
        let ch_track = w.add_topic::<TrackInfo>(topics::TRACK.name, &latched).unwrap();
        let ch_odom = w.add_topic::<Odometry>(topics::ODOM.name, &reliable).unwrap();
        let ch_path = w.add_topic::<Path>(topics::WAYPOINTS.name, &reliable).unwrap();
        let ch_clock = w.add_topic::<Clock>(topics::CLOCK.name, &QosDescription { depth: 1, ..sensor }).unwrap();
        let ch_image = w.add_topic::<Image>(topics::CAMERA_IMAGE.name, &sensor).unwrap();
        let ch_info = w.add_topic::<CameraInfo>(topics::CAMERA_INFO.name, &sensor).unwrap();
        let ch_car = w.add_topic::<CarControl>(topics::CMD.name, &reliable).unwrap();
        let ch_uav = w.add_topic::<UavControl>("/uav/cmd", &reliable).unwrap();
        let ch_model = w.add_topic::<ControlModel>(topics::CONTROL_MODEL.name, &latched).unwrap();
        let ch_status = w.add_topic::<OilStatus>(topics::OIL_STATUS.name, &reliable).unwrap();
        let mut log = 1_700_000_000_000_000_000u64;
        let mut next = || {
            log += 1_000_003;
            log
        };
        let track = TrackInfo {
            header: h(0, "map"),
            name: "car_test_1".into(),
            vehicle: "car".into(),
            lap_length_m: 812.25,
            width_m: 9.0,
            gates: 0,
        };
        e.write(&mut w, ch_track, topics::TRACK.name, &track, next());
        for i in 0..6u64 {
            let mut odom = Odometry { header: h(i, "odom"), child_frame_id: "base_link".into(), ..Odometry::default() };
            odom.pose.pose.position = Point { x: i as f64 * 0.5, y: -1.25, z: 0.0 };
            odom.pose.pose.orientation = Quaternion { x: 0.0, y: 0.0, z: 0.38268343236, w: 0.92387953251 };
            odom.twist.twist.linear.x = 10.0 + i as f64;
            e.write(&mut w, ch_odom, topics::ODOM.name, &odom, next());
            let poses = (0..5)
                .map(|k| PoseStamped {
                    header: h(i, "base_link"),
                    pose: Pose { position: Point { x: 5.0 * k as f64, y: 0.1 * k as f64, z: 0.0 }, ..Pose::default() },
                })
                .collect();
            e.write(&mut w, ch_path, topics::WAYPOINTS.name, &Path { header: h(i, "base_link"), poses }, next());
            e.write(&mut w, ch_clock, topics::CLOCK.name, &Clock { clock: h(i, "").stamp }, next());
            let pixels = (0..8 * 4 * 3).map(|k| (k as u64 * 7 + i) as u8).collect();
            e.write(&mut w, ch_image, topics::CAMERA_IMAGE.name, &Image::rgb8(h(i, "camera"), 8, 4, pixels), next());
            e.write(&mut w, ch_info, topics::CAMERA_INFO.name, &CameraInfo::pinhole(h(i, "camera"), 8, 4, 1.5), next());
            e.write(
                &mut w,
                ch_car,
                topics::CMD.name,
                &CarControl { header: h(i, "base_link"), throttle: 0.5, steering: -0.25 * i as f32 },
                next(),
            );
            let uav = UavControl { header: h(i, "base_link"), throttle: 0.5, aileron: 0.125, elevator: -0.5, rudder: i as f32 * 0.1 };
            e.write(&mut w, ch_uav, "/uav/cmd", &uav, next());
        }
        let model = ControlModel {
            header: h(6, ""),
            format: "onnx".into(),
            version: 2,
            vehicle: "car".into(),
            feature_version: 1,
            data: vec![8, 7, 18, 3, 0, 255],
        };
        e.write(&mut w, ch_model, topics::CONTROL_MODEL.name, &model, next());
        let status = OilStatus {
            header: h(6, ""),
            round: 3,
            phase: "act".into(),
            teacher_names: (1..=5).map(|k| format!("teacher{k}")).collect(),
            teacher_values: vec![1.5, -2.0, 3.25, 0.0, 4.0],
            selected_teacher: 4,
            learner_value: 2.5,
            advantage: -1.5,
            env_steps: 123_456,
        };
        e.write(&mut w, ch_status, topics::OIL_STATUS.name, &status, next());
        let n = w.finish().unwrap();
        let expected = d.path().join(format!("expected_{}.json", compression.mcap_name()));
        std::fs::write(&expected, serde_json::to_string(&e.0).unwrap()).unwrap();
        assert_eq!(python_reads(&bag, Some(&expected)), n as usize);
    }
}

/// The graph (lockstep simulator + teacher 1) on `domain` for `steps` steps, recorded into `bag`.
fn record_a_drive(domain: u16, steps: u64, bag: &FsPath, extra: &[&str]) -> (Value, Value) {
    let b = bag.to_str().unwrap();
    let mut args = vec!["bag", "record", "-o", b, "--flush-every", "0.2"];
    args.extend(extra);
    let recorder = oil_on(domain).args(&args).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    // The simulator first: in lockstep it holds its first frame (sent again
    // every watchdog period) until a command comes, and the recorder, which
    // subscribes to a topic once discovery shows it, has a second to do so
    // before the drive starts (started together, it once missed two frames).
    let max = format!("max_steps:={steps}");
    let sim = oil_node(domain, &["simulator", "--ros-args", "-p", &max, "-p", "track:=car_test_1"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1000));
    let teacher =
        oil_node(domain, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=3", "-r", "/teacher_1/cmd:=/cmd"])
            .spawn()
            .unwrap();
    let summary = finish(sim, Duration::from_secs(120), "simulator");
    finish(teacher, Duration::from_secs(30), "teacher");
    std::thread::sleep(Duration::from_millis(500));
    interrupt(&recorder);
    let rec = finish(recorder, Duration::from_secs(20), "recorder");
    (summary, rec)
}

#[test]
fn a_recorded_drive_is_a_complete_bag_that_python_reads_and_eval_scores() {
    let d = temp("drive");
    let bag = d.path().join("drive.mcap");
    let steps = 400;
    let (summary, rec) = record_a_drive(71, steps, &bag, &[]);
    assert_eq!(summary["steps"], steps);
    let info = BagInfo::read(&bag).expect("SIGINT must leave a finished, indexed bag");
    assert_eq!(info.messages, rec["messages"].as_u64().unwrap());
    let count = |t: &str| info.topics.iter().find(|x| x.topic == t).map(|x| x.count).unwrap_or(0);
    assert_eq!(count(topics::TRACK.name), 1);
    // The first frame may go out before discovery completes and is then sent again.
    assert!(
        count(topics::ODOM.name) >= steps - 1 && count(topics::ODOM.name) <= steps + 5,
        "{} odometry messages",
        count(topics::ODOM.name)
    );
    assert!(count(topics::CMD.name) >= steps - 1, "{} commands", count(topics::CMD.name));
    // In order: odometry stamps never go back.
    let msgs = BagReader::open(&bag).unwrap().read_all().unwrap();
    let stamps: Vec<f64> =
        msgs.iter().filter(|m| m.topic == topics::ODOM.name).map(|m| m.decode::<Odometry>().unwrap().header.stamp.as_secs_f64()).collect();
    assert!(stamps.windows(2).all(|w| w[1] >= w[0]));
    assert!(msgs.windows(2).all(|w| w[1].log_time >= w[0].log_time), "log times never go back");
    assert_eq!(python_reads(&bag, None), info.messages as usize);

    let out = common::oil_ok(&["bag", "eval", bag.to_str().unwrap(), "--plot", d.path().join("drive.png").to_str().unwrap()]);
    let v: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(v["score"]["name"], "car_test_1");
    assert_eq!(v["completed"], false, "400 steps are not a lap");
    let err = v["score"]["error_m"].as_f64().unwrap();
    let sim_err = summary["mean_error_m"].as_f64().unwrap();
    assert!((err - sim_err).abs() < 0.05 + 0.2 * sim_err, "bag eval error {err} m, simulator {sim_err} m");
    assert!(std::fs::metadata(d.path().join("drive.png")).unwrap().len() > 1000);
    let text = common::oil_ok(&["bag", "info", bag.to_str().unwrap()]);
    assert!(text.contains("Topic: /odom | Type: nav_msgs/msg/Odometry"), "{text}");
}

#[test]
fn a_recorder_killed_mid_run_leaves_a_bag_that_recover_rescues() {
    let d = temp("kill");
    let bag = d.path().join("killed.mcap");
    let recorder = oil_on(72).args(["bag", "record", "-o", bag.to_str().unwrap(), "--flush-every", "0.1"]).spawn().unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let teacher = oil_node(72, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=3", "-r", "/teacher_1/cmd:=/cmd"])
        .spawn()
        .unwrap();
    let sim = oil_node(72, &["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=120", "-p", "track:=car_test_1"])
        .spawn()
        .unwrap();
    // Kill it while the simulator still runs (120 steps at 20 Hz = 6 s).
    std::thread::sleep(Duration::from_secs(4));
    let mut recorder = recorder;
    recorder.kill().unwrap();
    recorder.wait().unwrap();
    finish(sim, Duration::from_secs(60), "simulator");
    finish(teacher, Duration::from_secs(30), "teacher");

    let info = common::oil(&["bag", "info", bag.to_str().unwrap()]);
    assert!(!info.status.success());
    let err = String::from_utf8_lossy(&info.stderr);
    assert!(err.contains("oil bag recover"), "info on a killed bag must point to recover: {err}");
    let fixed = d.path().join("fixed.mcap");
    let out = common::oil_ok(&["bag", "recover", bag.to_str().unwrap(), fixed.to_str().unwrap()]);
    let v: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let n = v["messages"].as_u64().unwrap();
    assert!(n > 100, "only {n} messages recovered from ~3 s of driving: {out}");
    assert_eq!(BagInfo::read(&fixed).unwrap().messages, n);
    assert_eq!(python_reads(&fixed, None), n as usize);
    // Every recovered odometry message is a whole one, in order.
    let stamps: Vec<f64> = BagReader::open(&fixed)
        .unwrap()
        .read_all()
        .unwrap()
        .iter()
        .filter(|m| m.topic == topics::ODOM.name)
        .map(|m| m.decode::<Odometry>().unwrap().header.stamp.as_secs_f64())
        .collect();
    // In order; a realtime frame whose command is missing is sent again with its own stamp, so a stamp may repeat.
    assert!(stamps.len() > 20 && stamps.windows(2).all(|w| w[1] >= w[0]), "{stamps:?}");
    assert!(stamps.windows(3).filter(|w| w[2] > w[0]).count() > 20, "time goes on: {stamps:?}");
}

#[test]
fn play_then_record_keeps_every_message_in_order_with_its_timing() {
    let d = temp("play");
    let source = common::root().join("bags/car_teacher1.mcap");
    let topics = [topics::TRACK.name, topics::ODOM.name, topics::WAYPOINTS.name, topics::CMD.name];
    let copy = d.path().join("copy.mcap");
    let mut rec_args = vec!["bag".to_string(), "record".into(), "-o".into(), copy.display().to_string()];
    for t in topics {
        rec_args.extend(["-t".into(), t.into()]);
    }
    let recorder = oil_on(73).args(&rec_args).spawn().unwrap();
    let mut play_args =
        vec!["bag".to_string(), "play".into(), source.display().to_string(), "--rate".into(), "2".into(), "--delay".into(), "2".into()];
    for t in topics {
        play_args.extend(["-t".into(), t.into()]);
    }
    let player = oil_on(73).args(&play_args).spawn().unwrap();
    let played = finish(player, Duration::from_secs(120), "player");
    std::thread::sleep(Duration::from_millis(500));
    interrupt(&recorder);
    finish(recorder, Duration::from_secs(20), "recorder");

    let original: Vec<_> =
        BagReader::open(&source).unwrap().read_all().unwrap().into_iter().filter(|m| topics.contains(&m.topic.as_str())).collect();
    let copied = BagReader::open(&copy).unwrap().read_all().unwrap();
    assert_eq!(played["published"].as_u64().unwrap(), original.len() as u64);
    for t in topics {
        let a: Vec<&Vec<u8>> = original.iter().filter(|m| m.topic == t).map(|m| &m.data).collect();
        let b: Vec<&Vec<u8>> = copied.iter().filter(|m| m.topic == t).map(|m| &m.data).collect();
        if a.len() != b.len() {
            // Where the recording lost messages: at its start, its end or in between.
            let mut missing: Vec<(usize, usize)> = Vec::new();
            for i in (0..a.len()).filter(|i| !b.contains(&a[*i])) {
                match missing.last_mut() {
                    Some(run) if run.1 + 1 == i => run.1 = i,
                    _ => missing.push((i, i)),
                }
            }
            panic!("{t}: {} played, {} recorded; missing (first, last) runs {missing:?}", a.len(), b.len());
        }
        assert!(a == b, "{t}: the payloads differ or changed order");
    }
    // Timing: the copy spans the original's duration at rate 2.
    let span = |v: &[oil_bag::BagMessage]| (v.last().unwrap().log_time - v[0].log_time) as f64 * 1e-9;
    let (want, got) = (span(&original) / 2.0, span(&copied));
    assert!((got - want).abs() < 0.25 * want + 0.3, "recorded span {got:.2} s, expected {want:.2} s");
}

/// The names of `pid`'s threads and whether each blocks SIGINT and SIGTERM (from /proc).
fn threads_blocking_stop_signals(pid: u32) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    for task in std::fs::read_dir(format!("/proc/{pid}/task")).unwrap() {
        let dir = task.unwrap().path();
        let (Ok(name), Ok(status)) = (std::fs::read_to_string(dir.join("comm")), std::fs::read_to_string(dir.join("status"))) else {
            continue; // a thread that ended meanwhile
        };
        let blocked = status.lines().find_map(|l| l.strip_prefix("SigBlk:")).map(|m| u64::from_str_radix(m.trim(), 16).unwrap()).unwrap();
        let stop = (1u64 << (libc::SIGINT - 1)) | (1u64 << (libc::SIGTERM - 1));
        out.push((name.trim().to_string(), blocked & stop == stop));
    }
    out
}

#[test]
fn a_stop_signal_is_taken_by_the_signal_thread_never_by_a_dds_thread() {
    // Regression: rustdds 0.15's event loops end on any poll error, EINTR
    // included, and SIGINT ran its handler on whichever thread the kernel
    // chose: on a DDS thread, that participant heard nothing more (CI: a
    // launch's recording missed commands at its end, 298 of 300 /cmd).
    // Every thread of a running node blocks the stop signals; one takes them.
    let d = temp("signals");
    let copy = d.path().join("signals.mcap");
    let ready = d.path().join("ready");
    let mut recorder = oil_on(78)
        .args(["bag", "record", "-o", copy.to_str().unwrap(), "-t", topics::ODOM.name, "--ready-file", ready.to_str().unwrap()])
        .spawn()
        .unwrap();
    let since = std::time::Instant::now();
    while !ready.exists() && since.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    if !ready.exists() {
        recorder.kill().ok();
        panic!("the recorder never listened");
    }
    let threads = threads_blocking_stop_signals(recorder.id());
    // Taken all the same: the recorder stops and finishes its bag (stopped
    // before the checks, so that a failing one leaves no recorder running).
    interrupt(&recorder);
    let done = finish(recorder, Duration::from_secs(20), "recorder");
    assert!(
        threads.iter().filter(|(n, _)| n == "signals").count() == 1 && threads.iter().any(|(n, _)| n.starts_with("RustDDS")),
        "DDS threads and one signal thread: {threads:?}"
    );
    // The signal thread shows them unblocked while it waits in sigwait (the kernel lets them through to it there).
    assert!(
        threads.iter().filter(|(n, _)| n != "signals").all(|(_, blocked)| *blocked),
        "a thread that would run a handler for SIGINT or SIGTERM: {threads:?}"
    );
    assert_eq!(done["files"][0].as_str().unwrap(), copy.to_str().unwrap());
    assert!(BagInfo::read(&copy).is_ok());
}

#[test]
fn play_loops_and_publishes_the_bags_time_on_clock() {
    let d = temp("loop");
    let source = common::root().join("bags/car_camera.mcap");
    let info = BagInfo::read(&source).unwrap();
    let copy = d.path().join("loop.mcap");
    let recorder = oil_on(75)
        .args(["bag", "record", "-o", copy.to_str().unwrap(), "-t", topics::ODOM.name, "-t", topics::CLOCK.name])
        .spawn()
        .unwrap();
    let src = source.to_str().unwrap();
    let player = oil_on(75)
        .args(["bag", "play", src, "--loop", "--clock", "--rate", "4", "-t", topics::ODOM.name, "--delay", "1.5"])
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(5));
    interrupt(&player);
    let played = finish(player, Duration::from_secs(20), "player");
    std::thread::sleep(Duration::from_millis(300));
    interrupt(&recorder);
    finish(recorder, Duration::from_secs(20), "recorder");
    let odom_in_bag = info.topics.iter().find(|t| t.topic == topics::ODOM.name).unwrap().count;
    let msgs = BagReader::open(&copy).unwrap().read_all().unwrap();
    let odom = msgs.iter().filter(|m| m.topic == topics::ODOM.name).count() as u64;
    assert!(played["published"].as_u64().unwrap() > 2 * odom_in_bag, "--loop plays the bag again: {played}");
    assert!(odom > 2 * odom_in_bag, "{odom} odometry messages recorded from a bag of {odom_in_bag}");
    let clocks: Vec<i64> =
        msgs.iter().filter(|m| m.topic == topics::CLOCK.name).map(|m| m.decode::<Clock>().unwrap().clock.as_nanos()).collect();
    assert!(clocks.len() > 10, "{} /clock messages", clocks.len());
    assert!(
        clocks.iter().all(|c| *c as u64 >= info.start_ns && *c as u64 <= info.end_ns),
        "/clock carries the bag's own time ({}..{} ns)",
        info.start_ns,
        info.end_ns
    );
}

#[test]
fn the_recorder_says_when_it_listens_so_launch_starts_the_graph_after_it() {
    // Regression: `oil launch --record` gave the recorder a fixed 1.5 s head
    // start; a cold start on a busy machine took longer and the bag missed the
    // graph's first frames. The recorder now reports when it listens.
    let d = temp("ready");
    let ready = d.path().join("ready");
    let bag = d.path().join("r.mcap");
    let args = ["bag", "record", "-o", bag.to_str().unwrap(), "--duration", "0.2", "--ready-file", ready.to_str().unwrap()];
    let out = oil_on(76).args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(&ready).unwrap(), "recording\n");
}

#[test]
fn launch_records_the_whole_graph_from_its_first_frame() {
    let d = temp("launch");
    let bag = d.path().join("launch.mcap");
    let out = common::oil(&["launch", "--driver", "teacher:1", "--steps", "300", "--domain", "74", "--record", bag.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info = BagInfo::read(&bag).unwrap();
    let count = |t: &str| info.topics.iter().find(|x| x.topic == t).map(|x| x.count).unwrap_or(0);
    assert_eq!(count(topics::TRACK.name), 1);
    assert!(count(topics::ODOM.name) >= 299 && count(topics::CMD.name) >= 299, "{:?}", info.topics);
    // The teachers that do not drive answer the newest frame they see, so in
    // lockstep a busy machine makes them skip some; each is recorded all the same.
    assert!((2..=5).all(|k| count(&format!("/teacher_{k}/cmd")) > 100), "every teacher is recorded: {:?}", info.topics);
    assert!(info.topics.iter().all(|t| t.count > 0), "no empty channels: {:?}", info.topics);
    // The tf tree: a transform per frame and the latched static frames once.
    assert!(count(topics::TF.name) >= 299 && count(topics::TF_STATIC.name) == 1, "{:?}", info.topics);
    // What a 3D view draws: the track once (latched), the waypoints per frame (best effort, so nearly every frame).
    assert!(count(topics::TRACK_MARKERS.name) == 1 && count(topics::WAYPOINT_MARKERS.name) > 200, "{:?}", info.topics);
    // The nodes' health as they stop (a run this short ends before their first 1 s report): at least
    // the simulator's, which the recorder hears before launch stops it. Regression: none was recorded
    // when the simulator exited right after publishing its last report.
    assert!(count(topics::DIAGNOSTICS.name) >= 1, "{:?}", info.topics);
    let msgs = BagReader::open(&bag).unwrap().read_all().unwrap();
    let drawn: oil_msgs::visualization_msgs::MarkerArray =
        msgs.iter().find(|m| m.topic == topics::TRACK_MARKERS.name).unwrap().decode().unwrap();
    let track = oil_nodes::tracks::committed_tracks(oil_core::VehicleKind::Car).unwrap().remove(0);
    assert_eq!(drawn, oil_nodes::markers::track_markers(&track, drawn.markers[0].header.stamp), "the track, as drawn");
    assert_eq!(python_reads(&bag, None), info.messages as usize, "both Python readers decode every message, /tf and the markers included");
    // `oil bag markers` draws what a 3D view shows out of the bag's own markers.
    let png_path = d.path().join("markers.png");
    let drawn: serde_json::Value = serde_json::from_str(
        common::oil_ok(&["bag", "markers", bag.to_str().unwrap(), "-o", png_path.to_str().unwrap()]).lines().last().unwrap(),
    )
    .unwrap();
    assert!(drawn["track_markers"].as_u64().unwrap() >= 5 && drawn["frames"].as_u64().unwrap() >= 4, "{drawn}");
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png_path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let frame = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((frame.width, frame.height), (1000, 1000));
    // The road edges are drawn in white, the waypoints in green, on a dark background.
    let rgb: Vec<&[u8]> = pixels[..frame.buffer_size()].chunks(3).collect();
    assert!(rgb.iter().filter(|p| p[0] > 230 && p[1] > 230 && p[2] > 230).count() > 1500, "road edges");
    assert!(rgb.iter().filter(|p| p[1] > 180 && p[0] < 80 && p[2] < 120).count() > 50, "green waypoints");
    let refused = common::oil(&["launch", "--in-process", "--record", bag.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("leave out --in-process"));
}

#[test]
fn bad_files_and_arguments_are_clear_errors() {
    let d = temp("bad");
    let text = d.path().join("notes.mcap");
    std::fs::write(&text, "not a bag").unwrap();
    for cmd in [vec!["bag", "info"], vec!["bag", "play"], vec!["bag", "eval"], vec!["bag", "recover"]] {
        let mut args = cmd.clone();
        let t = text.to_str().unwrap();
        args.push(t);
        let out_path = d.path().join("out.mcap");
        if cmd[1] == "recover" {
            args.push(out_path.to_str().unwrap());
        }
        let out = common::oil(&args);
        assert!(!out.status.success(), "{args:?} succeeded on a text file");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("not an MCAP file"), "{args:?}: {err}");
    }
    let missing = common::oil(&["bag", "info", d.path().join("nope.mcap").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.mcap"));
    let bad_topic = common::oil(&["bag", "record", "-t", "/nowhere", "--duration", "0.1"]);
    assert!(String::from_utf8_lossy(&bad_topic.stderr).contains("is not one of the graph's"));
    let bad_type =
        common::oil(&["bag", "record", "-t", "/x:foo_msgs/msg/Bar", "--duration", "0.1", "-o", d.path().join("x.mcap").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&bad_type.stderr).contains("no message type `foo_msgs/msg/Bar`"));
    let bad_rate = common::oil(&["bag", "play", "bags/car_teacher1.mcap", "--rate", "0"]);
    assert!(String::from_utf8_lossy(&bad_rate.stderr).contains("rate must be a positive number"));
}

#[test]
fn the_reference_bags_are_small_complete_and_readable() {
    let dir = common::root().join("bags");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "mcap") {
            let size = std::fs::metadata(&p).unwrap().len();
            assert!(size < 5 << 20, "{} is {size} bytes", p.display());
            let info = BagInfo::read(&p).unwrap();
            assert!(info.topics.iter().any(|t| t.topic == topics::TRACK.name && t.count == 1), "{}: no /track", p.display());
            assert_eq!(python_reads(&p, None), info.messages as usize);
            let out = common::oil_ok(&["bag", "eval", p.to_str().unwrap()]);
            assert!(out.contains("track "), "{out}");
            seen += 1;
        }
    }
    assert!(seen >= 3, "bags/ should hold the reference bags");
}

#[test]
fn evaluating_a_reference_bag_gives_the_in_process_protocol_score() {
    use oil_core::VehicleKind;
    use oil_sim::protocol::{evaluate, GateOutcome, ProtocolConfig, TrackScore};
    for (vehicle, bag, track) in [(VehicleKind::Car, "car_teacher1", "car_test_1"), (VehicleKind::Uav, "uav_teacher1", "uav_test_1")] {
        let out = common::oil_ok(&["bag", "eval", common::root().join(format!("bags/{bag}.mcap")).to_str().unwrap()]);
        let v: Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        assert_eq!(v["completed"], true, "{bag}: {out}");
        let t = common::tracks(vehicle, "test").into_iter().find(|t| t.name() == track).unwrap();
        let params = common::params(vehicle);
        let protocol: ProtocolConfig = params.params_for("/evaluator").overlay_on(&ProtocolConfig::default()).unwrap();
        let mut teacher = common::teachers(vehicle).remove(0);
        let run = evaluate(&t, &common::sim_config(vehicle), &protocol, teacher.as_mut());
        // Each gate from the bag as in process: passed or not, crossed at the same place.
        let gates: Vec<GateOutcome> = serde_json::from_value(v["gates"].clone()).unwrap();
        assert_eq!(gates.len(), run.gates.len(), "{bag}");
        for (a, b) in gates.iter().zip(&run.gates) {
            assert_eq!((a.lap, a.gate, a.passed), (b.lap, b.gate, b.passed), "{bag}");
            let (ca, cb) = (a.clearance_m.unwrap(), b.clearance_m.unwrap());
            assert!((ca - cb).abs() < 0.05, "{bag}: lap {} gate {}: clearance {ca} from the bag, {cb} in process", a.lap, a.gate);
        }
        if vehicle == VehicleKind::Uav {
            assert!(out.contains("tightest gate: lap "), "{out}");
        }
        let want = run.score;
        let got: TrackScore = serde_json::from_value(v["score"].clone()).unwrap();
        match (got, want) {
            (TrackScore::Car { error_m: e1, time_s: t1, resets: r1, .. }, TrackScore::Car { error_m: e2, time_s: t2, resets: r2, .. }) => {
                assert!((e1 - e2).abs() < 1e-3, "{bag}: error {e1} from the bag, {e2} in process");
                assert!((t1 - t2).abs() < 0.05, "{bag}: time {t1} from the bag, {t2} in process");
                assert_eq!(r1, r2);
            }
            (TrackScore::Uav { gates_passed: g1, time_s: t1, .. }, TrackScore::Uav { gates_passed: g2, time_s: t2, .. }) => {
                assert_eq!(g1, g2, "{bag}: gates");
                assert!((t1 - t2).abs() < 0.05, "{bag}: time {t1} from the bag, {t2} in process");
            }
            (a, b) => panic!("{bag}: {a:?} vs {b:?}"),
        }
    }
}

/// The fields of each type in a ros2msg full definition text: type name -> [(field, type)].
fn fields_of(definition: &str, own: &str) -> std::collections::HashMap<String, Vec<(String, String)>> {
    let mut out = std::collections::HashMap::new();
    let mut current = own.to_string();
    for section in definition.split(&"=".repeat(80)) {
        let mut lines = section.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).peekable();
        if let Some(name) = lines.peek().and_then(|l| l.strip_prefix("MSG: ")) {
            current = name.to_string();
            lines.next();
        }
        let package = current.split('/').next().unwrap().to_string();
        let fields = lines
            .filter(|l| !l.contains('='))
            .filter_map(|l| {
                let mut parts = l.split_whitespace();
                let ty = parts.next()?.split('[').next()?.to_string();
                let field = parts.next()?.to_string();
                let ty = if ty.contains('/') || ty.chars().next()?.is_lowercase() { ty } else { format!("{package}/{ty}") };
                Some((field, ty))
            })
            .collect();
        out.insert(current.clone(), fields);
    }
    out
}

#[test]
fn the_foxglove_layout_shows_only_topics_and_fields_the_graph_has() {
    let layout: serde_json::Value = serde_json::from_str(&common::read("docs/foxglove/oil.json")).expect("the layout is JSON");
    let panels = layout["configById"].as_object().unwrap();
    // Every panel is placed, and every placed panel is configured.
    let text = layout["layout"].to_string();
    for id in panels.keys() {
        assert!(text.contains(&format!("\"{id}\"")), "panel {id} is not in the layout");
    }
    let catalogue = |name: &str| {
        let t = topics::GRAPH.iter().find(|t| t.name == name).unwrap_or_else(|| panic!("{name} is not a topic of the graph"));
        let ty = match t.msg_type {
            oil_msgs::topics::TopicType::Fixed(n) => n,
            oil_msgs::topics::TopicType::VehicleCommand => CarControl::SCHEMA.name,
        };
        oil_nodes::bag_types::channel_spec(ty, name, &oil_nodes::bag_types::offered_qos(name, ty)).unwrap()
    };
    let mut shown = 0;
    for (id, cfg) in panels {
        for topic in cfg["topics"].as_object().into_iter().flatten().map(|(t, _)| t.as_str()) {
            catalogue(topic);
            shown += 1;
        }
        for key in ["imageTopic", "calibrationTopic"] {
            if let Some(t) = cfg["imageMode"][key].as_str() {
                assert!(catalogue(t).type_name.starts_with("sensor_msgs/"), "{id}: {t}");
            }
        }
        if let Some(t) = cfg["topicToRender"].as_str() {
            assert_eq!(catalogue(t).type_name, "diagnostic_msgs/msg/DiagnosticArray");
        }
        // A plotted path is TOPIC.field.field...: each field exists and the last is a number.
        for path in cfg["paths"].as_array().into_iter().flatten() {
            let value = path["value"].as_str().unwrap();
            let (topic, rest) = value.split_once('.').unwrap_or_else(|| panic!("{id}: {value}"));
            let spec = catalogue(topic);
            let (package, name) = (spec.type_name.split('/').next().unwrap(), spec.type_name.rsplit('/').next().unwrap());
            let types = fields_of(&spec.definition, &format!("{package}/{name}"));
            let mut ty = format!("{package}/{name}");
            for field in rest.split('.') {
                let fields = types.get(&ty).unwrap_or_else(|| panic!("{value}: no type {ty} in {:?}", types.keys()));
                let (_, t) = fields.iter().find(|(f, _)| f == field).unwrap_or_else(|| panic!("{value}: {ty} has no field {field}"));
                ty = t.clone();
            }
            assert!(["float32", "float64", "int32", "uint32", "uint64"].contains(&ty.as_str()), "{value} is a {ty}, not a number");
            shown += 1;
        }
    }
    assert!(shown >= 10, "{shown} topics and paths");
}
