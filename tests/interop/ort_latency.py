"""Times onnxruntime on one of our ONNX files, one thread, batch 1.

usage: ort_latency.py MODEL.onnx RUNS [--layers]
       ort_latency.py MODEL.onnx --serve
Prints {"p50_ms", "p99_ms", "version"} as JSON; with --layers also
"layers_ms": the mean milliseconds of each layer (a node's name up to its
first `.`, as `oil bench perception` groups tract's nodes), from
onnxruntime's own profiler in a second session (profiling slows it, so the
p50/p99 come from the first).

--serve times on request, so that another runtime can take turns with it in
the same minutes: it prints {"version"} once warm, then answers each line
read from stdin, `N`, with {"ms": [N run times]}, and `layers N` with
{"layers_ms"} over N profiled runs, one JSON line each, until stdin closes.
`oil bench perception` compares tract against these figures on the same
file.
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


def timed(s: ort.InferenceSession, name: str, x: np.ndarray, runs: int) -> list:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        s.run(None, {name: x})
        times.append((time.perf_counter() - t) * 1e3)
    return times


def serve(path: str, s: ort.InferenceSession, name: str, x: np.ndarray) -> None:
    print(json.dumps({"version": ort.__version__}), flush=True)
    for line in sys.stdin:
        words = line.split()
        if len(words) == 2 and words[0] == "layers":
            print(json.dumps({"layers_ms": layer_times(path, x, int(words[1]))}), flush=True)
        elif len(words) == 1:
            print(json.dumps({"ms": timed(s, name, x, int(words[0]))}), flush=True)
        else:
            print(json.dumps({"error": f"not a request: {line.strip()!r}"}), flush=True)


def main() -> None:
    path = sys.argv[1]
    s = session(path)
    inp = s.get_inputs()[0]
    shape = [1 if not isinstance(d, int) else d for d in inp.shape]
    x = np.random.default_rng(0).random(shape, dtype=np.float32)
    for _ in range(5):
        s.run(None, {inp.name: x})
    if sys.argv[2] == "--serve":
        serve(path, s, inp.name, x)
        return
    runs = int(sys.argv[2])
    times = timed(s, inp.name, x, runs)
    times.sort()
    p = lambda q: times[min(len(times) - 1, int((len(times) - 1) * q))]
    out = {"p50_ms": p(0.5), "p99_ms": p(0.99), "version": ort.__version__}
    if "--layers" in sys.argv[3:]:
        out["layers_ms"] = layer_times(path, x, runs)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
