//! Helpers shared by the integration tests: the repository root, the
//! committed parameter files and tracks, the `oil` binary, and the Python
//! interop peers (tests/interop/, installed by tests/setup.sh).

#![allow(dead_code)]

use oil_core::{BoxedPolicy, VehicleKind};
use oil_params::ParamFile;
use oil_sim::{SimConfig, Track};
use serde_json::Value;
use std::path::PathBuf;
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("reading {rel}: {e}"))
}

pub fn tracks(vehicle: VehicleKind, split: &str) -> Vec<Track> {
    let n = if split == "train" { 6 } else { 4 };
    (1..=n)
        .map(|i| {
            let rel = format!("params/tracks/{vehicle}/{split}_{i}.yaml");
            Track::from_yaml_for(&read(&rel), &rel, vehicle).unwrap()
        })
        .collect()
}

pub fn params(vehicle: VehicleKind) -> ParamFile {
    let rel = format!("params/{vehicle}.yaml");
    ParamFile::parse(&read(&rel), &rel).unwrap()
}

/// The committed simulator configuration (params file over the defaults).
pub fn sim_config(vehicle: VehicleKind) -> SimConfig {
    let file = params(vehicle);
    let cfg = file.params_for("/simulator").overlay_on(&SimConfig::for_vehicle(vehicle)).unwrap();
    assert_eq!(cfg, SimConfig::for_vehicle(vehicle), "params/{vehicle}.yaml and the built-in defaults disagree");
    cfg
}

pub fn teachers(vehicle: VehicleKind) -> Vec<BoxedPolicy> {
    let file = params(vehicle);
    (1..=5)
        .map(|k| {
            let p = file.params_for(&format!("/teacher_{k}"));
            match vehicle {
                VehicleKind::Car => Box::new(oil_teacher::CarTeacher::new(p.deserialize().unwrap())) as BoxedPolicy,
                VehicleKind::Uav => Box::new(oil_teacher::UavTeacher::new(p.deserialize().unwrap())) as BoxedPolicy,
            }
        })
        .collect()
}

pub fn oil(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_oil")).args(args).current_dir(root()).output().expect("running oil")
}

pub fn oil_ok(args: &[&str]) -> String {
    let out = oil(args);
    assert!(out.status.success(), "oil {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The `oil` binary on DDS domain `domain`, loopback only, output captured.
pub fn oil_on(domain: u16) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_oil"));
    c.current_dir(root())
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    c
}

/// `oil node ARGS` on DDS domain `domain`, loopback only, output captured.
pub fn oil_node(domain: u16, args: &[&str]) -> Command {
    let mut c = oil_on(domain);
    c.arg("node").args(args);
    c
}

/// Waits for `child` up to `timeout`, killing it after; returns its stdout's last JSON line.
pub fn finish(mut child: Child, timeout: Duration, what: &str) -> Value {
    let start = Instant::now();
    loop {
        match child.try_wait().unwrap() {
            Some(_) => break,
            None if start.elapsed() > timeout => {
                child.kill().ok();
                let out = child.wait_with_output().unwrap();
                panic!("{what} did not finish in {timeout:?}: {}", String::from_utf8_lossy(&out.stderr));
            }
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{what} failed: {}{stdout}", String::from_utf8_lossy(&out.stderr));
    let line = stdout.lines().last().unwrap_or_else(|| panic!("{what} printed nothing"));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{what}: `{line}`: {e}"))
}

/// Sends SIGINT to `child`, as Ctrl-C would.
pub fn interrupt(child: &Child) {
    // SAFETY: kill(2) on our own child's pid has no memory effects.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
}

/// `oil launch ARGS --domain DOMAIN`, loopback only: its stdout (it must succeed).
pub fn launch(domain: &str, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_oil"))
        .arg("launch")
        .args(args)
        .args(["--domain", domain])
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .expect("running oil launch");
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "oil launch {args:?}: {text}{}", String::from_utf8_lossy(&out.stderr));
    text
}

static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// One test of a binary at a time, for the tests that measure timing or
/// wait on handshakes (held until the guard is dropped; a failed test does not block the rest).
pub fn turn() -> std::sync::MutexGuard<'static, ()> {
    TURN.lock().unwrap_or_else(|e| e.into_inner())
}

/// The Python of the interop peers (`OIL_PYTHON`, else the venv tests/setup.sh makes).
pub fn python() -> PathBuf {
    std::env::var_os("OIL_PYTHON").map(PathBuf::from).unwrap_or_else(|| root().join(".venv/bin/python"))
}

/// Cyclone on loopback only: interface `lo`, unicast discovery to 127.0.0.1.
pub const CYCLONE_LOOPBACK: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>\
    <AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address=\"127.0.0.1\"/></Peers>\
    <ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex></Discovery></Domain></CycloneDDS>";

/// A Python Cyclone DDS peer `tests/interop/SCRIPT ARGS...` on loopback, output captured.
pub fn cyclone_peer(script: &str, args: &[String]) -> Child {
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run tests/setup.sh)", py.display());
    Command::new(&py)
        .arg(root().join("tests/interop").join(script))
        .args(args)
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}
