//! The decoders of outside data, one target each, and their seed corpora
//! taken from real data: the reference bags (bags/), the committed tracks
//! and parameter files (params/), exported networks. A target returns
//! `Err` when it refuses an input (the expected outcome for most); a panic
//! or a hang is a finding. Where a decoder accepts an input, the target
//! goes on and uses what came out, as the node would (a track is driven, a
//! network is run, a decoded message is encoded again and decoded back).

use oil_bag::{BagInfo, BagReader};
use oil_core::{Command, Observation, VehicleKind};
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{
    CarControl, ControlModel, ModelStatus, OilStatus, RolloutRequest, RolloutResult, RolloutWorker, SimControl, SimControlResult, SimStep,
    TrackInfo, UavControl,
};
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::sensor_msgs::{CameraInfo, Image};
use oil_msgs::std_msgs::Header;
use oil_msgs::tf2_msgs::TFMessage;
use oil_msgs::Message;
use oil_nodes::params::NodeParams;
use oil_sim::{SimConfig, Simulator, Track};
use std::path::Path as FsPath;

/// A decoder of outside data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// CDR of every message type a node or `oil bag` reads (first byte: which type).
    Cdr,
    /// A bag: `oil bag info`, eval, play and the dataset reader's path (every message read and decoded).
    Bag,
    /// A track file, then driven.
    Track,
    /// A ROS 2 parameter file: the simulator, the teachers and every node's own parameters.
    Params,
    /// A node's command line: `--ros-args`, `-p`, `--params-file`, remaps.
    RosArgs,
    /// An ONNX control network as a ControlModel brings it, then run.
    ControlOnnx,
    /// An ONNX perception network, then run on an image.
    PerceptionOnnx,
    /// A `/sim/control` request to the simulator node, then a few steps.
    SimControl,
    /// An SROS2 access-control policy (`oil security generate-artifacts --policy`), then every enclave's permissions written.
    SecurityPolicy,
    /// A RolloutRequest as a rollout worker takes it, then carried out (at most 120 steps); the same bytes as a RolloutResult as the supervisor takes it.
    Rollout,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 10] = [
        Target::Cdr,
        Target::Bag,
        Target::Track,
        Target::Params,
        Target::RosArgs,
        Target::ControlOnnx,
        Target::PerceptionOnnx,
        Target::SimControl,
        Target::SecurityPolicy,
        Target::Rollout,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Target::Cdr => "cdr",
            Target::Bag => "bag",
            Target::Track => "track",
            Target::Params => "params",
            Target::RosArgs => "ros_args",
            Target::ControlOnnx => "control_onnx",
            Target::PerceptionOnnx => "perception_onnx",
            Target::SimControl => "sim_control",
            Target::SecurityPolicy => "security_policy",
            Target::Rollout => "rollout",
        }
    }

    /// The target called `name`.
    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Tokens the mutator inserts (the format's syntax).
    pub fn dictionary(self) -> &'static [&'static [u8]] {
        match self {
            Target::Track | Target::Params => &[
                b": ",
                b"\n",
                b"- ",
                b"  ",
                b"{",
                b"}",
                b"[",
                b"]",
                b",",
                b"nan",
                b".inf",
                b"-.inf",
                b"1e309",
                b"-1",
                b"0",
                b"null",
                b"~",
                b"&a ",
                b"*a",
                b"!!binary ",
                b"'",
                b"\"",
                b"ros__parameters:",
                b"/**:",
                b"<<: ",
                b"#",
            ],
            Target::RosArgs => {
                &[b" --ros-args", b" -p ", b" -r ", b" --params-file ", b":=", b"__ns:=", b"__node:=", b" --", b"/", b"~/", b"nan", b" -e"]
            }
            Target::SecurityPolicy => &[
                b"<",
                b">",
                b"/>",
                b"\"",
                b"<topic>",
                b"</topic>",
                b"<topics publish=\"ALLOW\">",
                b"<services reply=\"DENY\">",
                b"<enclave path=\"/a/b\">",
                b"<profile ns=\"/\" node=\"n\">",
                b"~/",
                b"&amp;",
                b"&#0;",
                b"<!--",
                b"-->",
                b"<![CDATA[",
                b"]]>",
                b"xmlns:xi=\"http://www.w3.org/2001/XInclude\"",
            ],
            _ => &[b"\x00\x01\x00\x00", b"\xff\xff\xff\xff", b"\x00\x00\x00\x00", b"\x89MCAP0\r\n"],
        }
    }

    /// Runs one input.
    pub fn run(self, input: &[u8]) -> Result<(), String> {
        match self {
            Target::Cdr => {
                let (kind, data) = input.split_first().ok_or("empty")?;
                let (_, check) = DECODERS[*kind as usize % DECODERS.len()];
                check(data)
            }
            Target::Bag => bag(input),
            Target::Track => track(input),
            Target::Params => params(input),
            Target::RosArgs => ros_args(input),
            Target::ControlOnnx => control_onnx(input),
            Target::PerceptionOnnx => perception_onnx(input),
            Target::SimControl => sim_control(input),
            Target::SecurityPolicy => security_policy(input),
            Target::Rollout => rollout(input),
        }
    }

    /// The seed corpus, from the repository at `root` (the bags whole
    /// with `full`, else their first 64 KiB beside small bags of every type).
    pub fn corpus(self, root: &FsPath, full: bool) -> Result<Vec<Vec<u8>>, String> {
        Ok(match self {
            Target::Cdr => {
                let mut seeds = Vec::new();
                for bag in reference_bags(root)? {
                    let reader = BagReader::from_bytes("seed".into(), bag).map_err(|e| e.to_string())?;
                    let mut per_type = std::collections::BTreeMap::<String, usize>::new();
                    for (m, _) in reader.messages().filter_map(Result::ok) {
                        let Some(k) = DECODERS.iter().position(|(name, _)| *name == m.type_name) else { continue };
                        let n = per_type.entry(m.type_name.clone()).or_default();
                        if *n < 4 && m.data.len() < 1 << 20 {
                            *n += 1;
                            seeds.push(std::iter::once(k as u8).chain(m.data).collect());
                        }
                    }
                }
                seeds
                    .extend(sim_control_seeds().into_iter().map(|s| std::iter::once(index_of(SimControl::SCHEMA.name)).chain(s).collect()));
                seeds
            }
            Target::Bag => {
                let mut seeds = vec![
                    small_bag(oil_bag::Compression::None)?,
                    small_bag(oil_bag::Compression::Zstd)?,
                    small_bag(oil_bag::Compression::Lz4)?,
                ];
                for bag in reference_bags(root)? {
                    seeds.push(if full { bag } else { bag[..bag.len().min(64 << 10)].to_vec() });
                }
                seeds
            }
            Target::Track => {
                files_in(&root.join("params/tracks/car"))?.into_iter().chain(files_in(&root.join("params/tracks/uav"))?).collect()
            }
            Target::Params => vec![read(&root.join("params/car.yaml"))?, read(&root.join("params/uav.yaml"))?],
            Target::RosArgs => [
                "--ros-args -p teacher_id:=3 -p vehicle:=uav -r /cmd:=/teacher/cmd",
                "--ros-args -r __ns:=/robot -r __node:=driver -p rate_hz:=30 -p use_sim_time:=true",
                "--ros-args --params-file params/car.yaml -p model:=runs/car -p max_idle_s:=2.5",
                "--ros-args -p vehicle:=car -p camera:=true -p mode:=realtime -p watchdog_s:=0.2",
            ]
            .iter()
            .map(|s| s.as_bytes().to_vec())
            .collect(),
            Target::ControlOnnx => [VehicleKind::Car, VehicleKind::Uav].iter().map(|v| control_network(*v)).collect::<Result<_, _>>()?,
            Target::PerceptionOnnx => vec![perception_network()?],
            Target::SimControl => sim_control_seeds(),
            Target::SecurityPolicy => vec![read(&root.join("params/security/policy.xml"))?],
            Target::Rollout => rollout_seeds()?,
        })
    }
}

