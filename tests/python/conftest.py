"""Shared fixtures: the `guppy` binary (GUPPY_BIN, set by run.sh) and the repository's files."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config"


def guppy_bin():
    path = os.environ.get("GUPPY_BIN", str(ROOT / "target" / "ci" / "guppy"))
    if not Path(path).is_file():
        pytest.fail(f"no guppy binary at {path} (tests/python/run.sh builds it)")
    return path


def run_cli(args, stdin="", check=True):
    """Runs `guppy ARGS` with `stdin`; returns the completed process."""
    result = subprocess.run(
        [guppy_bin(), *args], input=stdin, capture_output=True, text=True, timeout=600
    )
    if check and result.returncode != 0:
        raise AssertionError(f"guppy {' '.join(args)} failed: {result.stderr}")
    return result


def json_lines(text):
    return [json.loads(line) for line in text.splitlines() if line.strip()]


@pytest.fixture(params=["guppy", "bluerov2_heavy"])
def params_file(request):
    return CONFIG / f"{request.param}.yaml"
