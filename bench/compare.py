#!/usr/bin/env python3
"""Thrust-allocation comparison: our allocator against proxsuite, daqp and osqp.

Run through `bench/compare` (which makes the venv and builds `guppy`), not directly.

For each vehicle (a params file) and each workload (`guppy bench workload`) it builds the
allocation QP

    minimise 1/2 x'Hx + g'x   subject to   lb <= x <= ub
    H = A'WA + lambda I,   g = -A'Ws

from the params file alone (A from `motor_positions` with the documented angle convention),
finds the exact answer of every problem by enumerating all 3^N faces of the box (numpy,
independent of our Rust code), then times every solver on the same problems in tick order,
each with its own internal timer, and measures each solver's worst error against the truth.
Timing runs in rounds: in each round every solver solves the whole workload once from a fresh
start, in a rotated order, so load from other processes falls on all solvers alike; a row's
median and p99 are the medians over the rounds of each round's median and p99.

Timers (Python call overhead is in none of them):
  ours       `guppy bench alloc --input FILE --json`: monotonic clock around each solve,
             in process, clock cost subtracted.
  proxsuite  results.info.run_time (microseconds; settings.compute_timings = True). For a
             warm solve after update(g) that is the solve alone (update(g) reports no setup
             time); for a re-initialised tick it is init() + solve().
  daqp       info["solve_time"] of Model.solve() (seconds). daqp does not time
             Model.update(f=g), so the O(N^2) transformation of g is not in this figure.
  osqp       info.run_time (seconds): update_time + solve_time (+ polish_time, off by default).
"""

from __future__ import annotations

import argparse
import gc
import itertools
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parent.parent
DEFAULT_VEHICLES = {
    "guppy": REPO / "config" / "guppy.yaml",
    "bluerov2-heavy": REPO / "config" / "bluerov2_heavy.yaml",
}
WORKLOADS = ("trajectory", "random")
NODE_NAME = "control_chassis"
# A solver that says it succeeded but is further than this from the truth is counted as wrong.
WRONG_THRESHOLD_N = 1e-6
# The targets.
TARGET_SPEEDUP_VS_PROXSUITE = 20.0
TARGET_EXACTNESS_N = 1e-9


# ----------------------------------------------------------------------------------------------
# The problem, from the params file


@dataclass
class Problem:
    """One vehicle's allocation problem data (everything but the wrench)."""

    name: str
    params_path: Path
    coefficients: np.ndarray  # A, 6 x N
    weights: np.ndarray  # W, 6 x 6
    regularization: float  # lambda
    lower: np.ndarray  # lb, N
    upper: np.ndarray  # ub, N
    qp_epsilon: float
    hessian: np.ndarray = field(init=False)  # H = A'WA + lambda I
    a_t_w: np.ndarray = field(init=False)  # A'W: g = -A'W s

    def __post_init__(self) -> None:
        n = self.coefficients.shape[1]
        self.a_t_w = self.coefficients.T @ self.weights
        hessian = self.a_t_w @ self.coefficients + self.regularization * np.eye(n)
        self.hessian = 0.5 * (hessian + hessian.T)

    @property
    def motors(self) -> int:
        return self.coefficients.shape[1]

    def linear_terms(self, wrenches: np.ndarray) -> np.ndarray:
        """g = -A'W s for every wrench (rows)."""
        return -(wrenches @ self.a_t_w.T)


def sin_cos_deg(angle_deg: float) -> tuple[float, float]:
    """Sine and cosine of an angle in degrees, exact at multiples of 90 degrees."""
    reduced = angle_deg % 360.0
    exact = {0.0: (0.0, 1.0), 90.0: (1.0, 0.0), 180.0: (0.0, -1.0), 270.0: (-1.0, 0.0)}
    if reduced in exact:
        return exact[reduced]
    radians = np.radians(reduced)
    return float(np.sin(radians)), float(np.cos(radians))