/// A policy file as `oil security` reads it; what parses has its permissions written.
fn security_policy(input: &[u8]) -> Result<(), String> {
    let text = std::str::from_utf8(input).map_err(|e| e.to_string())?;
    let policy = oil_security::Policy::parse(text)?;
    for e in &policy.enclaves {
        let xml = oil_security::documents::permissions_xml(e, "2026-01-01T00:00:00", "2036-01-01T00:00:00");
        if !xml.contains(&oil_security::documents::subject_name(&e.path)) {
            panic!("the permissions of {} do not name its identity", e.path);
        }
    }
    Ok(())
}

/// Decodes `data` as `M`; what decodes must encode and decode back.
fn roundtrip<M: Message + PartialEq + std::fmt::Debug>(data: &[u8]) -> Result<(), String> {
    let m: M = oil_msgs::decode(data).map_err(|e| e.to_string())?;
    let again = oil_msgs::encode(&m).map_err(|e| format!("a decoded {} does not encode: {e}", M::SCHEMA.name))?;
    let back: M = oil_msgs::decode(&again).map_err(|e| format!("a re-encoded {} does not decode: {e}", M::SCHEMA.name))?;
    // NaN is not equal to itself: compare the bytes once more instead.
    let twice = oil_msgs::encode(&back).map_err(|e| e.to_string())?;
    if twice != again {
        panic!("{}: encode(decode(encode(m))) differs from encode(m)", M::SCHEMA.name);
    }
    Ok(())
}

