"""Allocator.solve and solve_many against `guppy alloc` on the same wrenches, bit for bit."""

import numpy as np
import pytest

import guppy_control as gc
from conftest import CONFIG, json_lines, run_cli


def wrenches(seed, n=200):
    """Wrenches from small (nothing saturates) to far beyond reach (most saturate)."""
    rng = np.random.default_rng(seed)
    scale = np.array([60.0, 60.0, 120.0, 10.0, 10.0, 15.0])
    return rng.normal(size=(n, 6)) * scale * rng.uniform(0.05, 4.0, size=(n, 1))


def cli_answers(params_file, rows):
    stdin = "".join(" ".join(repr(float(x)) for x in row) + "\n" for row in rows)
    return json_lines(run_cli(["alloc", "--params", str(params_file), "--format", "json"], stdin).stdout)


def test_solve_in_order_is_the_cli_bit_for_bit(params_file):
    rows = wrenches(1)
    cli = cli_answers(params_file, rows)
    allocator = gc.Allocator(gc.Params.from_file(params_file))
    statuses = set()
    saturating = 0
    for row, expected in zip(rows, cli):
        got = allocator.solve(row)
        assert got.thrust.tolist() == expected["thrust"]
        assert got.achieved.tolist() == expected["achieved"]
        assert got.residual.tolist() == expected["residual"]
        assert np.flatnonzero(got.saturated).tolist() == expected["saturated"]
        assert got.iterations == expected["iterations"]
        assert got.status == expected["status"]
        statuses.add(got.status)
        saturating += bool(expected["saturated"])
    assert len(cli) == len(rows)
    # The set covers both regimes: free and saturated solves.
    assert 20 < saturating < len(rows) - 20, saturating
    assert "optimal" in statuses


def test_solve_many_is_the_cli_bit_for_bit(params_file):
    rows = wrenches(2)
    cli = cli_answers(params_file, rows)
    got = gc.Allocator(gc.Params.from_file(params_file)).solve_many(rows)
    n, motors = len(rows), len(cli[0]["thrust"])
    assert got.thrust.shape == (n, motors) and got.achieved.shape == (n, 6)
    assert got.thrust.tolist() == [c["thrust"] for c in cli]
    assert got.achieved.tolist() == [c["achieved"] for c in cli]
    assert got.residual.tolist() == [c["residual"] for c in cli]
    assert [np.flatnonzero(s).tolist() for s in got.saturated] == [c["saturated"] for c in cli]
    assert got.iterations.tolist() == [c["iterations"] for c in cli]
    assert got.status == [c["status"] for c in cli]


def test_csv_output_17_digits_matches(params_file):
    rows = wrenches(3, n=50)
    stdin = "".join(" ".join(repr(float(x)) for x in row) + "\n" for row in rows)
    text = run_cli(["alloc", "--params", str(params_file)], stdin).stdout
    cli = np.array([[float(x) for x in line.split(",")] for line in text.splitlines()])
    got = gc.Allocator(gc.Params.from_file(params_file)).solve_many(rows).thrust
    assert np.array_equal(got, cli)


def test_warm_start_is_kept_between_calls_and_reset_on_request():
    params = gc.Params.builtin("guppy")
    rows = wrenches(4, n=60)
    batch = gc.Allocator(params).solve_many(rows)
    allocator = gc.Allocator(params)
    first = allocator.solve_many(rows[:30])
    second = allocator.solve_many(rows[30:])
    assert np.array_equal(np.vstack([first.thrust, second.thrust]), batch.thrust)
    allocator.reset_warm_start()
    cold = gc.Allocator(params).solve(rows[0])
    assert allocator.solve(rows[0]).thrust.tolist() == cold.thrust.tolist()


def test_disabled_motors_are_held_at_zero(tmp_path):
    text = (CONFIG / "guppy.yaml").read_text()
    assert "disabled_motors: []" in text
    path = tmp_path / "disabled.yaml"
    path.write_text(text.replace("disabled_motors: []", "disabled_motors: [2]"))
    rows = wrenches(5, n=40)
    cli = cli_answers(path, rows)
    got = gc.Allocator(gc.Params.from_file(path)).solve_many(rows)
    assert got.thrust.tolist() == [c["thrust"] for c in cli]
    assert np.all(got.thrust[:, 2] == 0.0)
    assert gc.Params.from_file(path).disabled_motors == [2]


def test_bounds_and_inputs():
    allocator = gc.Allocator(gc.Params.builtin("guppy"))
    assert allocator.motor_count == 8
    assert allocator.lower_bounds.shape == (8,) and np.all(allocator.lower_bounds < 0)
    assert allocator.solve([1.0, 0, 0, 0, 0, 0]).thrust.shape == (8,)
    nan = allocator.solve([float("nan"), 0, 0, 0, 0, 0])
    assert nan.status == "invalid_input" and np.all(np.isfinite(nan.thrust))
    with pytest.raises(gc.InputError) as error:
        allocator.solve([1.0, 2.0])
    assert error.value.parameter == "wrench"
    with pytest.raises(gc.InputError) as error:
        allocator.solve_many(np.zeros((3, 5)))
    assert error.value.parameter == "wrenches" and "(3, 5)" in error.value.value
    assert isinstance(error.value, gc.Error)
