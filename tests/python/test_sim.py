"""The simulator against `guppy sim`: open-loop runs bit for bit with --open-loop, the
closed-loop scenarios' metrics equal to --json's; the GIL released while they run."""

import json
import threading
import time

import numpy as np
import pytest

import guppy_control as gc
from conftest import CONFIG, run_cli


def cli_open_loop(times, forces, vehicle):
    motors = forces.shape[1]
    header = ",".join(["t"] + [f"f{m}" for m in range(motors)])
    rows = [",".join(repr(float(x)) for x in [t, *f]) for t, f in zip(times, forces)]
    out = run_cli(["sim", "--vehicle", vehicle, "--open-loop", "-"], header + "\n" + "\n".join(rows) + "\n").stdout
    lines = out.splitlines()
    assert lines[0] == "t,x,y,z,qx,qy,qz,qw,u,v,w,p,q,r"
    return np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


@pytest.mark.parametrize("vehicle, motors", [("guppy", 8), ("bluerov2_heavy", 8)])
def test_open_loop_is_the_cli_bit_for_bit(vehicle, motors):
    rng = np.random.default_rng(11)
    times = np.cumsum(rng.uniform(0.05, 0.3, size=40))
    forces = rng.normal(size=(40, motors)) * 8.0
    got = gc.open_loop(times, forces, vehicle=vehicle)
    assert got.shape == (40, 14)
    assert np.array_equal(got, cli_open_loop(times, forces, vehicle))
    assert np.any(got[-1, 1:4] != 0.0)


def test_open_loop_errors():
    with pytest.raises(gc.SimulationError) as caught:
        gc.open_loop(np.array([0.0, 1.0]), np.zeros((2, 3)))
    assert "line" in caught.value.parameter
    with pytest.raises(gc.SimulationError) as caught:
        gc.open_loop(np.array([1.0, 0.5]), np.zeros((2, 8)))
    assert caught.value.rule
    with pytest.raises(gc.InputError):
        gc.open_loop(np.array([0.0]), np.zeros((1, 8)), vehicle="submarine")


def test_simulator_steps_with_given_forces():
    sim = gc.Simulator("guppy", seed=3)
    assert sim.motor_count == 8 and sim.dt > 0
    start = sim.state
    assert start.shape == (13,) and start[6] == 1.0
    sim.set_motor_forces(np.array([20.0, 20.0, -20.0, -20.0, 0, 0, 0, 0]))
    steps = int(round(2.0 / sim.dt))
    sim.step(steps)
    assert sim.time == pytest.approx(2.0, abs=sim.dt)
    assert np.all(np.abs(sim.applied_thrust[:4]) > 5.0)
    # Motors 0-3 at +-45 deg, pushed as Guppy's surge: the vehicle moves forward (body x).
    assert sim.state[7] > 0.05
    with pytest.raises(gc.SimulationError) as caught:
        sim.set_motor_forces(np.zeros(3))
    assert caught.value.value == "3"


def test_model_file_is_the_builtin(tmp_path):
    model = CONFIG / "sim" / "guppy.yaml"
    a, b = gc.Simulator(model=model, seed=1), gc.Simulator("guppy", seed=1)
    for sim in (a, b):
        sim.set_motor_forces(np.full(8, 5.0))
        sim.step(500)
    assert a.state.tolist() == b.state.tolist()
    bad = tmp_path / "bad.yaml"
    bad.write_text("guppy_sim: [\n")
    with pytest.raises(gc.ParamsFileError):
        gc.Simulator(model=bad)


def cli_scenarios(args, tmp_path):
    result = run_cli(["sim", *args, "--json", "--report", str(tmp_path / "report")], check=False)
    assert result.returncode in (0, 1), result.stderr
    return json.loads(result.stdout)


def test_run_scenarios_is_guppy_sim_json(tmp_path):
    got = gc.run_scenarios(scenarios=["hold", "steps"], seed=5)
    expected = cli_scenarios(["--scenario", "hold", "--seed", "5"], tmp_path)
    expected_steps = cli_scenarios(["--scenario", "steps", "--seed", "5"], tmp_path)
    assert got["scenarios"][0] == expected["scenarios"][0]
    assert got["scenarios"][1] == expected_steps["scenarios"][0]
    assert [s["name"] for s in got["scenarios"]] == ["hold", "steps"]
    assert got["pass"] == (expected["pass"] and expected_steps["pass"])


def test_run_scenarios_with_params_and_model(tmp_path):
    params = gc.Params.from_file(CONFIG / "bluerov2_heavy.yaml")
    model = CONFIG / "sim" / "bluerov2_heavy.yaml"
    got = gc.run_scenarios(model=model, params=params, scenarios=["hold"], seed=2)
    args = ["--model", str(model), "--params", str(CONFIG / "bluerov2_heavy.yaml"), "--scenario", "hold", "--seed", "2"]
    assert got == cli_scenarios(args, tmp_path)
    with pytest.raises(gc.InputError) as caught:
        gc.run_scenarios(scenarios=["swim"])
    assert caught.value.parameter == "scenario" and "hold" in caught.value.rule


def progress_during(call):
    """Runs `call` while a Python thread counts; returns the thread's time stamps that fall in
    the middle half of the call."""
    stamps, stop = [], threading.Event()

    def count():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 200 == 0:
                stamps.append(time.monotonic())

    worker = threading.Thread(target=count)
    worker.start()
    time.sleep(0.05)
    start = time.monotonic()
    call()
    end = time.monotonic()
    stop.set()
    worker.join()
    quarter = (end - start) / 4
    return [s for s in stamps if start + quarter < s < end - quarter]


def test_the_gil_is_released_while_scenarios_run():
    # With the GIL held the counting thread could not run at all inside the call (it is a
    # single Rust call of over a second); released, it counts throughout.
    assert len(progress_during(lambda: gc.run_scenarios(scenarios=["hold"]))) > 20


def test_the_gil_is_released_while_solve_many_and_step_run():
    allocator = gc.Allocator(gc.Params.builtin("guppy"))
    wrenches = np.random.default_rng(0).normal(size=(300_000, 6)) * 100
    assert len(progress_during(lambda: allocator.solve_many(wrenches))) > 5
    sim = gc.Simulator()
    assert len(progress_during(lambda: sim.step(200_000))) > 5


def test_robust_is_guppy_sim_robust_json(tmp_path):
    got = gc.robust(3, scenarios=["hold"], seed=4, threads=2)
    expected = cli_scenarios(["--robust", "3", "--scenario", "hold", "--seed", "4"], tmp_path)
    assert got == expected
    assert gc.robust(3, scenarios=["hold"], seed=4, threads=1) == got
