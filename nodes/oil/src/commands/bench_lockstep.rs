//! `oil bench lockstep`: how fast the graph steps in lockstep, as separate
//! `oil node` processes on a private loopback domain, against the same loop
//! in this process (the baseline, measured in the same run):
//!
//! * `teacher`: simulator + PID teacher 1 driving it;
//! * `camera`: the same with the 320x180 camera rendered and published;
//! * `perception`: the camera at the perception network's size, the
//!   perception node, and the teacher driving from its waypoints (a freshly
//!   initialised network unless `--perception MODEL`: inference costs the
//!   same whatever the weights);
//! * `oil`: the OIL graph (simulator, five teachers, control node, supervisor
//!   with `rollouts:=graph`) against `oil train`'s in-process OIL.
//!
//! The graph's rate is the simulator's own count from its first step to its
//! last (discovery left out).

use crate::setup::{find_track, VehicleArgs};
use anyhow::{bail, Context, Result};
use clap::Args;
use oil_core::VehicleKind;
use oil_perception::dataset::camera_for;
use oil_perception::{InputSize, PerceptionModel, PerceptionTrainConfig, PerceptionTrainer};
use oil_sim::render::SceneRenderer;
use oil_sim::Simulator;
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct LockstepBenchArgs {
    /// Simulator steps per configuration.
    #[arg(long, default_value_t = 3000)]
    steps: u64,
    /// OIL environment steps for the `oil` configuration (0 skips it).
    #[arg(long, default_value_t = 12_000)]
    oil_steps: u64,
    /// Perception network (perception.onnx) for the `perception` configuration.
    #[arg(long)]
    perception: Option<PathBuf>,
    /// First DDS domain used (one per configuration).
    #[arg(long, default_value_t = 180)]
    domain: u16,
}

/// One `oil` process on `domain`, loopback only, output captured.
fn spawn(domain: u16, args: &[String]) -> Result<std::process::Child> {
    let exe = std::env::current_exe().context("finding the oil binary")?;
    spawn_in(Command::new(exe), domain, true, args)
}

/// `command` (the oil binary, or what runs it in a namespace) with `args` on
/// `domain`, loopback only or on every interface it has, output captured.
pub(super) fn spawn_in(mut command: Command, domain: u16, loopback: bool, args: &[String]) -> Result<std::process::Child> {
    command.args(args).env("ROS_DOMAIN_ID", domain.to_string()).stdout(Stdio::piped()).stderr(Stdio::piped());
    if loopback {
        command.env("ROS_LOCALHOST_ONLY", "1");
    } else {
        command.env_remove("ROS_LOCALHOST_ONLY").env("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET");
    }
    command.spawn().with_context(|| format!("starting oil {}", args.join(" ")))
}

/// Waits for `child` and returns its last JSON line.
pub(super) fn summary(child: std::process::Child, what: &str) -> Result<Value> {
    let out = child.wait_with_output()?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        bail!("{what} failed: {}", String::from_utf8_lossy(&out.stderr));
    }
    let line = text.lines().rev().find(|l| l.trim_start().starts_with('{') || l.contains("] {")).context("no summary")?;
    let json = line.split_once("] ").map(|(_, j)| j).unwrap_or(line);
    serde_json::from_str(json).with_context(|| format!("{what}: `{line}`"))
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Runs simulator + teacher (+ perception) as processes; the simulator's steps/s.
fn graph(domain: u16, steps: u64, camera: &[String], perception: Option<&PathBuf>) -> Result<f64> {
    let mut nodes = Vec::new();
    if let Some(m) = perception {
        nodes.push(spawn(
            domain,
            &strings(&["node", "perception", "--ros-args", "-p", &format!("model:={}", m.display()), "-p", "max_idle_s:=3"]),
        )?);
    }
    let mut teacher =
        strings(&["node", "teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=3", "-r", "/teacher_1/cmd:=/cmd"]);
    if perception.is_some() {
        teacher.extend(strings(&["-r", "/waypoints:=/perception/waypoints"]));
    }
    nodes.push(spawn(domain, &teacher)?);
    let mut sim = strings(&["node", "simulator", "--ros-args", "-p", &format!("max_steps:={steps}")]);
    sim.extend(camera.iter().flat_map(|p| ["-p".to_string(), p.clone()]));
    let s = summary(spawn(domain, &sim)?, "simulator")?;
    for n in nodes {
        summary(n, "node")?;
    }
    s["steps_per_s"].as_f64().context("simulator summary without steps_per_s")
}

