//! The track file format: YAML, one file per track, readable and diffable.
//!
//! ```yaml
//! vehicle: car            # or uav
//! name: car_test_1
//! seed: 1001
//! width_m: 10.0           # car only
//! checkpoint_spacing_m: 50.0
//! control_points:         # car: lane-centre control points [x, y], metres
//!   - [0.0, 0.0]
//! gates:                  # uav: in flying order
//!   - {position: [x, y, z], yaw_deg: 90.0, width_m: 2.4, height_m: 2.4}
//! cones:                  # uav: scenery
//!   - {position: [x, y]}
//! ```

use super::{CarTrack, Cone, Gate, Track, TrackError, UavTrack};
use oil_core::VehicleKind;
use serde::Deserialize;
use std::fmt::Write as _;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CarTrackFile {
    #[allow(dead_code)]
    vehicle: VehicleKind,
    name: String,
    seed: u64,
    width_m: f32,
    checkpoint_spacing_m: f32,
    control_points: Vec<[f32; 2]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UavTrackFile {
    #[allow(dead_code)]
    vehicle: VehicleKind,
    name: String,
    seed: u64,
    gates: Vec<Gate>,
    #[serde(default)]
    cones: Vec<Cone>,
}

impl Track {
    /// Parses a track file; `origin` (the path) names it in errors.
    pub fn from_yaml(text: &str, origin: &str) -> Result<Track, TrackError> {
        let syntax = |message: String| TrackError::Syntax { origin: origin.to_string(), message };
        let value: serde_norway::Value = serde_norway::from_str(text).map_err(|e| syntax(e.to_string()))?;
        let field = |field: &str, message: String| TrackError::Field { origin: origin.to_string(), field: field.to_string(), message };
        let vehicle = value
            .get("vehicle")
            .ok_or_else(|| field("vehicle", "missing: expected `car` or `uav`".into()))?
            .as_str()
            .ok_or_else(|| field("vehicle", "must be the string `car` or `uav`".into()))?
            .parse::<VehicleKind>()
            .map_err(|e| field("vehicle", e.to_string()))?;
        let de_err = |e: serde_path_to_error::Error<serde_norway::Error>| {
            let path = e.path().to_string();
            let message = e.into_inner().to_string();
            if path == "." || path.is_empty() {
                syntax(message)
            } else {
                field(&path, message)
            }
        };
        match vehicle {
            VehicleKind::Car => {
                let f: CarTrackFile = serde_path_to_error::deserialize(value).map_err(de_err)?;
                check_positive(f.width_m, 2.0, "width_m", origin)?;
                check_positive(f.checkpoint_spacing_m, 1.0, "checkpoint_spacing_m", origin)?;
                if f.control_points.len() < 4 {
                    return Err(field("control_points", format!("needs at least 4 points, has {}", f.control_points.len())));
                }
                check_count(f.control_points.len(), "control_points", origin)?;
                check_at_most(f.width_m, MAX_SIZE_M, "width_m", origin)?;
                check_at_most(f.checkpoint_spacing_m, MAX_EXTENT_M, "checkpoint_spacing_m", origin)?;
                for (i, p) in f.control_points.iter().enumerate() {
                    check_coordinates(p, &format!("control_points[{i}]"), origin)?;
                }
                Ok(Track::Car(CarTrack::new(f.name, f.seed, f.width_m, f.checkpoint_spacing_m, f.control_points)))
            }
            VehicleKind::Uav => {
                let f: UavTrackFile = serde_path_to_error::deserialize(value).map_err(de_err)?;
                if f.gates.len() < 3 {
                    return Err(field("gates", format!("needs at least 3 gates, has {}", f.gates.len())));
                }
                check_count(f.gates.len(), "gates", origin)?;
                check_count(f.cones.len(), "cones", origin)?;
                for (i, g) in f.gates.iter().enumerate() {
                    if !g.position.iter().all(|v| v.is_finite()) || !g.yaw_deg.is_finite() {
                        return Err(field(&format!("gates[{i}]"), "position and yaw_deg must be finite numbers".into()));
                    }
                    check_coordinates(&g.position, &format!("gates[{i}].position"), origin)?;
                    check_positive(g.width_m, 0.5, &format!("gates[{i}].width_m"), origin)?;
                    check_positive(g.height_m, 0.5, &format!("gates[{i}].height_m"), origin)?;
                    check_at_most(g.width_m, MAX_SIZE_M, &format!("gates[{i}].width_m"), origin)?;
                    check_at_most(g.height_m, MAX_SIZE_M, &format!("gates[{i}].height_m"), origin)?;
                    if g.position[2] - g.height_m * 0.5 < 0.0 {
                        return Err(field(&format!("gates[{i}].position"), "the opening reaches below the ground".into()));
                    }
                }
                for (i, c) in f.cones.iter().enumerate() {
                    check_coordinates(&c.position, &format!("cones[{i}].position"), origin)?;
                }
                Ok(Track::Uav(UavTrack::new(f.name, f.seed, f.gates, f.cones)))
            }
        }
    }

    /// Parses a track file and checks that it is for `vehicle`.
    pub fn from_yaml_for(text: &str, origin: &str, vehicle: VehicleKind) -> Result<Track, TrackError> {
        let t = Track::from_yaml(text, origin)?;
        if t.vehicle() != vehicle {
            return Err(TrackError::WrongVehicle { origin: origin.to_string(), expected: vehicle, found: t.vehicle() });
        }
        Ok(t)
    }

    /// Writes the track in the file format, one point per line.
    pub fn to_yaml(&self) -> String {
        let mut s = String::new();
        match self {
            Track::Car(t) => {
                let _ = writeln!(s, "# OIL car track: lane-centre control points (closed centripetal Catmull-Rom spline), metres");
                let _ = writeln!(s, "vehicle: car\nname: {}\nseed: {}", t.name, t.seed);
                let _ = writeln!(s, "width_m: {}\ncheckpoint_spacing_m: {}", t.width_m, t.checkpoint_spacing_m);
                let _ = writeln!(s, "control_points:");
                for p in &t.control_points {
                    let _ = writeln!(s, "  - [{:.2}, {:.2}]", p[0], p[1]);
                }
            }
            Track::Uav(t) => {
                let _ = writeln!(s, "# OIL UAV track: gates in flying order (centre of the opening, metres); cones mark the course (blue left, yellow right)");
                let _ = writeln!(s, "vehicle: uav\nname: {}\nseed: {}", t.name, t.seed);
                let _ = writeln!(s, "gates:");
                for g in &t.gates {
                    let _ = writeln!(
                        s,
                        "  - {{position: [{:.2}, {:.2}, {:.2}], yaw_deg: {:.1}, width_m: {:.2}, height_m: {:.2}}}",
                        g.position[0], g.position[1], g.position[2], g.yaw_deg, g.width_m, g.height_m
                    );
                }
                let _ = writeln!(s, "cones:");
                for c in &t.cones {
                    let _ = writeln!(s, "  - {{position: [{:.2}, {:.2}], colour: {}}}", c.position[0], c.position[1], c.colour.as_str());
                }
            }
        }
        s
    }
}

/// How far from the origin a track may reach, metres. The tracks are a few
/// hundred metres across; a coordinate of a billion metres (a damaged file:
/// oil-fuzz's track target) had the spline sampled into 58 GB.
pub const MAX_EXTENT_M: f32 = 20_000.0;
/// The widest road, gate or opening, metres.
pub const MAX_SIZE_M: f32 = 200.0;
/// The most control points, gates or cones a track may list.
pub const MAX_ITEMS: usize = 10_000;

fn field_error(origin: &str, name: &str, message: String) -> TrackError {
    TrackError::Field { origin: origin.to_string(), field: name.to_string(), message }
}

fn check_coordinates(p: &[f32], name: &str, origin: &str) -> Result<(), TrackError> {
    if !p.iter().all(|v| v.is_finite()) {
        return Err(field_error(origin, name, "coordinates must be finite numbers".into()));
    }
    match p.iter().find(|v| v.abs() > MAX_EXTENT_M) {
        Some(v) => Err(field_error(origin, name, format!("{v} m is more than {MAX_EXTENT_M} m from the origin"))),
        None => Ok(()),
    }
}

fn check_at_most(v: f32, max: f32, name: &str, origin: &str) -> Result<(), TrackError> {
    if v <= max {
        Ok(())
    } else {
        Err(field_error(origin, name, format!("must be at most {max}, got {v}")))
    }
}

fn check_count(n: usize, name: &str, origin: &str) -> Result<(), TrackError> {
    if n <= MAX_ITEMS {
        Ok(())
    } else {
        Err(field_error(origin, name, format!("{n} entries, at most {MAX_ITEMS}")))
    }
}

fn check_positive(v: f32, min: f32, name: &str, origin: &str) -> Result<(), TrackError> {
    if v.is_finite() && v >= min {
        Ok(())
    } else {
        Err(TrackError::Field {
            origin: origin.to_string(),
            field: name.to_string(),
            message: format!("must be a number >= {min}, got {v}"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::ConeColour;

    const CAR: &str = "vehicle: car\nname: t\nseed: 1\nwidth_m: 10\ncheckpoint_spacing_m: 50\ncontrol_points:\n  - [0, 0]\n  - [100, 0]\n  - [100, 100]\n  - [0, 100]\n";

    #[test]
    fn round_trips() {
        let t = Track::from_yaml(CAR, "a.yaml").unwrap();
        let again = Track::from_yaml(&t.to_yaml(), "b.yaml").unwrap();
        assert_eq!(t, again);
        assert_eq!(t.name(), "t");
    }

    #[test]
    fn a_track_a_billion_metres_across_is_refused_not_an_abort() {
        // oil-fuzz's track target, seed 1, input 37213: car_train_5 with one control
        // point at y = -122e7 m; its spline was sampled into 58 GB (SIGABRT).
        let text = include_str!("../../../../params/tracks/car/train_5.yaml").replace("[67.16, -122.27]", "[67.16, -122.e7]");
        assert_ne!(text, include_str!("../../../../params/tracks/car/train_5.yaml"));
        let err = Track::from_yaml(&text, "fuzzed.yaml").expect_err("refused").to_string();
        assert!(err.contains("fuzzed.yaml") && err.contains("control_points[") && err.contains("from the origin"), "{err}");
    }

    #[test]
    fn errors_name_file_and_field() {
        let bad = CAR.replace("width_m: 10", "width_m: wide");
        let e = Track::from_yaml(&bad, "tracks/x.yaml").unwrap_err().to_string();
        assert!(e.contains("tracks/x.yaml") && e.contains("width_m"), "{e}");
        let bad = CAR.replace("width_m: 10", "width_m: -3");
        let e = Track::from_yaml(&bad, "x.yaml").unwrap_err().to_string();
        assert!(e.contains("width_m") && e.contains(">= 2"), "{e}");
        let bad = CAR.replace("  - [100, 0]\n", "  - [100]\n");
        let e = Track::from_yaml(&bad, "x.yaml").unwrap_err().to_string();
        assert!(e.contains("control_points[1]"), "{e}");
        let e = Track::from_yaml("vehicle: boat\n", "x.yaml").unwrap_err().to_string();
        assert!(e.contains("vehicle") && e.contains("boat"), "{e}");
        let e = Track::from_yaml("name: [unclosed\n", "y.yaml").unwrap_err().to_string();
        assert!(e.contains("y.yaml"), "{e}");
        let e = Track::from_yaml_for(CAR, "c.yaml", VehicleKind::Uav).unwrap_err().to_string();
        assert!(e.contains("expected a uav"), "{e}");
    }

    #[test]
    fn cones_keep_their_colour_and_an_old_file_s_cones_are_scenery() {
        let uav = "vehicle: uav\nname: u\nseed: 1\ngates:\n  - {position: [0, 0, 3], yaw_deg: 0, width_m: 3, height_m: 3}\n  - {position: [30, 0, 3], yaw_deg: 90, width_m: 3, height_m: 3}\n  - {position: [0, 30, 3], yaw_deg: 180, width_m: 3, height_m: 3}\ncones:\n  - {position: [1, 4], colour: blue}\n  - {position: [1, -4]}\n";
        let Track::Uav(t) = Track::from_yaml(uav, "u.yaml").unwrap() else { panic!("not a UAV track") };
        assert_eq!(t.cones[0].colour, ConeColour::Blue);
        assert_eq!(t.cones[1].colour, ConeColour::Orange);
        assert_eq!(Track::from_yaml(&Track::Uav(t.clone()).to_yaml(), "again.yaml").unwrap(), Track::Uav(t));
        let e = Track::from_yaml(&uav.replace("colour: blue", "colour: red"), "u.yaml").unwrap_err().to_string();
        assert!(e.contains("cones[0].colour") && e.contains("red"), "{e}");
    }
}
