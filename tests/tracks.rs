//! The committed tracks: each is exactly what `oil track generate` makes from
//! its seed, and malformed track files are rejected with the file and field named.

mod common;

use oil_core::VehicleKind;
use oil_sim::track::generate;
use oil_sim::Track;

#[test]
fn committed_tracks_are_their_seeds_regenerated() {
    for vehicle in VehicleKind::ALL {
        for split in ["train", "test"] {
            for track in common::tracks(vehicle, split) {
                let (name, seed) = match &track {
                    Track::Car(t) => (t.name.clone(), t.seed),
                    Track::Uav(t) => (t.name.clone(), t.seed),
                };
                let again = match vehicle {
                    VehicleKind::Car => Track::Car(generate::car_track(&name, seed).unwrap()),
                    VehicleKind::Uav => Track::Uav(generate::uav_track(&name, seed).unwrap()),
                };
                let rel = format!("params/tracks/{vehicle}/{}.yaml", name.trim_start_matches(&format!("{vehicle}_")));
                assert_eq!(again.to_yaml(), common::read(&rel), "{rel} differs from seed {seed}");
            }
        }
    }
}

#[test]
fn committed_params_match_the_built_in_defaults() {
    for vehicle in VehicleKind::ALL {
        common::sim_config(vehicle);
    }
}

#[test]
fn bad_track_files_name_the_file_and_the_field() {
    let dir = std::env::temp_dir().join(format!("oil-bad-tracks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = common::read("params/tracks/uav/test_1.yaml");
    let first_gate = good.lines().find(|l| l.trim_start().starts_with("- {position")).unwrap();
    let with_gate = |line: &str| good.replacen(first_gate, line, 1);
    let cases = [
        ("wrong_type.yaml", with_gate("  - {position: [1, 2, 3], yaw_deg: 0, width_m: wide, height_m: 2}"), "gates[0].width_m"),
        ("missing.yaml", good.replace("seed: 401\n", ""), "seed"),
        ("tiny_gate.yaml", with_gate("  - {position: [1, 2, 3], yaw_deg: 0, width_m: 2, height_m: 0.1}"), "gates[0].height_m"),
        ("short_point.yaml", with_gate("  - {position: [1, 2], yaw_deg: 0, width_m: 2, height_m: 2}"), "gates[0].position"),
        ("not_yaml.yaml", "gates: [unclosed\n".to_string(), "not_yaml.yaml"),
    ];
    for (file, text, field) in cases {
        let path = dir.join(file);
        std::fs::write(&path, text).unwrap();
        let out = common::oil(&["eval", "--vehicle", "uav", "--policy", "teacher:1", "--track", path.to_str().unwrap()]);
        assert!(!out.status.success(), "{file} was accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(file) && err.contains(field), "{file}: error does not name the file and `{field}`: {err}");
    }
    let out = common::oil(&["eval", "--vehicle", "car", "--track", "no/such/file.yaml"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("no/such/file.yaml"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn committed_supervisor_params_match_the_built_in_defaults() {
    use oil_train::RunConfig;
    for vehicle in VehicleKind::ALL {
        let defaults = RunConfig::for_vehicle(vehicle);
        let file = common::params(vehicle);
        let cfg: RunConfig = file.params_for("/supervisor").overlay_on(&defaults).unwrap();
        assert_eq!(cfg, defaults, "params/{vehicle}.yaml `supervisor` and the built-in defaults disagree");
    }
}
