//! The control network end to end: burn training is seeded and reproducible
//! and fits a simple function; the plain-weights forward, the safetensors round
//! trip and the ONNX export run by tract-onnx all equal burn's forward pass.

use oil_core::{Observation, Policy, VehicleKind};
use oil_learn::{ControlTrainer, Dataset, MlpPolicy, OnnxPolicy, TrainConfig};
use rand::{Rng, SeedableRng};

/// A smooth target: two outputs from 13 inputs.
fn dataset(n: usize, seed: u64) -> Dataset {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut d = Dataset::new(13, 2);
    for _ in 0..n {
        let x: Vec<f32> = (0..13).map(|_| rng.random_range(-1.0..1.0)).collect();
        let y = [0.5 * x[0] - 0.3 * x[3] + 0.2, (x[1] * 1.5).clamp(-1.0, 1.0)];
        d.push(&x, &y).unwrap();
    }
    d
}

fn cfg(seed: u64) -> TrainConfig {
    TrainConfig { learning_rate: 3e-3, batch_size: 64, dropout: 0.5, seed }
}

#[test]
fn training_is_seeded_reproducible_and_learns() {
    let d = dataset(512, 1);
    let mut a = ControlTrainer::new(13, 2, cfg(7));
    let mut b = ControlTrainer::new(13, 2, cfg(7));
    let before = a.evaluate(&d);
    let la = a.train(&d, 400);
    let lb = b.train(&d, 400);
    assert_eq!(la, lb);
    assert_eq!(a.weights(), b.weights());
    let after = a.evaluate(&d);
    assert!(after < 0.2 * before && after < 0.02, "MSE {before} -> {after}");
    let c = ControlTrainer::new(13, 2, cfg(8));
    assert_ne!(c.weights(), ControlTrainer::new(13, 2, cfg(7)).weights());
}

#[test]
fn exported_weights_run_identically_in_burn_plain_rust_safetensors_and_tract() {
    let d = dataset(256, 2);
    let mut t = ControlTrainer::new(13, 2, cfg(3));
    t.train(&d, 50);
    let w = t.weights();
    assert_eq!(w.inputs(), 13);
    assert_eq!(w.layers.iter().map(|l| l.outputs).collect::<Vec<_>>(), vec![64, 32, 16, 2]);
    let onnx = oil_learn::onnx::to_onnx(&w, "test").unwrap();
    let tract = OnnxPolicy::from_bytes("t", VehicleKind::Car, &onnx, 13).unwrap();
    let st = oil_learn::store::to_safetensors(&w, Default::default()).unwrap();
    let (w2, _) = oil_learn::store::from_safetensors(&st).unwrap();
    assert_eq!(w, w2);
    for i in 0..20 {
        let (x, _) = d.sample(i);
        let burn = t.predict(x, 1);
        let plain = w.forward(x);
        let tr = tract.run(x).unwrap();
        for k in 0..2 {
            assert!((burn[k] - plain[k]).abs() < 1e-5, "burn {burn:?} plain {plain:?}");
            assert!((tr[k] - plain[k]).abs() < 1e-5, "tract {tr:?} plain {plain:?}");
        }
    }
    // Written for a UAV, four outputs are expected: the car model is refused.
    assert!(OnnxPolicy::from_bytes("t", VehicleKind::Uav, &onnx, 13).is_err());
    assert!(OnnxPolicy::from_bytes("t", VehicleKind::Car, b"not onnx", 13).is_err());
    assert!(oil_learn::store::from_safetensors(b"junk").is_err());
}

#[test]
fn policies_fall_back_to_the_safe_command_on_nan() {
    let t = ControlTrainer::new(13, 2, cfg(1));
    let mut p = MlpPolicy::new("p", VehicleKind::Car, t.weights());
    let mut o = Observation::default();
    o.state.speed = f32::NAN;
    assert_eq!(p.act(&o, 0.016), oil_core::Command::safe(VehicleKind::Car));
}

/// Regression: dropout masks once came from burn's device-global generator,
/// so trainers running side by side disturbed each other's draws.
#[test]
fn trainers_on_parallel_threads_stay_reproducible() {
    let d = dataset(256, 4);
    let alone = {
        let mut t = ControlTrainer::new(13, 2, cfg(11));
        t.train(&d, 100);
        t.weights()
    };
    let together: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..3)
            .map(|_| {
                s.spawn(|| {
                    let mut t = ControlTrainer::new(13, 2, cfg(11));
                    t.train(&d, 100);
                    t.weights()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for w in together {
        assert_eq!(w, alone);
    }
}

/// Regression: tract-onnx 0.23 panics ("no entry found for key",
/// tract-onnx src/model.rs:192) on this 840-byte model, a mutated export
/// found by oil-fuzz (control_onnx, seed 20261220, input 395). A control
/// node handed it on /control_model died; now the model is refused.
#[test]
fn a_model_that_panics_tract_is_refused_not_a_crash() {
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/tract_panics_on_this_model.onnx")).unwrap();
    for vehicle in [oil_core::VehicleKind::Car, oil_core::VehicleKind::Uav] {
        let err = oil_learn::OnnxPolicy::from_bytes("fuzzed", vehicle, &bytes, oil_learn::feature_len(vehicle)).err().expect("refused");
        assert!(err.to_string().contains("loading the ONNX model"), "{err}");
    }
}

/// Regression: a model whose graph has no output (oil-fuzz's control_onnx,
/// seed 1, input 47124) panicked indexing tract's empty result.
#[test]
fn a_model_without_an_output_is_refused_not_an_index_panic() {
    let bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/a_model_without_an_output.onnx")).unwrap();
    for vehicle in [oil_core::VehicleKind::Car, oil_core::VehicleKind::Uav] {
        let r = oil_learn::OnnxPolicy::from_bytes("fuzzed", vehicle, &bytes, oil_learn::feature_len(vehicle));
        assert!(r.is_err(), "refused");
    }
}
