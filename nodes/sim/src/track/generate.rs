//! Seeded track generation: a smooth closed loop through jittered control
//! points around a circle, some pulled inwards to make tight turns, rejected
//! and redrawn until it has no self-overlap, drivable curvature and a real mix
//! of straights and tight turns. The same seed always gives the same track.

use super::{CarTrack, Cone, ConeColour, Gate, Track, TrackError, UavTrack};
use crate::geometry::ClosedPath;
use nalgebra::Vector3;
use oil_core::VehicleKind;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::TAU;

const ATTEMPTS: u32 = 400;

fn loop_points(rng: &mut ChaCha8Rng, n: usize, radius: f32, pull_prob: f64) -> Vec<[f32; 2]> {
    (0..n)
        .map(|i| {
            let jitter = rng.random_range(-0.3f32..0.3) * TAU / n as f32;
            let a = TAU * i as f32 / n as f32 + jitter;
            let mut r = radius * rng.random_range(0.6f32..1.05);
            if rng.random_bool(pull_prob) {
                r *= rng.random_range(0.45f32..0.7);
            }
            [r * a.cos(), r * a.sin()]
        })
        .collect()
}

/// True when two parts of `path` that are far apart along it come closer than `min_gap`.
fn overlaps(path: &ClosedPath, min_gap: f32, min_arc: f32) -> bool {
    let step = 2.0;
    let l = path.length();
    let n = (l / step) as usize;
    let pts: Vec<Vector3<f32>> = (0..n).map(|i| path.point_at(i as f32 * step)).collect();
    for i in 0..n {
        for j in (i + 1)..n {
            let arc = ((j - i) as f32 * step).min(l - (j - i) as f32 * step);
            if arc > min_arc && (pts[i] - pts[j]).xy().norm() < min_gap {
                return true;
            }
        }
    }
    false
}

/// Generates a car track from `seed`.
pub fn car_track(name: &str, seed: u64) -> Result<CarTrack, TrackError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let width = 10.0;
    for _ in 0..ATTEMPTS {
        let n = rng.random_range(10..=15);
        let radius = rng.random_range(90.0f32..140.0);
        let ctrl = loop_points(&mut rng, n, radius, 0.35);
        let ctrl: Vec<[f32; 2]> = ctrl.iter().map(|p| [(p[0] * 100.0).round() / 100.0, (p[1] * 100.0).round() / 100.0]).collect();
        let track = CarTrack::new(name.to_string(), seed, width, 50.0, ctrl);
        let l = track.length();
        if !(550.0..=1300.0).contains(&l) {
            continue;
        }
        let min_r = track.min_radius();
        if !(14.0..=32.0).contains(&min_r) {
            continue;
        }
        let cl = track.centerline();
        let straight =
            (0..(l / 2.0) as usize).filter(|i| cl.curvature_at(*i as f32 * 2.0, 10.0).abs() < 1.0 / 150.0).count() as f32 / (l / 2.0);
        if straight < 0.2 {
            continue;
        }
        if overlaps(cl, width * 2.5, width * 5.0) {
            continue;
        }
        return Ok(track);
    }
    Err(TrackError::Generation { vehicle: VehicleKind::Car, seed, attempts: ATTEMPTS })
}

/// Generates a UAV gate course from `seed`.
pub fn uav_track(name: &str, seed: u64) -> Result<UavTrack, TrackError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    'attempt: for _ in 0..ATTEMPTS {
        let n = rng.random_range(8..=11);
        let radius = rng.random_range(40.0f32..65.0);
        let ctrl = loop_points(&mut rng, n, radius, 0.25);
        let ground_loop = CarTrack::new(String::new(), seed, 4.0, 50.0, ctrl);
        let path = ground_loop.centerline();
        let l = path.length();
        let n_gates = (l / rng.random_range(24.0f32..32.0)).round() as usize;
        if !(7..=14).contains(&n_gates) {
            continue;
        }
        let z0 = rng.random_range(3.5f32..4.5);
        let amp = rng.random_range(0.5f32..2.0);
        let waves = rng.random_range(1..=3) as f32;
        let phase = rng.random_range(0.0f32..TAU);
        let mut gates: Vec<Gate> = (0..n_gates)
            .map(|i| {
                let s = l * i as f32 / n_gates as f32;
                let p = path.point_at(s);
                let size = (rng.random_range(2.6f32..3.4) * 10.0).round() / 10.0;
                let z = (z0 + amp * (TAU * waves * s / l + phase).sin()).max(size * 0.5 + 0.6);
                Gate { position: [round2(p.x), round2(p.y), round2(z)], yaw_deg: 0.0, width_m: size, height_m: size }
            })
            .collect();
        let draft = UavTrack::new(name.to_string(), seed, gates.clone(), Vec::new());
        let line = draft.racing_line();
        for (g, s) in gates.iter_mut().zip(draft.gate_arc_lengths()) {
            g.yaw_deg = (line.heading_at(*s).to_degrees() * 10.0).round() / 10.0;
        }
        if overlaps(line, 14.0, 30.0) {
            continue;
        }
        let min_r = (0..(line.length() / 2.0) as usize)
            .map(|i| 1.0 / line.curvature_at(i as f32 * 2.0, 6.0).abs().max(1e-6))
            .fold(f32::INFINITY, f32::min);
        if min_r < 7.0 {
            continue;
        }
        for i in 0..gates.len() {
            let a = Vector3::from(gates[i].position);
            let b = Vector3::from(gates[(i + 1) % gates.len()].position);
            if (a - b).norm() < 12.0 {
                continue 'attempt;
            }
        }
        let cones = course_cones(line);
        return Ok(UavTrack::new(name.to_string(), seed, gates, cones));
    }
    Err(TrackError::Generation { vehicle: VehicleKind::Uav, seed, attempts: ATTEMPTS })
}

