#!/usr/bin/env python3
"""The allocator from Python against the Rust benchmark and scipy.optimize.lsq_linear.

Not a test: timings for docs/performance.md ("Allocator from Python"). Run it with the test
venv, after tests/python/run.sh has built and installed the wheel:

    target/python-venv/bin/python bench/python_alloc.py [--guppy target/ci/guppy] [--passes 5]

For each shipped params file and each built-in workload (`guppy bench workload`), it times
Wall time (perf_counter) and, in brackets, this thread's CPU time (thread_time: the time
other processes take the core away is not in it).
1. `Allocator.solve(w)` per call from Python (a loop over the workload's numpy rows in order;
   the per-call overhead is the difference to the Rust mean);
2. `Allocator.solve_many(W)` per wrench (one call on the whole workload);
3. `guppy bench alloc --input FILE --passes 1 --json`, the Rust per-solve timer (median and
   mean over the same solves in the same order; solve and solve_many are totals over the
   workload, so they are compared with the mean);
4. `scipy.optimize.lsq_linear(M, b, bounds, method="bvls")` on the same problem written as
   a bounded least squares (M = [W^1/2 A; sqrt(lambda) I], b = [W^1/2 s; 0]) per wrench,
   and checks its answer against ours (max |x_scipy - x_ours|, N).
Each figure is the least over --passes passes (other processes' load only ever adds time,
on both sides alike); prints a Markdown table.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import lsq_linear

import guppy_control as gc

ROOT = Path(__file__).resolve().parents[1]


def workload(guppy, params_file, name):
    out = subprocess.run(
        [guppy, "bench", "workload", "--params", str(params_file), "--workload", name],
        capture_output=True, text=True, check=True,
    ).stdout
    rows = [l for l in out.splitlines() if l and not l.startswith("#")]
    return np.array([[float(x) for x in r.split(",")] for r in rows])


def rust_bench(guppy, params_file, wrenches):
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        for row in wrenches:
            f.write(" ".join(repr(float(x)) for x in row) + "\n")
        path = f.name
    try:
        out = subprocess.run(
            [guppy, "bench", "alloc", "--params", str(params_file), "--input", path,
             "--passes", "1", "--json"],
            capture_output=True, text=True, check=True,
        ).stdout
    finally:
        os.unlink(path)
    line = json.loads(out.splitlines()[-1])
    return line["median_ns"] * 1e-3, line["mean_ns"] * 1e-3


def time_solve(allocator, wrenches):
    """One pass of `solve` over the workload in order: the time per call (us)."""
    allocator.reset_warm_start()
    solve = allocator.solve
    rows = list(wrenches)
    t0, c0 = time.perf_counter(), time.thread_time()
    for w in rows:
        solve(w)
    n = len(rows)
    return (time.perf_counter() - t0) / n * 1e6, (time.thread_time() - c0) / n * 1e6


def time_solve_many(allocator, wrenches):
    """One `solve_many` call on the whole workload: the time per wrench (us)."""
    allocator.reset_warm_start()
    t0, c0 = time.perf_counter(), time.thread_time()
    allocator.solve_many(wrenches)
    n = len(wrenches)
    return (time.perf_counter() - t0) / n * 1e6, (time.thread_time() - c0) / n * 1e6


def scipy_problem(params):
    a = params.motor_coefficients
    w = params.axis_weight_matrix
    values, vectors = np.linalg.eigh(w)
    w_half = vectors @ np.diag(np.sqrt(np.clip(values, 0, None))) @ vectors.T
    n = a.shape[1]
    m = np.vstack([w_half @ a, np.sqrt(params.thrust_regularization) * np.eye(n)])
    allocator = gc.Allocator(params)
    bounds = (allocator.lower_bounds, allocator.upper_bounds)
    return m, w_half, n, bounds


def time_scipy(params, wrenches, count):
    m, w_half, n, bounds = scipy_problem(params)
    answers = []
    start = time.perf_counter()
    for s in wrenches[:count]:
        b = np.concatenate([w_half @ s, np.zeros(n)])
        answers.append(lsq_linear(m, b, bounds=bounds, method="bvls", tol=1e-14).x)
    per_call = (time.perf_counter() - start) / count * 1e6
    return per_call, np.array(answers)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--guppy", default=str(ROOT / "target" / "ci" / "guppy"))
    parser.add_argument("--passes", type=int, default=5)
    parser.add_argument("--scipy-count", type=int, default=2000,
                        help="wrenches per workload given to scipy (it is slow)")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()}", file=sys.stderr)
    print("| vehicle | workload | Rust median us | Rust mean us | solve us/call (CPU) | "
          "solve_many us/wrench (CPU) | solve / Rust mean | solve_many / Rust mean | "
          "scipy bvls us/call | scipy / solve | max abs diff N |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for vehicle in ["guppy", "bluerov2_heavy"]:
        params_file = ROOT / "config" / f"{vehicle}.yaml"
        params = gc.Params.from_file(params_file)
        allocator = gc.Allocator(params)
        for name in ["trajectory", "random"]:
            wrenches = workload(args.guppy, params_file, name)
            rust = [rust_bench(args.guppy, params_file, wrenches) for _ in range(args.passes)]
            rust_median = min(r[0] for r in rust)
            rust_mean = min(r[1] for r in rust)
            solves = [time_solve(allocator, wrenches) for _ in range(args.passes)]
            manys = [time_solve_many(allocator, wrenches) for _ in range(args.passes)]
            solve, solve_cpu = min(x[0] for x in solves), min(x[1] for x in solves)
            many, many_cpu = min(x[0] for x in manys), min(x[1] for x in manys)
            count = min(args.scipy_count, len(wrenches))
            scipy_us, scipy_x = time_scipy(params, wrenches, count)
            fresh = gc.Allocator(params)
            ours = fresh.solve_many(wrenches[:count]).thrust
            diff = float(np.max(np.abs(scipy_x - ours)))
            print(f"| {vehicle} | {name} | {rust_median:.3f} | {rust_mean:.3f} | {solve:.3f} ({solve_cpu:.3f}) | "
                  f"{many:.3f} ({many_cpu:.3f}) | {solve / rust_mean:.2f} | {many / rust_mean:.2f} | {scipy_us:.1f} | {scipy_us / solve:.0f}x | "
                  f"{diff:.1e} |", flush=True)
    print(f"load average at end: {os.getloadavg()}", file=sys.stderr)


if __name__ == "__main__":
    main()
