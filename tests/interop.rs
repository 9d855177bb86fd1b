//! Interop with real peers: an ONNX file exported by `oil train` passes the
//! ONNX checker and onnxruntime computes the same commands as our tract-onnx
//! runtime and the plain forward pass, within 1e-5. The Python peer comes from
//! `OIL_PYTHON` (default `.venv/bin/python`, made by .ci/run); without it the
//! test fails, it is never skipped.

mod common;

use oil_core::VehicleKind;
use oil_learn::{MlpWeights, OnnxPolicy};
use std::path::PathBuf;

fn python() -> PathBuf {
    std::env::var_os("OIL_PYTHON").map(PathBuf::from).unwrap_or_else(|| common::root().join(".venv/bin/python"))
}

#[test]
fn onnxruntime_agrees_with_tract_on_a_trained_model() {
    let py = python();
    assert!(py.exists(), "the interop peer is missing: {} (run .ci/run, or set OIL_PYTHON to a Python with onnxruntime)", py.display());
    for vehicle in VehicleKind::ALL {
        let dir = std::env::temp_dir().join(format!("oil-interop-{}-{vehicle}", std::process::id()));
        let d = dir.to_str().unwrap();
        common::oil_ok(&["train", "--vehicle", vehicle.as_str(), "--algo", "bc", "--steps", "3000", "--out", d]);
        let bytes = std::fs::read(dir.join("model.onnx")).unwrap();
        let st = std::fs::read(dir.join("model.safetensors")).unwrap();
        let (weights, meta): (MlpWeights, _) = oil_learn::store::from_safetensors(&st).unwrap();
        assert!(meta.contains_key("oil"));
        let n = weights.inputs();
        let tract = OnnxPolicy::from_bytes("m", vehicle, &bytes, n).unwrap();
        let inputs: Vec<Vec<f32>> = (0..32).map(|i| (0..n).map(|k| ((i * 7 + k * 3) % 11) as f32 / 5.0 - 1.0).collect()).collect();
        let mut outputs = Vec::new();
        for x in &inputs {
            let t = tract.run(x).unwrap();
            let p = weights.forward(x);
            for (a, b) in t.iter().zip(&p) {
                assert!((a - b).abs() < 1e-5, "tract {t:?} vs plain {p:?}");
            }
            outputs.push(t);
        }
        let cases = dir.join("cases.json");
        std::fs::write(&cases, serde_json::json!({ "inputs": inputs, "outputs": outputs }).to_string()).unwrap();
        let out = std::process::Command::new(&py)
            .arg(common::root().join("tests/interop/onnx_check.py"))
            .arg(dir.join("model.onnx"))
            .arg(&cases)
            .arg("1e-5")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "onnxruntime disagrees for the {vehicle} model: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
