"""The examples of docs/python.md: the step-response script runs headless (Agg) and its
vehicle follows the step; the rclpy node at least compiles (ROS 2 is not in this venv)."""

import os
import py_compile
import runpy
import subprocess
import sys

import numpy as np

from conftest import ROOT

EXAMPLES = ROOT / "python" / "examples"


def test_step_response_plots_and_the_vehicle_follows(tmp_path):
    out = tmp_path / "step.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / "step_response.py"), str(out)],
        capture_output=True, text=True, env=env, timeout=600,
    )
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 10_000
    t, u, command = runpy.run_path(str(EXAMPLES / "step_response.py"))["step_response"]()
    assert np.all(np.abs(u[t < 0.9]) < 0.02)
    assert abs(u[-1] - command[-1]) < 0.03


def test_rclpy_node_compiles(tmp_path):
    py_compile.compile(str(EXAMPLES / "wrench_node.py"), cfile=str(tmp_path / "x.pyc"), doraise=True)
