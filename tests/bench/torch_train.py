"""Trains the perception CNN in PyTorch on the CPU, the baseline of `oil bench perception`.

usage: torch_train.py HEIGHT WIDTH STEPS THREADS [OUTPUTS]
The same network as ours (oil-perception's architecture: five valid
convolutions {20, 24, 28, 30, 32} with kernels {5, 5, 5, 3, 3} and strides
{2, 2, 2, 1, 1}, ReLU; three fully connected layers {1800, 800, 100} with
ReLU and dropout 0.5; a linear output), batch 16, L2 loss, Adam with burn's
defaults (beta 0.9 / 0.999, epsilon 1e-5, learning rate 1e-4), on random
images and labels; one warm-up step, then STEPS timed ones with THREADS
intra-op threads. Prints {"images_per_s", "ms_per_step", "version",
"threads"} as JSON.
"""
import json
import sys
import time

import torch
from torch import nn

FILTERS = [20, 24, 28, 30, 32]
KERNELS = [5, 5, 5, 3, 3]
STRIDES = [2, 2, 2, 1, 1]
FC = [1800, 800, 100]
BATCH = 16


def network(height: int, width: int, outputs: int) -> nn.Module:
    layers, channels, h, w = [], 3, height, width
    for f, k, s in zip(FILTERS, KERNELS, STRIDES):
        layers += [nn.Conv2d(channels, f, k, stride=s), nn.ReLU()]
        channels, h, w = f, (h - k) // s + 1, (w - k) // s + 1
    layers.append(nn.Flatten())
    width_in = channels * h * w
    for units in FC:
        layers += [nn.Linear(width_in, units), nn.ReLU(), nn.Dropout(0.5)]
        width_in = units
    layers.append(nn.Linear(width_in, outputs))
    return nn.Sequential(*layers)


def main() -> None:
    height, width, steps, threads = (int(a) for a in sys.argv[1:5])
    outputs = int(sys.argv[5]) if len(sys.argv) > 5 else 10
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    net = network(height, width, outputs).train()
    opt = torch.optim.Adam(net.parameters(), lr=1e-4, betas=(0.9, 0.999), eps=1e-5)
    x = torch.rand(BATCH, 3, height, width)
    y = torch.rand(BATCH, outputs) * 35.0 - 5.0

    def step() -> None:
        opt.zero_grad(set_to_none=True)
        loss = ((net(x) - y) ** 2).mean()
        loss.backward()
        opt.step()

    step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    seconds = time.perf_counter() - start
    print(json.dumps({
        "images_per_s": steps * BATCH / seconds,
        "ms_per_step": 1e3 * seconds / steps,
        "version": torch.__version__,
        "threads": torch.get_num_threads(),
    }))


if __name__ == "__main__":
    main()
