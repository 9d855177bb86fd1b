"""Times onnxruntime on one of our ONNX files, one thread, batch 1.

usage: ort_latency.py MODEL.onnx RUNS
Prints {"p50_ms", "p99_ms", "version"} as JSON. `oil bench perception`
compares tract against these figures on the same file.
"""
import json
import sys
import time

import numpy as np
import onnxruntime as ort


def main() -> None:
    path, runs = sys.argv[1], int(sys.argv[2])
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    session = ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])
    inp = session.get_inputs()[0]
    shape = [1 if not isinstance(d, int) else d for d in inp.shape]
    x = np.random.default_rng(0).random(shape, dtype=np.float32)
    for _ in range(5):
        session.run(None, {inp.name: x})
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        session.run(None, {inp.name: x})
        times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    p = lambda q: times[min(len(times) - 1, int((len(times) - 1) * q))]
    print(json.dumps({"p50_ms": p(0.5), "p99_ms": p(0.99), "version": ort.__version__}))


if __name__ == "__main__":
    main()