/// The same loop in this process: observe (render, infer), teacher, step.
fn in_process(
    setup: &crate::setup::Setup,
    steps: u64,
    camera: Option<&oil_sim::camera::CameraConfig>,
    model: Option<&PerceptionModel>,
) -> Result<f64> {
    let track = find_track(VehicleKind::Car, None, None)?;
    let mut sim = Simulator::new(&track, setup.sim.clone());
    let mut teacher = setup.teacher(1)?;
    let renderer = camera.map(|c| SceneRenderer::for_simulator(&sim, c.clone()));
    let dt = sim.dt();
    let start = Instant::now();
    for _ in 0..steps {
        let mut obs = sim.observe();
        if let Some(r) = &renderer {
            let frame = r.render(&sim);
            if let Some(m) = model {
                obs.waypoints = m.predict_rgb(&frame.data, frame.width, frame.height)?;
            }
        }
        let info = sim.step(teacher.act(&obs, dt));
        if info.terminal {
            sim.place_at(sim.track_position().progress);
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

fn camera_params(c: &oil_sim::camera::CameraConfig) -> Vec<String> {
    vec![
        "camera:=true".into(),
        format!("camera.width:={}", c.width),
        format!("camera.height:={}", c.height),
        format!("camera.fx:={}", c.fx),
        format!("camera.fy:={}", c.fy),
        format!("camera.cx:={}", c.cx),
        format!("camera.cy:={}", c.cy),
    ]
}

pub fn run(a: LockstepBenchArgs) -> Result<()> {
    let setup = VehicleArgs { vehicle: VehicleKind::Car, params: None, overrides: Vec::new() }.setup()?;
    let model_path = match &a.perception {
        Some(p) => p.clone(),
        None => {
            let p = std::env::temp_dir().join(format!("oil-bench-lockstep-{}.onnx", std::process::id()));
            let t = PerceptionTrainer::new(InputSize::SMALL, 10, PerceptionTrainConfig::default())?;
            std::fs::write(&p, t.to_onnx(VehicleKind::Car, "oil bench lockstep: freshly initialised")?)?;
            p
        }
    };
    let model = PerceptionModel::from_file(&model_path)?;
    let full = setup.sim.camera.clone();
    let small = camera_for(&full, model.input());
    println!("oil bench lockstep — car, {} steps per configuration (graph: separate processes over DDS on loopback)", a.steps);
    println!("{:<12} {:>14} {:>14} {:>8}", "graph", "over DDS /s", "in process /s", "ratio");
    let rows: [(&str, Vec<String>, Option<&oil_sim::camera::CameraConfig>, bool); 3] = [
        ("teacher", Vec::new(), None, false),
        ("camera", camera_params(&full), Some(&full), false),
        ("perception", camera_params(&small), Some(&small), true),
    ];
    for (i, (name, params, cam, with_model)) in rows.iter().enumerate() {
        let dds = graph(a.domain + i as u16, a.steps, params, with_model.then_some(&model_path))?;
        let local = in_process(&setup, a.steps, *cam, with_model.then_some(&model))?;
        println!("{name:<12} {dds:>14.0} {local:>14.0} {:>8.3}", dds / local);
        std::thread::sleep(Duration::from_millis(200));
    }
    if a.oil_steps > 0 {
        let domain = a.domain + 3;
        let out = Command::new(std::env::current_exe()?)
            .args(["launch", "--driver", "oil", "--steps", &a.oil_steps.to_string(), "--domain", &domain.to_string()])
            .env("ROS_LOCALHOST_ONLY", "1")
            .output()?;
        let text = String::from_utf8_lossy(&out.stdout);
        if !out.status.success() {
            bail!("oil launch --driver oil failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        let line = text.lines().find(|l| l.starts_with("[supervisor] {")).context("no supervisor summary")?;
        let s: Value = serde_json::from_str(line.trim_start_matches("[supervisor] "))?;
        let dds = s["graph_steps_per_s"].as_f64().context("graph_steps_per_s")?;
        let dir = std::env::temp_dir().join(format!("oil-bench-lockstep-oil-{}", std::process::id()));
        let start = Instant::now();
        let train = Command::new(std::env::current_exe()?)
            .args(["train", "--vehicle", "car", "--algo", "oil", "--steps", &a.oil_steps.to_string(), "--out", &dir.display().to_string()])
            .output()?;
        let secs = start.elapsed().as_secs_f64();
        if !train.status.success() {
            bail!("oil train failed: {}", String::from_utf8_lossy(&train.stderr));
        }
        std::fs::remove_dir_all(&dir).ok();
        let local = s["env_steps"].as_f64().unwrap_or(a.oil_steps as f64) / secs;
        println!(
            "{:<12} {dds:>14.0} {local:>14.0} {:>8.3}   (env steps/s incl. training; in process = `oil train`, process start included)",
            "oil",
            dds / local
        );
    }
    if a.perception.is_none() {
        std::fs::remove_file(&model_path).ok();
    }
    Ok(())
}
