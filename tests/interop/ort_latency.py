"""Times onnxruntime on one of our ONNX files, one thread, batch 1.

usage: ort_latency.py MODEL.onnx RUNS [--layers]
Prints {"p50_ms", "p99_ms", "version"} as JSON; with --layers also
"layers_ms": the mean milliseconds of each layer (a node's name up to its
first `.`, as `oil bench perception` groups tract's nodes), from
onnxruntime's own profiler in a second session (profiling slows it, so the
p50/p99 come from the first). `oil bench perception` compares tract against
these figures on the same file.
"""
import json
import os
import sys
import tempfile
import time

import numpy as np
import onnxruntime as ort


def session(path: str, profile_dir: str = "") -> ort.InferenceSession:
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    if profile_dir:
        opts.enable_profiling = True
        opts.profile_file_prefix = os.path.join(profile_dir, "ort")
    return ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])


def layer_times(path: str, x: np.ndarray, runs: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        s = session(path, tmp)
        name = s.get_inputs()[0].name
        for _ in range(runs):  # the first (cold) run is among them: use enough

            s.run(None, {name: x})
        with open(s.end_profiling()) as f:
            events = json.load(f)
    layers: dict = {}
    for e in events:
        if e.get("cat") != "Node" or not e.get("name", "").endswith("_kernel_time"):
            continue
        # a fused node is named "fused <first node>"; ORT's own nodes (ReorderOutput) keep theirs
        layer = e["name"][: -len("_kernel_time")].removeprefix("fused ").split(".")[0]
        layers[layer] = layers.get(layer, 0.0) + e["dur"] / 1e3
    return {k: v / runs for k, v in layers.items()}


def main() -> None:
    path, runs = sys.argv[1], int(sys.argv[2])
    s = session(path)
    inp = s.get_inputs()[0]
    shape = [1 if not isinstance(d, int) else d for d in inp.shape]
    x = np.random.default_rng(0).random(shape, dtype=np.float32)
    for _ in range(5):
        s.run(None, {inp.name: x})
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        s.run(None, {inp.name: x})
        times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    p = lambda q: times[min(len(times) - 1, int((len(times) - 1) * q))]
    out = {"p50_ms": p(0.5), "p99_ms": p(0.99), "version": ort.__version__}
    if "--layers" in sys.argv[3:]:
        out["layers_ms"] = layer_times(path, x, runs)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
