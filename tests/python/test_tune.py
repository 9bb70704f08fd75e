"""tune against `guppy tune` on the same input: from the Guppy team's own gains (which fail
most scenarios, as in crates/guppy/tests/tune_cli.rs) a short search must find the same gains,
write the same file and print the same table and evaluations. On the model alone: with a set
the search first screens on the model for 100 evaluations (minutes even from gains that
pass), which crates/guppy/tests/tune_cli.rs runs; both share guppy_lab::tune::plan."""

import re

import pytest

import guppy_control as gc
from conftest import CONFIG, run_cli

# The team's gains: velocity P only, pose P and D.
TEAM_GAINS = {
    "pid_gains_vel_linear": "[20000.0, 0.0, 0.0]",
    "pid_gains_vel_angular": "[1000.0, 0.0, 0.0]",
    "pid_gains_pose_linear": "[300.0, 0.0, 12.0]",
    "pid_gains_pose_angular": "[100.0, 0.0, 10.0]",
}


@pytest.fixture
def team_params(tmp_path):
    """config/guppy.yaml with the team's gains on the four PID lines."""
    lines, replaced = [], 0
    for line in (CONFIG / "guppy.yaml").read_text().splitlines():
        key = line.strip().split(":", 1)[0]
        if key in TEAM_GAINS:
            indent = line[: len(line) - len(line.lstrip())]
            line = f"{indent}{key}: {TEAM_GAINS[key]}"
            replaced += 1
        lines.append(line)
    assert replaced == 4
    path = tmp_path / "team.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def cli_tune(params, out, flags):
    """`guppy tune` (exit status 0, or 1 when the gains still fail): status, stdout, stderr."""
    result = run_cli(["tune", "--params", str(params), "--out", str(out), *flags], check=False)
    assert result.returncode in (0, 1), result.stderr
    return result.returncode, result.stdout, result.stderr


def table_lines(tuning):
    """The rows as `guppy tune` prints them."""
    return [
        f"{r['scenario']:<13} {r['metric']:<34} {r['threshold']:>13} {r['with_margin']:>13} "
        f"{r['before']:>11.4f} {r['before_verdict']:<4} {r['after']:>11.4f} {r['after_verdict']:<4}"
        for r in tuning.table
    ]


def parsed_value(text):
    """A `ros2 param set` value: a double or a list of doubles."""
    text = text.strip()
    if text.startswith("["):
        return [float(x) for x in text.strip("[]").split(",")]
    return float(text)


def check_same_as_cli(tuning, status, stdout, stderr, out):
    # The same file, byte for byte: the same gains, rounded as written.
    assert tuning.text == out.read_text()
    assert tuning.changed, "the search changed the team's gains"
    # Every rewritten gain as the command prints it for a running node, bit for bit.
    printed = [l for l in stdout.splitlines() if l.startswith("ros2 param set ")]
    assert tuning.param_set == printed
    for line in printed:
        name, value = re.match(r'ros2 param set /\S+ (\S+) "(.*)"$', line).groups()
        assert tuning.gains[name] == parsed_value(value), name
    # The table, every row.
    assert "\n".join(table_lines(tuning)) in stdout
    # The same evaluations, in order, with the same scores.
    # (after the first line, "tuning FILE on VEHICLE: ...", which warnings may come before)
    lines = stderr.splitlines()
    header = next(k for k, l in enumerate(lines) if l.startswith("tuning "))
    # (and before its last, the error when the tuned gains still fail: exit status 1)
    assert tuning.passes == (status == 0)
    failed = ["error: the tuned gains still fail a threshold (see the table)"]
    assert tuning.steps + ([] if tuning.passes else failed) == lines[header + 1 :]
    assert f": {tuning.objective} per evaluation" in lines[header]
    summary = re.search(r"with the margin on (\d+); (\d+) evaluations, (\d+) model runs", stdout)
    assert summary, stdout
    assert (tuning.passed_with_margin, tuning.evaluations, tuning.runs) == tuple(
        int(x) for x in summary.groups()
    )


def test_single_model_tune_is_guppy_tune(tmp_path, team_params):
    out = tmp_path / "tuned.yaml"
    status, stdout, stderr = cli_tune(
        team_params, out, ["--vehicle", "guppy", "--single-model", "--seeds", "1", "--budget", "4"]
    )
    tuning = gc.tune(team_params, vehicle="guppy", single_model=True, seeds=1, budget=4)
    check_same_as_cli(tuning, status, stdout, stderr, out)
    assert tuning.evaluations == 4
    assert tuning.set_table is None and tuning.set_models is None
    assert tuning.start_gains["pid_gains_vel_linear"] == [20000.0, 0.0, 0.0]
    assert tuning.gains["pid_gains_vel_linear"] != tuning.start_gains["pid_gains_vel_linear"]
    # The tuned text is a params file the package reads back with the tuned gains.
    written = tmp_path / "from_python.yaml"
    written.write_text(tuning.text)
    gc.Params.from_file(written)


@pytest.mark.parametrize(
    "option, kwargs",
    [
        ("seeds", {"seeds": 0}),
        ("robust", {"robust": 0}),
        ("budget", {"budget": 0}),
        ("margin", {"margin": 1.5}),
        ("threads", {"threads": 0}),
    ],
)
def test_options_out_of_range_are_input_errors(option, kwargs):
    with pytest.raises(gc.InputError) as caught:
        gc.tune(CONFIG / "guppy.yaml", **kwargs)
    assert caught.value.parameter == option
    assert caught.value.value == str(next(iter(kwargs.values())))
    assert caught.value.rule.startswith("must be")


def test_input_files_errors(tmp_path):
    with pytest.raises(gc.ParamsFileError):
        gc.tune(tmp_path / "missing.yaml")
    with pytest.raises(gc.Error):
        gc.tune(CONFIG / "guppy.yaml", model=tmp_path / "missing.yaml")
    with pytest.raises(gc.InputError) as caught:
        gc.tune(CONFIG / "guppy.yaml", vehicle="no_such_vehicle")
    assert caught.value.parameter == "vehicle"
