"""A surge step response of Guppy, notebook style: the controller against the simulated
vehicle in closed loop, plotted with matplotlib.

    python python/examples/step_response.py [OUT.png]

Each control period (the params' dt) the controller reads the simulator's true state
(position and orientation in the odometry frame ENU, twist in body FLU) and its thrusts are
set on the simulated thrusters, which follow with their lag.
"""

import sys

import numpy as np

import guppy_control as gc


def step_response(seconds=6.0, step_at=1.0, surge=0.3, vehicle="guppy"):
    """Times (s), surge velocity u (m/s) and the command, per control period."""
    params = gc.Params.builtin(vehicle)
    controller = gc.Controller(params)
    sim = gc.Simulator(vehicle, seed=1)
    steps_per_tick = max(1, round(params.dt / sim.dt))
    times, surge_speed, command = [], [], []
    while sim.time < seconds:
        state = sim.state
        cmd = [surge if sim.time >= step_at else 0.0, 0, 0, 0, 0, 0]
        tick = controller.tick(params.dt, cmd, state[0:3], state[3:7], state[7:13])
        sim.set_motor_forces(tick.thrust)
        sim.step(steps_per_tick)
        times.append(sim.time)
        surge_speed.append(state[7])
        command.append(cmd[0])
    return np.array(times), np.array(surge_speed), np.array(command)


def main():
    import matplotlib.pyplot as plt

    out = sys.argv[1] if len(sys.argv) > 1 else "step_response.png"
    t, u, command = step_response()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, command, "--", label="command u (m/s)")
    ax.plot(t, u, label="surge u (m/s), body FLU")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("m/s")
    ax.set_title("Guppy surge step, guppy_control.Controller on guppy_control.Simulator")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"final surge {u[-1]:.3f} m/s for a {command[-1]:.3f} m/s command; plot: {out}")


if __name__ == "__main__":
    main()