def coefficients_from_positions(flat: list[float]) -> np.ndarray:
    """The 6 x N matrix from `motor_positions` (x, y, z in m, phi, theta in degrees, per motor).

    phi is the elevation of the positive-thrust direction above the body x-y plane, theta its
    azimuth from +x toward +y: d = (cos phi cos theta, cos phi sin theta, sin phi); the column
    of motor j is [d_j ; r_j x d_j] (torque = r x F).
    """
    if len(flat) % 5:
        raise SystemExit(f"motor_positions has {len(flat)} numbers, not a multiple of 5")
    columns = []
    for x, y, z, phi, theta in np.asarray(flat, dtype=float).reshape(-1, 5):
        sin_phi, cos_phi = sin_cos_deg(phi)
        sin_theta, cos_theta = sin_cos_deg(theta)
        direction = np.array([cos_phi * cos_theta, cos_phi * sin_theta, sin_phi])
        torque = np.cross(np.array([x, y, z]), direction)
        columns.append(np.concatenate([direction, torque]))
    return np.array(columns).T


def load_problem(name: str, path: Path) -> Problem:
    with open(path, encoding="utf-8") as f:
        document = yaml.safe_load(f)
    try:
        params = document[NODE_NAME]["ros__parameters"]
    except (KeyError, TypeError):
        raise SystemExit(f"{path}: no {NODE_NAME}.ros__parameters") from None
    if "motor_positions" in params:
        coefficients = coefficients_from_positions(params["motor_positions"])
    else:
        coefficients = np.asarray(params["motor_coefficients"], dtype=float).reshape(6, -1)
    n = coefficients.shape[1]
    weights = np.asarray(params.get("axis_weight_matrix", np.eye(6).ravel()), dtype=float)
    if params.get("disabled_motors"):
        # The allocator under test (Allocator::from_params) does not apply them either.
        print(f"note: {path}: disabled_motors ignored (the allocator is built from the bounds)")
    return Problem(
        name=name,
        params_path=path,
        coefficients=coefficients,
        weights=weights.reshape(6, 6),
        regularization=float(params.get("thrust_regularization", 0.1)),
        lower=np.asarray(params["motor_lower_bounds"], dtype=float).reshape(n),
        upper=np.asarray(params["motor_upper_bounds"], dtype=float).reshape(n),
        qp_epsilon=float(params.get("qp_epsilon", 1e-2)),
    )


# ----------------------------------------------------------------------------------------------
# Ground truth: every face of the box


@dataclass
class Truth:
    thrust: np.ndarray  # T x N
    objective: np.ndarray  # T
    max_kkt_violation: float  # relative to the gradient scale
    rows_needing_tolerance: int