type Check = fn(&[u8]) -> Result<(), String>;

/// Every message type we receive, by ROS 2 name.
const DECODERS: &[(&str, Check)] = &[
    (Odometry::SCHEMA.name, roundtrip::<Odometry>),
    (Path::SCHEMA.name, roundtrip::<Path>),
    (Image::SCHEMA.name, image),
    (CameraInfo::SCHEMA.name, roundtrip::<CameraInfo>),
    (Clock::SCHEMA.name, roundtrip::<Clock>),
    (CarControl::SCHEMA.name, command::<CarControl>),
    (UavControl::SCHEMA.name, command::<UavControl>),
    (ControlModel::SCHEMA.name, roundtrip::<ControlModel>),
    (ModelStatus::SCHEMA.name, roundtrip::<ModelStatus>),
    // `oil bag play` and `eval` decode what a bag's /tf and /tf_static hold.
    (TFMessage::SCHEMA.name, roundtrip::<TFMessage>),
    (OilStatus::SCHEMA.name, roundtrip::<OilStatus>),
    (TrackInfo::SCHEMA.name, roundtrip::<TrackInfo>),
    (SimControl::SCHEMA.name, roundtrip::<SimControl>),
    (SimControlResult::SCHEMA.name, roundtrip::<SimControlResult>),
    (SimStep::SCHEMA.name, roundtrip::<SimStep>),
    (RolloutRequest::SCHEMA.name, roundtrip::<RolloutRequest>),
    (RolloutResult::SCHEMA.name, roundtrip::<RolloutResult>),
    (RolloutWorker::SCHEMA.name, roundtrip::<RolloutWorker>),
];

fn index_of(type_name: &str) -> u8 {
    DECODERS.iter().position(|(n, _)| *n == type_name).unwrap_or(0) as u8
}

/// An image as the perception node takes it: decoded, then checked.
fn image(data: &[u8]) -> Result<(), String> {
    roundtrip::<Image>(data)?;
    let img: Image = oil_msgs::decode(data).map_err(|e| e.to_string())?;
    img.check(Some((img.width, img.height, "rgb8"))).map_err(|e| e.to_string())
}

