//! The committed teachers against the paper's protocol on the committed
//! tracks: every teacher completes a training track, the characters differ as
//! the paper's do, and the same run gives the same numbers.

mod common;

use oil_core::VehicleKind;
use oil_sim::protocol::{evaluate, mean_score, ProtocolConfig, TrackScore};
use rayon::prelude::*;

fn scores(vehicle: VehicleKind, split: &str) -> Vec<Vec<TrackScore>> {
    let cfg = common::sim_config(vehicle);
    let tracks = common::tracks(vehicle, split);
    let protocol = ProtocolConfig::default();
    common::teachers(vehicle)
        .into_par_iter()
        .map(|mut t| tracks.iter().map(|tr| evaluate(tr, &cfg, &protocol, t.as_mut()).score).collect())
        .collect()
}

fn clean(s: &TrackScore) -> bool {
    match s {
        TrackScore::Car { resets, .. } => *resets == 0,
        TrackScore::Uav { resets, gates_passed, gates_total, .. } => *resets == 0 && gates_passed == gates_total,
    }
}

#[test]
fn every_teacher_completes_at_least_one_training_track() {
    for vehicle in VehicleKind::ALL {
        for (k, per_track) in scores(vehicle, "train").iter().enumerate() {
            assert!(per_track.iter().any(clean), "{vehicle} teacher{} completes no training track cleanly: {per_track:?}", k + 1);
        }
    }
}

#[test]
fn no_teacher_is_best_on_both_metrics_and_one_fails_while_another_is_slow() {
    for vehicle in VehicleKind::ALL {
        let all = scores(vehicle, "test");
        let means: Vec<TrackScore> = all.iter().map(|s| mean_score(s).unwrap()).collect();
        let quality = |m: &TrackScore| match m {
            TrackScore::Car { error_m, .. } => -error_m,
            TrackScore::Uav { gates_passed, .. } => *gates_passed as f64,
        };
        let best_quality = means.iter().map(quality).fold(f64::NEG_INFINITY, f64::max);
        let best_time = means.iter().map(|m| m.time_s()).fold(f64::INFINITY, f64::min);
        for (k, m) in means.iter().enumerate() {
            assert!(
                !(quality(m) == best_quality && m.time_s() == best_time),
                "{vehicle} teacher{} is best on both metrics: {means:?}",
                k + 1
            );
        }
        // Some teacher fails on some test track (a reset or a missed gate).
        assert!(all.iter().any(|per_track| per_track.iter().any(|s| !clean(s))), "{vehicle}: no teacher ever fails");
        // The most careful teacher is the slowest of those that never fail.
        let careful: Vec<usize> = (0..all.len()).filter(|k| all[*k].iter().all(clean)).collect();
        assert!(!careful.is_empty(), "{vehicle}: every teacher fails somewhere");
        let slowest_careful = careful.iter().map(|k| means[*k].time_s()).fold(0.0, f64::max);
        assert!(slowest_careful > best_time, "{vehicle}: the careful teachers are also the fastest");
    }
}

#[test]
fn same_teacher_same_track_same_score() {
    let cfg = common::sim_config(VehicleKind::Car);
    let track = &common::tracks(VehicleKind::Car, "test")[0];
    let mut a = common::teachers(VehicleKind::Car).remove(2);
    let mut b = a.boxed_clone();
    let ra = evaluate(track, &cfg, &ProtocolConfig::default(), a.as_mut());
    let rb = std::thread::scope(|scope| scope.spawn(|| evaluate(track, &cfg, &ProtocolConfig::default(), b.as_mut())).join().unwrap());
    assert_eq!(ra, rb);
}