/// Arc length between the cone pairs that mark a UAV course, metres.
pub const COURSE_CONE_SPACING_M: f32 = 5.0;
/// Distance of the marking cones from the racing line's ground track, metres
/// (clear of the widest gate's posts, 1.8 m from its centre).
pub const COURSE_HALF_WIDTH_M: f32 = 3.5;

/// A blue cone on the left and a yellow one on the right of the racing line's
/// ground track every `COURSE_CONE_SPACING_M`, so a camera sees where the line
/// runs between gates (a gate alone shows its bearing, not the line's offset
/// and heading); a cone that would stand closer than 2.5 m to another part of
/// the line is left out.
fn course_cones(line: &ClosedPath) -> Vec<Cone> {
    let pairs = (line.length() / COURSE_CONE_SPACING_M).floor() as usize;
    let mut cones = Vec::with_capacity(2 * pairs);
    for k in 0..pairs {
        let s = k as f32 * COURSE_CONE_SPACING_M + COURSE_CONE_SPACING_M * 0.5;
        let p = line.point_at(s);
        let t = line.tangent_at(s);
        let left = Vector3::new(-t.y, t.x, 0.0).normalize();
        for (side, colour) in [(1.0f32, ConeColour::Blue), (-1.0, ConeColour::Yellow)] {
            let c = p + left * side * COURSE_HALF_WIDTH_M;
            if line.project(&Vector3::new(c.x, c.y, p.z), None).lateral.abs() > 2.5 {
                cones.push(Cone { position: [round2(c.x), round2(c.y)], colour });
            }
        }
    }
    cones
}

/// A track of either vehicle from `seed`.
pub fn track(vehicle: VehicleKind, name: &str, seed: u64) -> Result<Track, TrackError> {
    Ok(match vehicle {
        VehicleKind::Car => Track::Car(car_track(name, seed)?),
        VehicleKind::Uav => Track::Uav(uav_track(name, seed)?),
    })
}

/// The name `oil track generate` gives the track of `seed`.
pub fn default_name(vehicle: VehicleKind, seed: u64) -> String {
    format!("{vehicle}_seed{seed}")
}

/// Where the seeds of a [`track_set`] begin: far above the committed
/// tracks' (101-404), so a set never holds a test track.
pub const SET_SEED_BASE: u64 = 1_000_000;
/// The most tracks one set holds: set `k` draws on the seeds from
/// `SET_SEED_BASE + k * SET_SIZE_MAX`, in order, so no two sets share a track.
pub const SET_SIZE_MAX: usize = 10_000;

/// The set `oil tune` chooses OIL's parameters on (seeds from
/// `SET_SEED_BASE + 900 * SET_SIZE_MAX`): never a committed track.
pub const VALIDATION_SET: u64 = 900;
/// Generated tracks nobody tunes on, where `oil reproduce --unseen N` checks
/// what was chosen on [`VALIDATION_SET`].
pub const UNSEEN_SET: u64 = 901;