/// A command as the simulator takes it: decoded and converted.
fn command<M: Message + PartialEq + std::fmt::Debug>(data: &[u8]) -> Result<(), String> {
    roundtrip::<M>(data)?;
    let vehicle = if M::SCHEMA.name == CarControl::SCHEMA.name { VehicleKind::Car } else { VehicleKind::Uav };
    let cmd = match vehicle {
        VehicleKind::Car => oil_ros::convert::car_command(&oil_msgs::decode(data).map_err(|e| e.to_string())?),
        VehicleKind::Uav => oil_ros::convert::uav_command(&oil_msgs::decode(data).map_err(|e| e.to_string())?),
    };
    drive(test_track(vehicle), &[cmd]);
    Ok(())
}

/// The first committed test track of `vehicle`, read once.
fn test_track(vehicle: VehicleKind) -> &'static Track {
    static TRACKS: std::sync::OnceLock<[Track; 2]> = std::sync::OnceLock::new();
    let tracks = TRACKS.get_or_init(|| {
        let first =
            |v| oil_nodes::tracks::load_tracks(v, &[], oil_nodes::tracks::Split::Test).expect("the committed tracks load").remove(0);
        [first(VehicleKind::Car), first(VehicleKind::Uav)]
    });
    &tracks[(vehicle == VehicleKind::Uav) as usize]
}

/// Every message of a bag, each decoded by its type; its summary and metadata.
fn bag(input: &[u8]) -> Result<(), String> {
    let _ = BagInfo::from_bytes(input);
    let reader = BagReader::from_bytes("fuzz".into(), input.to_vec()).map_err(|e| e.to_string())?;
    let _ = reader.metadata("rosbag2");
    for item in reader.messages() {
        let (m, _) = item.map_err(|e| e.to_string())?;
        if let Some((_, check)) = DECODERS.iter().find(|(n, _)| *n == m.type_name) {
            let _ = check(&m.data);
        }
        let _ = oil_perception::dataset::waypoints_of(&match m.decode::<Path>() {
            Ok(p) => p,
            Err(_) => continue,
        });
    }
    Ok(())
}

/// A track file, and if it loads, a simulator on it that steps and renders nothing.
fn track(input: &[u8]) -> Result<(), String> {
    let t = Track::from_yaml(&String::from_utf8_lossy(input), "fuzz").map_err(|e| e.to_string())?;
    drive(&t, &[Command::safe(t.vehicle())]);
    Ok(())
}

/// A simulator on `track`: observes and steps each command, then resets along the lap.
fn drive(track: &Track, cmds: &[Command]) {
    let mut sim = Simulator::new(track, SimConfig::for_vehicle(track.vehicle()));
    for c in cmds.iter().cycle().take(5) {
        let _ = sim.observe();
        sim.step(*c);
    }
    sim.place_at(sim.lap_length() as f64 * 0.5);
    let _ = sim.observe();
}

/// A parameter file as every node reads it.
fn params(input: &[u8]) -> Result<(), String> {
    let file = oil_params::ParamFile::parse(&String::from_utf8_lossy(input), "fuzz").map_err(|e| e.to_string())?;
    let mut last = Ok(());
    for vehicle in [VehicleKind::Car, VehicleKind::Uav] {
        if let Err(e) = oil_nodes::config::sim_config(&file, &[], vehicle) {
            last = Err(e.to_string());
        }
        for k in 1..=oil_nodes::config::NUM_TEACHERS {
            match oil_nodes::config::teacher(&file, &[], vehicle, k) {
                Ok(mut t) => {
                    let _ = t.act(&Observation::default(), 0.05);
                }
                Err(e) => last = Err(e.to_string()),
            }
        }
    }
    let _ = oil_nodes::teacher::TeacherParams::from_params(&file.params_for("/teacher_1"));
    let _ = oil_nodes::control::ControlParams::from_params(&file.params_for("/control"));
    let _ = oil_nodes::perception::PerceptionParams::from_params(&file.params_for("/perception"));
    let _ = oil_nodes::simulator_params::SimulatorParams::from_params(&file.params_for("/simulator"));
    last
}

