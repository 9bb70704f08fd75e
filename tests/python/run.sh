#!/usr/bin/env bash
# The Python package's step of scripts/test: builds the guppy_control wheel from python/ with
# maturin (abi3, CPython 3.9+), installs it into a virtualenv in target/python-venv with the
# pinned PyPI packages below (created idempotently), then runs the pytest suite of this
# directory, which compares the package with the `guppy` binary on the same input.
# Usage: tests/python/run.sh [GUPPY_BINARY] [PYTEST ARGS...]   (default: target/ci/guppy)
set -euo pipefail
cd "$(dirname "$0")/../.."

PACKAGES=("maturin==1.16.0" "numpy==2.4.6" "pytest==9.2.0" "scipy==1.17.1" "matplotlib==3.11.2")
TARGET="${CARGO_TARGET_DIR:-target}"
VENV="$TARGET/python-venv"
guppy_bin=${1:-"$TARGET/ci/guppy"}
shift || true

source tests/pinned_venv.sh
pinned_venv "$VENV" "${PACKAGES[@]}"

# The wheel, built in the ci profile (sharing the workspace's compiled crates), reinstalled
# every run so the tests see this tree's code.
wheels="$TARGET/python-wheels"
rm -rf "$wheels"
"$VENV/bin/maturin" build --quiet --profile ci --locked -m python/Cargo.toml --out "$wheels" \
    --interpreter "$VENV/bin/python"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall \
    --no-deps "$wheels"/guppy_control-*.whl

[[ -x "$guppy_bin" ]] || cargo build --profile ci --locked -p guppy --bin guppy
GUPPY_BIN="$guppy_bin" MPLBACKEND=Agg "$VENV/bin/python" -m pytest -q tests/python "$@"
