#!/usr/bin/env bash
# The recording step of scripts/test: `guppy sim --record` files read back by independent
# readers (check_mcap.py). Installs what it needs, idempotently: a virtualenv in
# target/record-venv with the PyPI packages below, pinned (their own dependencies, zstandard and
# lz4 among them, come with them).
# Usage: tests/record/run.sh [GUPPY_BINARY]   (default: target/ci/guppy, built if missing)
set -euo pipefail
cd "$(dirname "$0")/../.."

PACKAGES=("mcap==1.6.0" "mcap-ros2-support==0.6.0" "rosbags==0.11.9")
VENV="${CARGO_TARGET_DIR:-target}/record-venv"
guppy_bin=${1:-"${CARGO_TARGET_DIR:-target}/ci/guppy"}

source tests/pinned_venv.sh
pinned_venv "$VENV" "${PACKAGES[@]}"
[[ -x "$guppy_bin" ]] || cargo build --profile ci --locked -p guppy --bin guppy
"$VENV/bin/python" tests/record/check_mcap.py --guppy "$guppy_bin"