/// A node's command line, words split at white space.
fn ros_args(input: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(input);
    let args: Vec<String> = text.split_whitespace().map(str::to_string).collect();
    // A --params-file names a file on this machine: only the repository's own are read.
    if args.windows(2).any(|w| w[0] == "--params-file" && !w[1].starts_with("params/")) {
        return Err("--params-file outside params/".into());
    }
    let config = oil_nodes::config::NodeConfig::from_args(&args, &["teacher_id", "max_idle_s", "model"]).map_err(|e| e.to_string())?;
    let _ = config.params::<oil_nodes::teacher::TeacherParams>("teacher_pid");
    let _ = config.get("teacher_id", 1usize);
    Ok(())
}

/// A control network as a ControlModel brings it, run on an observation.
fn control_onnx(input: &[u8]) -> Result<(), String> {
    for vehicle in [VehicleKind::Car, VehicleKind::Uav] {
        let m = ControlModel {
            header: Header::new(Time::from_secs_f64(1.0), ""),
            format: "onnx".into(),
            version: 1,
            vehicle: vehicle.as_str().into(),
            feature_version: oil_learn::FEATURE_VERSION,
            data: input.to_vec(),
        };
        if let Ok(mut p) = oil_nodes::control::load_model(&m, vehicle) {
            let _ = oil_core::Policy::act(&mut p, &Observation::default(), 0.05);
            return Ok(());
        }
    }
    Err("no vehicle's model".into())
}

/// A perception network, run on a grey image of its size.
fn perception_onnx(input: &[u8]) -> Result<(), String> {
    let model = oil_perception::PerceptionModel::from_bytes(input).map_err(|e| e.to_string())?;
    let size = model.input();
    if size.height * size.width > 1 << 22 {
        return Err("larger than any camera".into());
    }
    let rgb = vec![128u8; size.height * size.width * 3];
    model.predict_rgb(&rgb, size.width as u32, size.height as u32).map_err(|e| e.to_string())?;
    Ok(())
}

/// A `/sim/control` request to a simulator node on the committed car tracks, then steps.
fn sim_control(input: &[u8]) -> Result<(), String> {
    let req: SimControl = oil_msgs::decode(input).map_err(|e| e.to_string())?;
    let tracks = oil_nodes::tracks::committed_tracks(VehicleKind::Car).map_err(|e| e.to_string())?;
    let mut node = oil_nodes::simulator::SimulatorNode::new(tracks[0].clone(), tracks, SimConfig::for_vehicle(VehicleKind::Car), 1.0)
        .map_err(|e| e.to_string())?;
    let snapshot = SimControl { op: "snapshot".into(), request_id: req.request_id.wrapping_add(1), ..req.clone() };
    let _ = node.on_control(&snapshot);
    let (result, _) = node.on_control(&req);
    for k in 0..3 {
        node.step(Command::safe(VehicleKind::Car), Time::from_secs_f64(10.0 + k as f64 * 0.05));
    }
    let (again, _) = node.on_control(&req);
    if !result.ok {
        return Err(result.message);
    }
    if again.request_id != result.request_id {
        panic!("a repeated request was answered as another");
    }
    Ok(())
}

thread_local! {
    /// A car rollout worker holding learner v1 (an untrained network), made once per thread.
    static WORKER: std::cell::RefCell<Option<oil_nodes::rollout_worker::WorkerNode>> = const { std::cell::RefCell::new(None) };
}

fn rollout_worker() -> Result<oil_nodes::rollout_worker::WorkerNode, String> {
    use oil_nodes::rollout_worker::{runner, RolloutWorkerParams};
    let config = oil_nodes::config::NodeConfig::for_node::<RolloutWorkerParams>(&[]).map_err(|e| e.to_string())?;
    let runner = runner(&config).map_err(|e| e.to_string())?;
    let mut w = oil_nodes::rollout_worker::WorkerNode::new("fuzz".into(), VehicleKind::Car, 0, runner, std::time::Duration::ZERO);
    let model = ControlModel {
        format: "onnx".into(),
        version: 1,
        vehicle: "car".into(),
        feature_version: oil_learn::FEATURE_VERSION,
        data: control_network(VehicleKind::Car)?,
        ..ControlModel::default()
    };
    w.on_model(&model)?;
    Ok(w)
}

