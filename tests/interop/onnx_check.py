"""Checks an ONNX file written by `oil` with the ONNX checker and onnxruntime.

usage: onnx_check.py MODEL.onnx CASES.json TOLERANCE
CASES.json: {"inputs": [[...], ...], "outputs": [[...], ...]} -- the outputs our
own runtimes computed. Exits non-zero, saying why, when anything disagrees.
"""
import json
import sys

import numpy as np
import onnx
import onnxruntime as ort


def main() -> int:
    model_path, cases_path, tol = sys.argv[1], sys.argv[2], float(sys.argv[3])
    model = onnx.load(model_path)
    onnx.checker.check_model(model, full_check=True)
    cases = json.load(open(cases_path))
    session = ort.InferenceSession(model_path, providers=["CPUExecutionProvider"])
    name = session.get_inputs()[0].name
    x = np.asarray(cases["inputs"], dtype=np.float32)
    expected = np.asarray(cases["outputs"], dtype=np.float32)
    got = session.run(None, {name: x})[0]
    if got.shape != expected.shape:
        print(f"shape {got.shape} != {expected.shape}")
        return 1
    worst = float(np.max(np.abs(got - expected)))
    print(f"onnxruntime {ort.__version__}: {len(x)} rows, max |diff| = {worst:.3g}")
    return 0 if worst <= tol else 1


if __name__ == "__main__":
    sys.exit(main())