/// `n` generated tracks for `vehicle`, the same ones for the same `set`
/// every time — more variety for training data than the committed tracks
/// (any of them is `oil track generate --seed S` of the seed in its name;
/// a seed that gives no valid track is passed over).
pub fn track_set(vehicle: VehicleKind, set: u64, n: usize) -> Result<Vec<Track>, TrackError> {
    let first = set.checked_mul(SET_SIZE_MAX as u64).and_then(|s| s.checked_add(SET_SEED_BASE));
    let first = first.filter(|f| n <= SET_SIZE_MAX && f.checked_add(SET_SIZE_MAX as u64).is_some());
    let first = first.ok_or(TrackError::SetSize { set, n, max: SET_SIZE_MAX })?;
    // A seed the generator finds no valid track for is passed over.
    let tracks: Vec<Track> =
        (first..first + SET_SIZE_MAX as u64).filter_map(|seed| track(vehicle, &default_name(vehicle, seed), seed).ok()).take(n).collect();
    match tracks.len() == n {
        true => Ok(tracks),
        false => Err(TrackError::SetShort { set, n, found: tracks.len() }),
    }
}

fn round2(v: f32) -> f32 {
    (v * 100.0).round() / 100.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_track() {
        assert_eq!(car_track("a", 7).unwrap(), car_track("a", 7).unwrap());
        assert_ne!(car_track("a", 7).unwrap().control_points, car_track("a", 8).unwrap().control_points);
        assert_eq!(uav_track("u", 3).unwrap(), uav_track("u", 3).unwrap());
    }

    #[test]
    fn a_track_set_is_the_same_every_time_and_shares_no_track_with_another() {
        let a = track_set(VehicleKind::Uav, 3, 2).unwrap();
        assert_eq!(a, track_set(VehicleKind::Uav, 3, 2).unwrap());
        let seeds: Vec<u64> = a.iter().map(|t| t.seed()).collect();
        assert_eq!(seeds, [1_030_000, 1_030_001]);
        assert_eq!(a[1], track(VehicleKind::Uav, "uav_seed1030001", 1_030_001).unwrap(), "what `oil track generate` writes");
        assert!(track_set(VehicleKind::Uav, 4, 2).unwrap().iter().all(|t| !a.contains(t)));
        // the car's seed 1_000_009 gives no valid track: the set passes over it
        assert!(car_track("c", 1_000_009).is_err());
        let cars: Vec<u64> = track_set(VehicleKind::Car, 0, 11).unwrap().iter().map(|t| t.seed()).collect();
        assert_eq!(cars.len(), 11);
        assert!(!cars.contains(&1_000_009) && cars.contains(&1_000_010), "{cars:?}");
        assert!(track_set(VehicleKind::Car, 0, SET_SIZE_MAX + 1).is_err());
        assert!(track_set(VehicleKind::Car, u64::MAX, 1).is_err());
        // the last set whose first seed fits, but not its last
        assert!(track_set(VehicleKind::Car, (u64::MAX - SET_SEED_BASE) / SET_SIZE_MAX as u64, 1).is_err());
    }

    #[test]
    fn car_tracks_mix_straights_and_tight_turns() {
        let t = car_track("a", 11).unwrap();
        assert!(t.min_radius() <= 32.0 && t.min_radius() >= 14.0, "{}", t.min_radius());
        assert!(t.checkpoints().len() >= 10);
    }

    #[test]
    fn uav_gates_are_on_the_racing_line_and_face_along_it() {
        let t = uav_track("u", 5).unwrap();
        let line = t.racing_line();
        for (g, s) in t.gates.iter().zip(t.gate_arc_lengths()) {
            assert!((line.point_at(*s) - g.center()).norm() < 0.3);
            assert!(g.normal().dot(&line.tangent_at(*s)) > 0.95);
            assert!(g.position[2] - g.height_m / 2.0 > 0.5);
        }
    }

    #[test]
    fn uav_cones_mark_the_course_blue_on_the_left_yellow_on_the_right() {
        let t = uav_track("u", 5).unwrap();
        let line = t.racing_line();
        let pairs = (line.length() / COURSE_CONE_SPACING_M) as usize;
        assert!(t.cones.len() > pairs * 2 * 9 / 10, "{} cones for {pairs} pairs", t.cones.len());
        for c in &t.cones {
            // Projection is horizontal: onto the line's ground track.
            let p = line.project(&Vector3::new(c.position[0], c.position[1], 0.0), None);
            let expected = match c.colour {
                ConeColour::Blue => COURSE_HALF_WIDTH_M,
                ConeColour::Yellow => -COURSE_HALF_WIDTH_M,
                ConeColour::Orange => panic!("a scenery cone on a generated course"),
            };
            assert!((p.lateral - expected).abs() < 0.1, "{c:?}: lateral {} (left is positive)", p.lateral);
        }
    }
}
