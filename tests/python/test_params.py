"""Params: the same reader and validation as the node and `guppy check`; errors with the Rust
error's fields (parameter, value, rule) and its message."""

import numpy as np
import pytest

import guppy_control as gc
from conftest import CONFIG, run_cli


def test_file_and_builtin_agree(params_file):
    from_file = gc.Params.from_file(params_file)
    builtin = gc.Params.builtin(params_file.stem)
    a, b = gc.Allocator(from_file), gc.Allocator(builtin)
    assert np.array_equal(a.upper_bounds, b.upper_bounds)
    w = [20.0, -5.0, 30.0, 1.0, 0.5, -2.0]
    assert a.solve(w).thrust.tolist() == b.solve(w).thrust.tolist()
    assert from_file.motor_count == builtin.motor_count
    assert from_file.dt > 0 and from_file.supply_voltage >= 10.0


def guppy_dict():
    """Guppy's parameters as a dict, written by hand from config/guppy.yaml's geometry."""
    return {
        "motor_coefficients": np.eye(6, 8).ravel().tolist(),
        "motor_lower_bounds": [-40.0] * 8,
        "motor_upper_bounds": [50] * 8,  # ints where doubles are expected are accepted
        "robot_mass": 35,
    }


def test_from_dict_validates_like_a_file(tmp_path):
    d = guppy_dict()
    params = gc.Params.from_dict(d)
    assert params.motor_count == 8
    path = tmp_path / "p.yaml"
    lines = ["control_chassis:", "  ros__parameters:"]
    for name, value in d.items():
        lines.append(f"    {name}: {value!r}")
    path.write_text("\n".join(lines) + "\n")
    from_file = gc.Params.from_file(path)
    w = np.array([10.0, 0, 20, 0, 0, 0])
    assert (
        gc.Allocator(params).solve(w).thrust.tolist()
        == gc.Allocator(from_file).solve(w).thrust.tolist()
    )
    stdin = "10 0 20 0 0 0\n"
    cli = run_cli(["alloc", "--params", str(path)], stdin).stdout.strip().split(",")
    assert [float(x) for x in cli] == gc.Allocator(params).solve(w).thrust.tolist()


def test_nested_dicts_flatten_and_unknown_names_warn():
    d = guppy_dict()
    d["robot_mas"] = 3.0
    d["some"] = {"group": {"value": 1.0}}
    warnings = gc.Params.from_dict(d).warnings
    assert any("robot_mas" in w and "robot_mass" in w for w in warnings), warnings
    assert any("some.group.value" in w for w in warnings), warnings


def cli_error(path):
    result = run_cli(["check", "--params", str(path)], check=False)
    assert result.returncode == 2, result.stderr
    return result.stderr


@pytest.mark.parametrize(
    "replace, parameter, value, rule_part",
    [
        ("robot_mass: 35.0", "robot_mass", "-1.0", "robot_mass: -1.0"),
        ("thrust_regularization: 0.1", "thrust_regularization", "-0.5", "thrust_regularization: -0.5"),
        ("robot_mass: 35.0", "robot_mass", '"heavy"', 'robot_mass: "heavy"'),
    ],
)
def test_params_errors_carry_the_fields_and_the_cli_message(tmp_path, replace, parameter, value, rule_part):
    text = (CONFIG / "guppy.yaml").read_text()
    assert replace in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(replace, rule_part))
    with pytest.raises(gc.ParamsError) as caught:
        gc.Params.from_file(path)
    error = caught.value
    assert isinstance(error, gc.Error)
    assert error.parameter == parameter
    assert error.value.strip('"') == value.strip('"')
    assert error.rule
    # The message is the CLI's, word for word.
    assert str(error) in cli_error(path)


def test_dict_errors():
    d = guppy_dict()
    d["motor_lower_bounds"] = [-40.0] * 7
    with pytest.raises(gc.ParamsError) as caught:
        gc.Params.from_dict(d)
    assert caught.value.parameter == "motor_lower_bounds"
    assert caught.value.value == "7"
    assert "8" in caught.value.rule
    d = guppy_dict()
    d["motor_upper_bounds"] = [50.0, float("nan")] + [50.0] * 6
    with pytest.raises(gc.ParamsError) as caught:
        gc.Params.from_dict(d)
    assert caught.value.parameter == "motor_upper_bounds[1]"
    assert caught.value.value == "NaN"
    d = guppy_dict()
    del d["motor_upper_bounds"]
    with pytest.raises(gc.ParamsError) as caught:
        gc.Params.from_dict(d)
    assert caught.value.parameter == "motor_upper_bounds" and caught.value.value is None
    assert "required" in caught.value.rule
    with pytest.raises(gc.InputError) as caught:
        gc.Params.from_dict({"robot_mass": [1.0, "a"]})
    assert caught.value.parameter == "robot_mass"
    with pytest.raises(gc.InputError):
        gc.Params.from_dict({"robot_mass": []})


def test_file_errors(tmp_path):
    with pytest.raises(gc.ParamsFileError) as caught:
        gc.Params.from_file(tmp_path / "missing.yaml")
    assert caught.value.parameter == "path"
    bad = tmp_path / "syntax.yaml"
    bad.write_text("control_chassis: [\n")
    with pytest.raises(gc.ParamsFileError) as caught:
        gc.Params.from_file(bad)
    assert str(caught.value) in cli_error(bad)
    with pytest.raises(gc.ParamsFileError):
        gc.Params.from_file(CONFIG / "guppy.yaml", node_name="other_node")
    with pytest.raises(gc.InputError):
        gc.Params.builtin("no_such_vehicle")
    assert issubclass(gc.ParamsError, gc.Error) and issubclass(gc.Error, Exception)
