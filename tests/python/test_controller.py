"""Controller.tick against `guppy replay` on the same input lines, every term bit for bit; the
T200 curve against the controller's throttles and Blue Robotics' data."""

import csv
import json

import numpy as np
import pytest

import guppy_control as gc
from conftest import CONFIG, json_lines, run_cli


def replay_inputs(seed, n=300):
    """A dive: commands changing every 50 ticks, a drifting pose, a hold request, a disable."""
    rng = np.random.default_rng(seed)
    lines, t = [], 0.0
    position = np.array([0.0, 0.0, -1.0])
    for i in range(n):
        t += 0.001 * rng.uniform(0.8, 1.2)
        if i % 50 == 0:
            cmd = rng.normal(size=6) * [0.3, 0.3, 0.2, 0.3, 0.3, 0.5]
            cmd[rng.integers(6)] = 0.0
        twist = rng.normal(size=6) * 0.05
        position = position + twist[:3] * 0.001
        angle = 0.1 * np.sin(i / 40)
        q = [np.sin(angle / 2) * 0.6, np.sin(angle / 2) * 0.8, 0.0, np.cos(angle / 2)]
        line = {
            "t": t,
            "cmd_vel": cmd.tolist(),
            "position": position.tolist(),
            "orientation": q,
            "twist": twist.tolist(),
        }
        if i == 120:
            line["hold"] = {"type": 1, "position": [0.5, 0.0, -1.5], "orientation": [0, 0, 0, 1]}
        if 200 <= i < 210:
            line["enabled"] = False
        if i == 250:
            line["twist"][0] = 1e9  # out of range: a fault, zero thrust
        lines.append(line)
    return lines


def tick_args(line):
    hold = line.get("hold")
    return dict(
        cmd_vel=line["cmd_vel"],
        position=line["position"],
        orientation=line["orientation"],
        twist=line["twist"],
        enabled=line.get("enabled", True),
        hold=None if hold is None else (hold["type"], hold["position"], hold["orientation"]),
    )


def test_tick_is_guppy_replay_bit_for_bit(params_file):
    params = gc.Params.from_file(params_file)
    lines = replay_inputs(7)
    stdin = "".join(json.dumps(line) + "\n" for line in lines)
    cli = json_lines(run_cli(["replay", "--params", str(params_file)], stdin).stdout)
    assert len(cli) == len(lines)
    controller = gc.Controller(params)
    previous_t = None
    faults = active = 0
    for line, expected in zip(lines, cli):
        dt = params.dt if previous_t is None else line["t"] - previous_t
        previous_t = line["t"]
        tick = controller.tick(dt, **tick_args(line))
        for term in ["wrench", "velocity", "drag", "restoring", "hold", "thrust", "throttle", "achieved"]:
            assert getattr(tick, term).tolist() == expected[term], term
        assert np.flatnonzero(tick.saturated).tolist() == expected["saturated"]
        assert tick.locked.tolist() == expected["locked"]
        assert tick.fault == expected["fault"]
        faults += tick.fault is not None
        active += tick.active
    assert faults == 1
    assert 250 < active < 300
    assert any(any(e["locked"]) for e in cli), "the hold request locks axes"


def test_tick_rejects_a_bad_hold_request():
    controller = gc.Controller(gc.Params.builtin("guppy"))
    args = dict(cmd_vel=[0.0] * 6, position=[0, 0, -1], orientation=[0, 0, 0, 1], twist=[0.0] * 6)
    with pytest.raises(gc.InputError) as caught:
        controller.tick(0.001, **args, hold=(9, [0, 0, 0], [0, 0, 0, 1]))
    assert caught.value.parameter == "hold type" and caught.value.value == "9"
    with pytest.raises(gc.InputError) as caught:
        controller.tick(0.001, **args, hold=(1, [0, 0, 0], [0, 0, 0, 2]))
    assert caught.value.parameter == "hold orientation"
    tick = controller.tick(-1.0, **args)
    assert tick.fault is not None and not tick.active and np.all(tick.thrust == 0.0)


def test_t200_is_the_controllers_throttle_map():
    params = gc.Params.builtin("guppy")
    curve = gc.T200(params.supply_voltage)
    controller = gc.Controller(params)
    tick = controller.tick(
        params.dt, [0.4, 0.1, -0.2, 0, 0, 0.3], [0, 0, -1], [0, 0, 0, 1], [0.0] * 6
    )
    assert np.any(tick.thrust != 0.0)
    assert curve.throttle_from_thrust(tick.thrust).tolist() == tick.throttle.tolist()
    assert [curve.throttle_from_thrust(float(f)) for f in tick.thrust] == tick.throttle.tolist()


def measured(volts):
    """Blue Robotics' T200 points at one measured voltage: (pulse us, thrust N)."""
    with open(CONFIG / "t200_performance.csv") as f:
        rows = [r for r in csv.DictReader(f) if float(r["voltage_v"]) == volts]
    assert rows
    return sorted((float(r["pwm_us"]), float(r["force_kgf"]) * 9.80665) for r in rows)


@pytest.mark.parametrize("volts", [12.0, 16.0, 20.0])
def test_t200_curve_against_the_data(volts):
    curve = gc.T200(volts)
    points = measured(volts)
    assert curve.supply_voltage == volts
    assert curve.max_forward == pytest.approx(max(f for _, f in points), rel=1e-12)
    assert curve.max_reverse == pytest.approx(min(f for _, f in points), rel=1e-12)
    low, high = curve.dead_band_us
    assert low < 1500 < high
    # The curve passes through the data made monotone outward from 1500 us (each side its
    # running maximum in magnitude; 0 N at 1500 us), as docs/control-law.md describes.
    pulses = np.array([p for p, _ in points])
    thrust = np.array([f for _, f in points])
    neutral = int(np.searchsorted(pulses, 1500.0))
    thrust[neutral] = 0.0
    thrust[neutral:] = np.maximum.accumulate(thrust[neutral:])
    thrust[: neutral + 1] = np.minimum.accumulate(thrust[: neutral + 1][::-1])[::-1]
    assert np.allclose(curve.thrust_from_pwm(pulses), thrust, rtol=1e-12, atol=1e-12)
    # The inverse: thrust -> pulse -> thrust, throttle consistent with the pulse.
    thrust = np.linspace(0.9 * curve.max_reverse, 0.9 * curve.max_forward, 41)
    pulse = curve.pwm_from_thrust(thrust)
    assert np.allclose(curve.thrust_from_pwm(pulse), thrust, rtol=1e-9, atol=1e-9)
    throttle = curve.throttle_from_thrust(thrust)
    assert np.allclose(gc.pwm_from_throttle(throttle), pulse, rtol=0, atol=1e-9)
    assert np.allclose(curve.thrust_from_throttle(throttle), thrust, rtol=1e-9, atol=1e-9)
    assert curve.pwm_from_thrust(0.0) == 1500.0 and curve.throttle_from_thrust(0.0) == 0.0
    nonzero = pulse[thrust != 0]
    assert np.all((nonzero < low) | (nonzero > high))


def test_t200_errors():
    with pytest.raises(gc.ThrusterError) as caught:
        gc.T200(24.0)
    assert caught.value.parameter == "supply_voltage" and caught.value.value == "24.0"
    assert "10" in caught.value.rule and "20" in caught.value.rule
    with pytest.raises(gc.InputError):
        gc.T200(16.0).thrust_from_throttle("full")