def enumerate_faces(problem: Problem, g: np.ndarray) -> Truth:
    """The exact minimiser of every problem (rows of g) by trying all 3^N faces.

    A face holds the motors of a set B on chosen bounds and leaves the others (F) free; its
    minimiser is x_F = -H_FF^-1 (g_F + H_FB x_B). The answer is the feasible face minimiser of
    lowest objective. Vectorised over the problems: for each free set F the inverse is formed
    once, and each of the 2^|B| bound choices is one matrix product over all problems.
    """
    hessian, lower, upper = problem.hessian, problem.lower, problem.upper
    n = problem.motors
    count = g.shape[0]

    def search(rows: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        g_rows = g[rows]
        best_value = np.full(len(rows), np.inf)
        best_x = np.zeros((len(rows), n))
        for free_mask in range(1 << n):
            free = [i for i in range(n) if free_mask >> i & 1]
            bound = [i for i in range(n) if not free_mask >> i & 1]
            if free:
                inverse = np.linalg.inv(hessian[np.ix_(free, free)])
                x_free_from_g = -g_rows[:, free] @ inverse.T
                coupling = inverse @ hessian[np.ix_(free, bound)]
            for choice in itertools.product((0, 1), repeat=len(bound)):
                values = np.array([upper[i] if c else lower[i] for i, c in zip(bound, choice)])
                x = np.empty((len(rows), n))
                if bound:
                    x[:, bound] = values
                if free:
                    x_free = x_free_from_g - (coupling @ values if bound else 0.0)
                    lo, hi = lower[free], upper[free]
                    span = tolerance * np.maximum(np.abs(lo), np.abs(hi))
                    feasible = np.all((x_free >= lo - span) & (x_free <= hi + span), axis=1)
                    if not feasible.any():
                        continue
                    x[:, free] = np.clip(x_free, lo, hi)
                else:
                    feasible = np.ones(len(rows), dtype=bool)
                objective = 0.5 * np.einsum("ti,ij,tj->t", x, hessian, x) + np.einsum(
                    "ti,ti->t", g_rows, x
                )
                better = feasible & (objective < best_value)
                best_value[better] = objective[better]
                best_x[better] = x[better]
        return best_x, best_value

    thrust, objective = search(np.arange(count), 0.0)
    # Round-off can push every face of a degenerate problem a hair outside the box; those rows
    # are searched again with a relative tolerance of 1e-12 (then clipped into the box).
    missing = np.flatnonzero(~np.isfinite(objective))
    if missing.size:
        x, v = search(missing, 1e-12)
        thrust[missing], objective[missing] = x, v
    if not np.all(np.isfinite(objective)):
        raise SystemExit("enumeration found no feasible face for some problem")
    return Truth(thrust, objective, kkt_violation(problem, g, thrust), int(missing.size))


def kkt_violation(problem: Problem, g: np.ndarray, x: np.ndarray) -> float:
    """Largest KKT violation at x, relative to |g| + |H||x| per problem.

    Gradient r = Hx + g: zero on free motors, >= 0 on motors at their lower bound, <= 0 at
    their upper bound.
    """
    gradient = x @ problem.hessian.T + g
    at_lower = x <= problem.lower
    at_upper = x >= problem.upper
    free = ~(at_lower | at_upper)
    violation = np.where(free, np.abs(gradient), 0.0)
    violation = np.maximum(violation, np.where(at_lower, np.maximum(-gradient, 0.0), 0.0))
    violation = np.maximum(violation, np.where(at_upper, np.maximum(gradient, 0.0), 0.0))
    scale = np.abs(g).max(axis=1) + np.abs(problem.hessian).sum(axis=1).max() * np.abs(x).max(
        axis=1
    )
    return float((violation.max(axis=1) / np.maximum(scale, 1e-300)).max())


# ----------------------------------------------------------------------------------------------
# Timing and results


def percentile(sorted_values: np.ndarray, fraction: float) -> float:
    """Nearest-rank percentile, the same rule as `guppy bench alloc`."""
    index = int(round((len(sorted_values) - 1) * fraction))
    return float(sorted_values[min(index, len(sorted_values) - 1)])


def time_stats(times_us: np.ndarray) -> dict:
    times = np.sort(np.asarray(times_us, dtype=float))
    return {
        "median_us": percentile(times, 0.5),
        "p99_us": percentile(times, 0.99),
        "mean_us": float(times.mean()),
        "max_us": float(times[-1]),
    }


@dataclass
class Pass:
    """One solver solving one workload once, in tick order, from a fresh start."""

    stats: dict  # median_us, p99_us, mean_us, max_us (+ solver-specific extras)
    thrust: np.ndarray | None = None  # T x N
    success: np.ndarray | None = None  # T, what the solver reported
    statuses: dict[str, int] = field(default_factory=dict)
    iterations: list[int] = field(default_factory=list)


def count(statuses: dict[str, int], name: str) -> None:
    statuses[name] = statuses.get(name, 0) + 1


def summarise(
    solver: str, timer: str, problem: Problem, workload: str, passes: list[Pass], truth: Truth
) -> dict:
    """A table row: errors from the first pass (every pass solves the same problems from the
    same start), times as the median over the passes of each pass's median and p99."""
    first = passes[0]
    error = np.abs(first.thrust - truth.thrust).max(axis=1)
    success = first.success
    medians = [p.stats["median_us"] for p in passes]
    p99s = [p.stats["p99_us"] for p in passes]
    row = {
        "solver": solver,
        "vehicle": problem.name,
        "workload": workload,
        "timer": timer,
        "problems": int(len(error)),
        "passes": len(passes),
        "median_us": float(np.median(medians)),
        "p99_us": float(np.median(p99s)),
        "pass_medians_us": medians,
        "pass_p99s_us": p99s,
        "mean_us": float(np.mean([p.stats["mean_us"] for p in passes])),
        "max_us": float(max(p.stats["max_us"] for p in passes)),
        "worst_error_n": float(error.max()),
        "median_error_n": float(np.median(error)),
        "reported_success": int(success.sum()),
        "reported_success_but_off_by_more_than_1e-6_n": int(
            (success & (error > WRONG_THRESHOLD_N)).sum()
        ),
        "off_by_more_than_n": {
            f"{limit:g}": int((error > limit).sum()) for limit in (1e-9, 1e-6, 1e-3, 1e-1, 1.0)
        },
        "statuses": first.statuses,
    }
    if first.iterations:
        row["mean_iterations"] = float(np.mean(first.iterations))
    for key in first.stats:
        if key not in ("median_us", "p99_us", "mean_us", "max_us"):
            values = [p.stats[key] for p in passes]
            row[key] = float(np.median(values)) if key.endswith("_us") else values[0]
    return row


def timed(loop) -> Pass:
    """Runs one pass with the garbage collector off."""
    gc.disable()
    try:
        return loop()
    finally:
        gc.enable()


# ----------------------------------------------------------------------------------------------
# The peers: one pass each, from a freshly built solver


def pass_proxsuite_warm(problem: Problem, g: np.ndarray, eps: float) -> Pass:
    """The seed's setup: one dense box-constrained QP, g updated each tick, warm started from
    the previous result, eps_abs = eps (eps_rel 0, the default)."""
    import proxsuite

    proxqp = proxsuite.proxqp
    qp = proxqp.dense.QP(problem.motors, 0, 0, True)
    qp.settings.eps_abs = eps
    qp.settings.verbose = False
    qp.settings.compute_timings = True
    qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    qp.init(problem.hessian, g[0], None, None, None, None, None, problem.lower, problem.upper)
    times = np.empty(len(g))
    thrust = np.empty_like(g)
    success = np.zeros(len(g), dtype=bool)
    result = Pass(stats={})
    for t in range(len(g)):
        if t > 0:
            qp.update(g=g[t])
        qp.solve()
        info = qp.results.info
        # The first tick's run_time holds init()'s setup too; later ticks have setup_time 0.
        times[t] = info.run_time - (info.setup_time if t == 0 else 0.0)
        thrust[t] = qp.results.x
        success[t] = info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        count(result.statuses, info.status.name)
        result.iterations.append(info.iter)
    result.stats, result.thrust, result.success = time_stats(times), thrust, success
    return result


def pass_proxsuite_reinit(problem: Problem, g: np.ndarray, eps: float) -> Pass:
    """proxsuite re-initialised every tick (init() with H, g and the box, then solve()),
    default initial guess, eps_abs = eps. Timed as run_time = init()'s setup + solve; the
    solve alone is kept as solve_time_only_median_us / _p99_us."""
    import proxsuite

    proxqp = proxsuite.proxqp
    qp = proxqp.dense.QP(problem.motors, 0, 0, True)
    qp.settings.eps_abs = eps
    qp.settings.verbose = False
    qp.settings.compute_timings = True
    times = np.empty(len(g))
    solve_only = np.empty(len(g))
    thrust = np.empty_like(g)
    success = np.zeros(len(g), dtype=bool)
    result = Pass(stats={})
    for t in range(len(g)):
        qp.init(problem.hessian, g[t], None, None, None, None, None, problem.lower, problem.upper)
        qp.solve()
        info = qp.results.info
        times[t] = info.run_time
        solve_only[t] = info.solve_time
        thrust[t] = qp.results.x
        success[t] = info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
        count(result.statuses, info.status.name)
        result.iterations.append(info.iter)
    solve_only.sort()
    result.stats = time_stats(times) | {
        "solve_time_only_median_us": percentile(solve_only, 0.5),
        "solve_time_only_p99_us": percentile(solve_only, 0.99),
    }
    result.thrust, result.success = thrust, success
    return result


def pass_daqp(problem: Problem, g: np.ndarray, warm: bool) -> Pass:
    """daqp's reusable Model: set up once with the box as simple bounds, then each tick
    update(f=g) and solve(). Warm: update() without `sense` keeps the previous working set.
    Cold: update(..., sense=0) clears it every tick."""
    import daqp

    n = problem.motors
    model = daqp.Model()
    model.setup(problem.hessian, g[0], np.zeros((0, n)), problem.upper, problem.lower)
    cold_sense = np.zeros(n, dtype=np.int32)
    times = np.empty(len(g))
    thrust = np.empty_like(g)
    success = np.zeros(len(g), dtype=bool)
    result = Pass(stats={})
    for t in range(len(g)):
        if warm:
            model.update(f=g[t])
        else:
            model.update(f=g[t], sense=cold_sense)
        x, _fval, exitflag, info = model.solve()
        times[t] = info["solve_time"] * 1e6
        thrust[t] = x
        success[t] = exitflag == 1
        count(result.statuses, f"exitflag {exitflag}")
        result.iterations.append(int(info["iterations"]))
    result.stats, result.thrust, result.success = time_stats(times), thrust, success
    return result


def pass_osqp(problem: Problem, g: np.ndarray) -> Pass:
    """osqp with its default settings (warm_starting on, polishing off): set up once with the
    box as I x in [lb, ub], then each tick update(q=g) and solve()."""
    import osqp
    import scipy.sparse as sparse

    n = problem.motors
    solved = osqp.constant("OSQP_SOLVED")
    solver = osqp.OSQP()
    solver.setup(
        sparse.triu(problem.hessian, format="csc"),
        g[0],
        sparse.identity(n, format="csc"),
        problem.lower,
        problem.upper,
        verbose=False,
    )
    times = np.empty(len(g))
    thrust = np.empty_like(g)
    success = np.zeros(len(g), dtype=bool)
    result = Pass(stats={})
    for t in range(len(g)):
        solver.update(q=g[t])
        answer = solver.solve()
        info = answer.info
        # The first solve's run_time also holds setup_time.
        times[t] = (info.run_time - (info.setup_time if t == 0 else 0.0)) * 1e6
        thrust[t] = answer.x
        success[t] = info.status_val == solved
        count(result.statuses, info.status)
        result.iterations.append(int(info.iter))
    result.stats, result.thrust, result.success = time_stats(times), thrust, success
    return result


# ----------------------------------------------------------------------------------------------
# Ours, through the guppy binary


def run_guppy(args: list[str], guppy: Path, stdin_path: Path | None = None) -> str:
    command = [str(guppy), *args]
    stdin = open(stdin_path, "rb") if stdin_path else subprocess.DEVNULL
    try:
        completed = subprocess.run(command, stdin=stdin, capture_output=True, check=False)
    finally:
        if stdin_path:
            stdin.close()
    if completed.returncode != 0:
        raise SystemExit(
            f"{' '.join(command)} failed ({completed.returncode}):\n"
            + completed.stderr.decode(errors="replace")
        )
    return completed.stdout.decode()


def read_wrenches(path: Path) -> np.ndarray:
    rows = [
        [float(v) for v in line.split(",")]
        for line in path.read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    return np.asarray(rows)


def our_answers(guppy: Path, problem: Problem, wrench_path: Path) -> Pass:
    """`guppy alloc --format json` on the workload, in order, from a fresh allocator (as in
    each timed pass): thrusts, statuses, and the achieved wrenches (kept in stats)."""
    output = run_guppy(
        ["alloc", "--params", str(problem.params_path), "--format", "json"], guppy, wrench_path
    )
    lines = [json.loads(line) for line in output.splitlines() if line.strip()]
    result = Pass(
        stats={"achieved": np.array([line["achieved"] for line in lines])},
        thrust=np.array([line["thrust"] for line in lines]),
        success=np.array([line["status"] == "optimal" for line in lines]),
        iterations=[line["iterations"] for line in lines],
    )
    for line in lines:
        count(result.statuses, line["status"])
    return result


def pass_ours(guppy: Path, problem: Problem, wrench_path: Path, answers: Pass) -> Pass:
    """One `guppy bench alloc --input FILE --passes 1 --json` run: in-process per-solve times."""
    output = run_guppy(
        [
            "bench",
            "alloc",
            "--params",
            str(problem.params_path),
            "--input",
            str(wrench_path),
            "--passes",
            "1",
            "--json",
        ],
        guppy,
    )
    row = json.loads(output.splitlines()[0])
    stats = {
        "median_us": row["median_ns"] / 1e3,
        "p99_us": row["p99_ns"] / 1e3,
        "mean_us": row["mean_ns"] / 1e3,
        "max_us": row["max_ns"] / 1e3,
        "subtracted_clock_cost_us": row["timer_overhead_ns"] / 1e3,
    }
    return Pass(
        stats=stats,
        thrust=answers.thrust,
        success=answers.success,
        statuses=answers.statuses,
        iterations=answers.iterations,
    )


# ----------------------------------------------------------------------------------------------
# Machine and report


def machine() -> dict:
    info = {"platform": platform.platform(), "python": platform.python_version()}
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in lscpu.splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("Model name", "CPU(s)", "Hypervisor vendor", "Thread(s) per core"):
                info[key.strip()] = value.strip()
    except OSError:
        pass
    info["nproc"] = os.cpu_count()
    return info


def load_average() -> list[float]:
    return [round(v, 2) for v in os.getloadavg()]


def versions() -> dict:
    from importlib.metadata import version

    return {name: version(name) for name in ("proxsuite", "daqp", "osqp", "numpy", "scipy")}


def read_commit_file(guppy: Path) -> str | None:
    """A COMMIT file at the root of the tree the binary was built in (target/release/guppy),
    if someone left one there: which commit a snapshot build is of."""
    candidate = guppy.resolve().parent.parent.parent / "COMMIT"
    return candidate.read_text().strip() if candidate.is_file() else None


def git_state() -> dict:
    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()

    return {"commit": git("rev-parse", "HEAD"), "dirty_files": git("status", "--porcelain").splitlines()}


SOLVER_ORDER = [
    "ours (exact active set, warm)",
    "proxsuite dense warm, eps qp_epsilon",
    "proxsuite dense warm, eps 1e-2",
    "proxsuite re-init each tick, eps 1e-9",
    "daqp warm",
    "daqp cold",
    "osqp default (warm)",
]


def print_table(rows: list[dict]) -> None:
    header = (
        f"{'solver':<40} {'vehicle':<15} {'workload':<11} {'median us':>10} {'p99 us':>9} "
        f"{'worst err N':>12} {'ok-but-off':>10}"
    )
    print(header)
    print("-" * len(header))
    for row in rows:
        print(
            f"{row['solver']:<40} {row['vehicle']:<15} {row['workload']:<11} "
            f"{row['median_us']:>10.3f} {row['p99_us']:>9.3f} {row['worst_error_n']:>12.2e} "
            f"{row['reported_success_but_off_by_more_than_1e-6_n']:>10d}"
        )
    print(
        "ok-but-off: solves the solver reported as successful that are more than 1e-6 N "
        "from the exact answer (of 10,000 per row)."
    )


def targets(rows: list[dict]) -> list[dict]:
    def find(solver: str, vehicle: str, workload: str) -> dict:
        return next(
            r
            for r in rows
            if r["solver"] == solver and r["vehicle"] == vehicle and r["workload"] == workload
        )

    checks = []
    vehicles = sorted({r["vehicle"] for r in rows}, key=[r["vehicle"] for r in rows].index)
    for vehicle in vehicles:
        ours_trajectory = find(SOLVER_ORDER[0], vehicle, "trajectory")
        for seed in (SOLVER_ORDER[1], SOLVER_ORDER[2]):
            peer = find(seed, vehicle, "trajectory")
            ratio = peer["median_us"] / max(ours_trajectory["median_us"], 1e-12)
            checks.append(
                {
                    "target": f">= {TARGET_SPEEDUP_VS_PROXSUITE:g}x faster than {seed} "
                    f"(median, trajectory)",
                    "vehicle": vehicle,
                    "value": round(ratio, 1),
                    "holds": ratio >= TARGET_SPEEDUP_VS_PROXSUITE,
                }
            )
        for workload in WORKLOADS:
            ours = find(SOLVER_ORDER[0], vehicle, workload)
            # guppy bench alloc subtracts its clock's cost; daqp's own timer does not.
            overhead_us = ours["subtracted_clock_cost_us"]
            for daqp_solver in ("daqp warm", "daqp cold"):
                peer = find(daqp_solver, vehicle, workload)
                checks.append(
                    {
                        "target": f"faster than {daqp_solver} (median, {workload})",
                        "vehicle": vehicle,
                        "value": f"{ours['median_us']:.3f} us vs {peer['median_us']:.3f} us "
                        f"({peer['median_us'] / max(ours['median_us'], 1e-12):.1f}x); "
                        f"with guppy's subtracted clock cost ({overhead_us * 1e3:.0f} ns) "
                        f"added back {ours['median_us'] + overhead_us:.3f} us",
                        "holds": ours["median_us"] + overhead_us < peer["median_us"],
                    }
                )
                checks.append(
                    {
                        "target": f"faster than {daqp_solver} (p99, {workload}; not an issue "
                        "target)",
                        "vehicle": vehicle,
                        "value": f"{ours['p99_us']:.3f} us vs {peer['p99_us']:.3f} us",
                        "holds": ours["p99_us"] < peer["p99_us"],
                    }
                )
            checks.append(
                {
                    "target": f"exact to {TARGET_EXACTNESS_N:g} N ({workload})",
                    "vehicle": vehicle,
                    "value": f"{ours['worst_error_n']:.1e} N",
                    "holds": ours["worst_error_n"] <= TARGET_EXACTNESS_N,
                }
            )
    return checks


# ----------------------------------------------------------------------------------------------


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--guppy", type=Path, default=REPO / "target" / "release" / "guppy")
    parser.add_argument(
        "--params",
        action="append",
        metavar="NAME=FILE",
        help="vehicle params file (repeatable); default: guppy and bluerov2-heavy from config/",
    )
    parser.add_argument("--workload", choices=WORKLOADS, action="append")
    parser.add_argument(
        "--passes",
        type=int,
        default=5,
        help="rounds: in each, every solver solves each workload once, in tick order, from a "
        "fresh start; times are the median over the rounds; default 5",
    )
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "compare.json")
    parser.add_argument(
        "--work-dir", type=Path, default=REPO / "bench" / "results" / "work",
        help="where the generated workload CSV files go",
    )
    args = parser.parse_args()

    if args.params:
        vehicles = {}
        for item in args.params:
            name, _, path = item.partition("=")
            if not path:
                name, path = Path(item).stem, item
            vehicles[name] = Path(path).resolve()
    else:
        vehicles = DEFAULT_VEHICLES
    workloads = args.workload or list(WORKLOADS)
    args.work_dir.mkdir(parents=True, exist_ok=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)

    report = {
        "machine": machine(),
        "load_average_at_start": load_average(),
        "versions": versions(),
        "git": git_state(),
        "guppy_binary": {
            "path": str(args.guppy),
            "version": run_guppy(["--version"], args.guppy).strip(),
            "commit_file": read_commit_file(args.guppy),
        },
        "passes": args.passes,
        "wrong_threshold_n": WRONG_THRESHOLD_N,
        "timers": {
            "ours": "guppy bench alloc --input: in-process monotonic clock per solve, clock "
            "cost subtracted",
            "proxsuite": "results.info.run_time, microseconds (compute_timings on); warm rows: "
            "solve() after update(g); re-init rows: init() + solve()",
            "daqp": "info['solve_time'] of Model.solve(), seconds; Model.update(f=g) is not "
            "timed by daqp and not included",
            "osqp": "info.run_time, seconds: update_time + solve_time (polish off by default)",
        },
        "checks": {},
        "rows": [],
    }
    rows = []
    started = time.monotonic()
    for name, path in vehicles.items():
        problem = load_problem(name, path)
        print(f"== {name} ({path.relative_to(REPO) if path.is_relative_to(REPO) else path}): "
              f"{problem.motors} motors, lambda {problem.regularization}, "
              f"qp_epsilon {problem.qp_epsilon:g}", flush=True)
        for workload in workloads:
            wrench_path = args.work_dir / f"{name}_{workload}.csv"
            wrench_path.write_text(
                run_guppy(
                    ["bench", "workload", "--params", str(path), "--workload", workload],
                    args.guppy,
                )
            )
            wrenches = read_wrenches(wrench_path)
            g = problem.linear_terms(wrenches)
            t0 = time.monotonic()
            truth = enumerate_faces(problem, g)
            saturated = np.mean(
                np.any((truth.thrust <= problem.lower) | (truth.thrust >= problem.upper), axis=1)
            )
            print(
                f"  {workload}: {len(wrenches)} wrenches, {saturated:.1%} saturated at the "
                f"optimum; truth by 3^{problem.motors} faces in {time.monotonic() - t0:.1f} s, "
                f"max KKT violation {truth.max_kkt_violation:.1e}",
                flush=True,
            )

            ours = our_answers(args.guppy, problem, wrench_path)
            # Cross-check of the geometry: our A (numpy) times the Rust thrusts against the
            # achieved wrench the Rust allocator reports.
            achieved_gap = float(
                np.abs(ours.thrust @ problem.coefficients.T - ours.stats.pop("achieved")).max()
            )
            our_error = np.abs(ours.thrust - truth.thrust).max(axis=1)
            report["checks"][f"{name}/{workload}"] = {
                "max_abs_A_python_x_minus_achieved_rust": achieved_gap,
                "truth_max_relative_kkt_violation": truth.max_kkt_violation,
                "truth_rows_needing_tolerance": truth.rows_needing_tolerance,
                "saturated_fraction_at_optimum": float(saturated),
                "ours_vs_truth_max_abs_thrust_n": float(our_error.max()),
            }
            if achieved_gap > 1e-9:
                raise SystemExit(
                    f"{name}: the Python coefficient matrix disagrees with guppy's "
                    f"(|A x - achieved| = {achieved_gap:.3e})"
                )
            print(
                f"  cross-checks: |A_py x_rust - achieved_rust| <= {achieved_gap:.1e}, "
                f"|x_rust - x_enum| <= {our_error.max():.1e} N",
                flush=True,
            )

            timers = report["timers"]
            cases = [
                (SOLVER_ORDER[0], timers["ours"],
                 lambda: pass_ours(args.guppy, problem, wrench_path, ours)),
                (SOLVER_ORDER[1], timers["proxsuite"],
                 lambda: pass_proxsuite_warm(problem, g, problem.qp_epsilon)),
                (SOLVER_ORDER[2], timers["proxsuite"],
                 lambda: pass_proxsuite_warm(problem, g, 1e-2)),
                (SOLVER_ORDER[3], timers["proxsuite"],
                 lambda: pass_proxsuite_reinit(problem, g, 1e-9)),
                (SOLVER_ORDER[4], timers["daqp"], lambda: pass_daqp(problem, g, warm=True)),
                (SOLVER_ORDER[5], timers["daqp"], lambda: pass_daqp(problem, g, warm=False)),
                (SOLVER_ORDER[6], timers["osqp"], lambda: pass_osqp(problem, g)),
            ]
            # Rounds: every solver makes one pass per round, in an order rotated each round,
            # so that load from other processes falls on all of them alike.
            passes: dict[str, list[Pass]] = {solver: [] for solver, _, _ in cases}
            for round_index in range(args.passes):
                shift = round_index % len(cases)
                for solver, _, one_pass in cases[shift:] + cases[:shift]:
                    passes[solver].append(timed(one_pass))
            for solver, timer, _ in cases:
                row = summarise(solver, timer, problem, workload, passes[solver], truth)
                if solver == SOLVER_ORDER[1]:
                    row["eps_abs"] = problem.qp_epsilon
                rows.append(row)
                print(
                    f"    {solver:<40} median {row['median_us']:8.3f} us  p99 "
                    f"{row['p99_us']:8.3f} us  worst {row['worst_error_n']:.2e} N",
                    flush=True,
                )

    rows.sort(key=lambda r: (WORKLOADS.index(r["workload"]), list(vehicles).index(r["vehicle"]),
                             SOLVER_ORDER.index(r["solver"])))
    report["rows"] = rows
    report["targets"] = targets(rows) if len(workloads) == len(WORKLOADS) else []
    report["load_average_at_end"] = load_average()
    report["wall_seconds"] = round(time.monotonic() - started, 1)
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    import table  # bench/table.py, beside this file

    markdown = args.out.with_suffix(".md")
    markdown.write_text(table.render(report) + "\n" + table.render_targets(report))

    print()
    print(
        f"machine: {report['machine'].get('Model name', '?')}, "
        f"{report['machine'].get('CPU(s)', '?')} CPUs; load average at start "
        f"{report['load_average_at_start']}, at end {report['load_average_at_end']}"
    )
    print_table(rows)
    if report["targets"]:
        print()
        for check in report["targets"]:
            print(
                f"{'HOLDS' if check['holds'] else 'FAILS':<6} {check['vehicle']:<15} "
                f"{check['target']}: {check['value']}"
            )
    for path in (args.out, markdown):
        print(f"wrote {path.relative_to(REPO) if path.is_relative_to(REPO) else path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
