//! Helpers shared by the integration tests: the repository root, the
//! committed parameter files and tracks, and the `oil` binary.

#![allow(dead_code)]

use oil_core::{BoxedPolicy, VehicleKind};
use oil_params::ParamFile;
use oil_sim::{SimConfig, Track};
use std::path::PathBuf;
use std::process::{Command, Output};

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