/// A request as a worker takes it (at most 120 steps of it run), then its
/// answer as the supervisor takes it; the bytes also as a result.
fn rollout(input: &[u8]) -> Result<(), String> {
    let as_result = oil_msgs::decode::<RolloutResult>(input).map(|r| oil_nodes::rollout_messages::outcome(&r, VehicleKind::Car));
    let mut req: RolloutRequest = match oil_msgs::decode(input) {
        Ok(r) => r,
        Err(e) => return as_result.map(|_| ()).map_err(|_| e.to_string()),
    };
    req.steps = req.steps.min(120);
    req.worker = "fuzz".into();
    WORKER.with(|cell| {
        let mut cell = cell.borrow_mut();
        if cell.is_none() {
            *cell = Some(rollout_worker()?);
        }
        let w = cell.as_mut().ok_or("no worker")?;
        let t = std::time::Instant::now();
        let answer = match w.on_request(&req, t, Time::default()) {
            Some(refused) => refused,
            None => w.next_result(t, Time::default()).ok_or_else(|| "a queued job gave no answer".to_string())?,
        };
        // What a worker answers, the supervisor reads: a result or the worker's reason.
        let back: RolloutResult = oil_msgs::decode(&oil_msgs::encode(&answer).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
        match oil_nodes::rollout_messages::outcome(&back, VehicleKind::Car) {
            Ok(_) => Ok(()),
            Err(e) if !back.ok => Err(e.to_string()),
            Err(e) => panic!("the supervisor cannot read a worker's own result: {e}"),
        }
    })
}

fn rollout_seeds() -> Result<Vec<Vec<u8>>, String> {
    use oil_train::workers::{JobDriver, RolloutJob};
    let tracks = oil_nodes::tracks::load_tracks(VehicleKind::Car, &[], oil_nodes::tracks::Split::Train).map_err(|e| e.to_string())?;
    let sim = Simulator::new(&tracks[1], SimConfig::for_vehicle(VehicleKind::Car));
    let job = |id: u64, driver: JobDriver, label_with: Vec<usize>| RolloutJob {
        id,
        track: tracks[1].name().into(),
        s1: sim.state(),
        driver,
        steps: 40,
        label_with,
    };
    let header = Header::new(Time::from_secs_f64(1.0), "");
    let mut seeds = Vec::new();
    for j in
        [job(1, JobDriver::Teacher(3), vec![]), job(2, JobDriver::Learner(1), vec![1, 2, 3, 4, 5]), job(3, JobDriver::Learner(2), vec![2])]
    {
        let r = oil_nodes::rollout_messages::request(&j, "fuzz", header.clone())?;
        seeds.push(oil_msgs::encode(&r).map_err(|e| e.to_string())?);
    }
    let mut w = rollout_worker()?;
    let r = oil_nodes::rollout_messages::request(&job(4, JobDriver::Learner(1), vec![1, 4]), "fuzz", header)?;
    w.on_request(&r, std::time::Instant::now(), Time::default());
    let answer = w.next_result(std::time::Instant::now(), Time::default()).ok_or("no answer")?;
    seeds.push(oil_msgs::encode(&answer).map_err(|e| e.to_string())?);
    Ok(seeds)
}

fn sim_control_seeds() -> Vec<Vec<u8>> {
    let header = Header::new(Time::from_secs_f64(1.0), "");
    let req = |op: &str, id: u32, track: &str, progress_m: f64| SimControl {
        header: header.clone(),
        request_id: id,
        op: op.into(),
        snapshot_id: 1,
        track: track.into(),
        progress_m,
    };
    [
        req("snapshot", 1, "", 0.0),
        req("restore", 2, "", 0.0),
        req("reset", 3, "test_2", 120.0),
        req("forget", 4, "", 0.0),
        req("reset", 5, "", -1.0),
    ]
    .iter()
    .map(|r| oil_msgs::encode(r).unwrap_or_default())
    .collect()
}

fn read(path: &FsPath) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn files_in(dir: &FsPath) -> Result<Vec<Vec<u8>>, String> {
    let mut paths: Vec<_> =
        std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    paths.iter().map(|p| read(p)).collect()
}

/// The committed reference bags (bags/*.mcap).
fn reference_bags(root: &FsPath) -> Result<Vec<Vec<u8>>, String> {
    let mut paths: Vec<_> = std::fs::read_dir(root.join("bags"))
        .map_err(|e| format!("{}: {e}", root.join("bags").display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    paths.sort();
    paths.iter().map(|p| read(p)).collect()
}

/// A finished bag of a few messages of every type, chunks compressed with `compression`.
fn small_bag(compression: oil_bag::Compression) -> Result<Vec<u8>, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join("seed.mcap");
    let opts = oil_bag::BagOptions { compression, chunk_size: 4096, ..oil_bag::BagOptions::default() };
    let mut w = oil_bag::BagWriter::create(&path, &opts).map_err(|e| e.to_string())?;
    let q = oil_bag::QosDescription::of(oil_msgs::topics::ODOM.qos);
    let track = oil_sim::track::generate::track_set(VehicleKind::Car, 0, 1).map_err(|e| e.to_string())?.remove(0);
    let mut sim = Simulator::new(&track, SimConfig::for_vehicle(VehicleKind::Car));
    let (odom, path_ch) = (
        w.add_topic::<Odometry>("/odom", &q).map_err(|e| e.to_string())?,
        w.add_topic::<Path>("/waypoints", &q).map_err(|e| e.to_string())?,
    );
    let (img_ch, cmd_ch) = (
        w.add_topic::<Image>("/camera/image_raw", &q).map_err(|e| e.to_string())?,
        w.add_topic::<CarControl>("/cmd", &q).map_err(|e| e.to_string())?,
    );
    for i in 0..6u64 {
        let stamp = Time::from_secs_f64(i as f64 * 0.05);
        let obs = sim.observe();
        let t = i * 50_000_000;
        w.write(odom, &oil_ros::convert::odometry(&obs.state, [0.0; 3], stamp), t, t).map_err(|e| e.to_string())?;
        w.write(path_ch, &oil_ros::convert::path(&obs.waypoints, VehicleKind::Car, stamp), t, t).map_err(|e| e.to_string())?;
        w.write(img_ch, &Image::rgb8(Header::new(stamp, "camera"), 4, 2, vec![i as u8; 24]), t, t).map_err(|e| e.to_string())?;
        w.write(cmd_ch, &CarControl { header: Header::new(stamp, "base_link"), throttle: 0.5, steering: 0.1 }, t, t)
            .map_err(|e| e.to_string())?;
        sim.step(Command::safe(VehicleKind::Car));
    }
    w.finish().map_err(|e| e.to_string())?;
    read(&path)
}

/// An exported control network of `vehicle` (two small layers).
fn control_network(vehicle: VehicleKind) -> Result<Vec<u8>, String> {
    let (inputs, outputs) = (oil_learn::feature_len(vehicle), vehicle.command_len());
    let dense = |i: usize, o: usize| oil_learn::mlp::Dense {
        inputs: i,
        outputs: o,
        weight: (0..i * o).map(|k| ((k % 7) as f32 - 3.0) * 0.01).collect(),
        bias: vec![0.0; o],
    };
    let weights = oil_learn::MlpWeights { layers: vec![dense(inputs, 8), dense(8, outputs)] };
    oil_learn::onnx::to_onnx(&weights, "fuzz seed").map_err(|e| e.to_string())
}

/// An untrained perception network at a small input size.
fn perception_network() -> Result<Vec<u8>, String> {
    let input = oil_perception::InputSize::parse("64x112").map_err(|e| e.to_string())?;
    let t = oil_perception::PerceptionTrainer::new(input, oil_perception::architecture::outputs(VehicleKind::Car), Default::default())
        .map_err(|e| e.to_string())?;
    t.to_onnx(VehicleKind::Car, "fuzz seed").map_err(|e| e.to_string())
}
