#!/usr/bin/env bash
# Installs the interop peers the tests run against into .venv (Python, from
# PyPI): onnxruntime and the ONNX checker, the rosbags and mcap-ros2-support
# ROS 2 message readers; as root, Debian's nftables for the packet-loss test
# and OpenSSL's headers for the DDS Security build.
# Idempotent; safe to run every time.
set -euo pipefail
cd "$(dirname "$0")/.."
# DDS Security (rustdds' `security` feature, oil-security) links the system's OpenSSL: headers and pkg-config.
if [ "$(id -u)" = 0 ] && ! pkg-config --exists openssl 2>/dev/null; then
  apt-get install -y -qq libssl-dev pkg-config >/dev/null || { apt-get update -qq && apt-get install -y -qq libssl-dev pkg-config >/dev/null; }
fi
# nftables injects packet loss in the network namespaces of tests/reliability.rs (root only).
if [ "$(id -u)" = 0 ] && ! command -v nft >/dev/null 2>&1; then
  apt-get install -y -qq nftables >/dev/null || { apt-get update -qq && apt-get install -y -qq nftables >/dev/null; }
fi
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
if ! .venv/bin/python -c "import onnxruntime, onnx, numpy, rosbags, mcap, mcap_ros2, cyclonedds.domain, websockets" 2>/dev/null; then
  .venv/bin/pip install --quiet --disable-pip-version-check -r tests/interop/requirements.txt
fi
.venv/bin/python -c "import onnxruntime, onnx, importlib.metadata as m; print('interop peers: onnxruntime', onnxruntime.__version__, '/ onnx', onnx.__version__, '/ rosbags', m.version('rosbags'), '/ mcap-ros2-support', m.version('mcap-ros2-support'))"
