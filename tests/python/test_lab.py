"""analyze and identify against `guppy analyze --json` and `guppy identify` on recordings that
`guppy sim --record` makes."""

import json

import pytest

import guppy_control as gc
from conftest import CONFIG, run_cli


def record(tmp_path_factory, scenario):
    directory = tmp_path_factory.mktemp(scenario)
    path = directory / f"{scenario}.mcap"
    run_cli(["sim", "--scenario", scenario, "--record", str(path), "--report", str(directory / "report")])
    return path


@pytest.fixture(scope="module")
def steps_recording(tmp_path_factory):
    return record(tmp_path_factory, "steps")


@pytest.fixture(scope="module")
def excite_recording(tmp_path_factory):
    return record(tmp_path_factory, "excite")


def test_analyze_is_guppy_analyze_json(steps_recording):
    expected = json.loads(run_cli(["analyze", str(steps_recording), "--json"]).stdout)
    assert gc.analyze(steps_recording) == expected
    params = gc.Params.from_file(CONFIG / "guppy.yaml")
    with_params = run_cli(["analyze", str(steps_recording), "--json", "--params", str(CONFIG / "guppy.yaml")])
    assert gc.analyze(steps_recording, params=params) == json.loads(with_params.stdout)
    assert expected  # the recording was analysed into something


def test_analyze_errors(tmp_path, steps_recording):
    with pytest.raises(gc.Error) as caught:
        gc.analyze(tmp_path / "missing.mcap")
    assert caught.value.rule
    with pytest.raises(gc.Error) as caught:
        gc.analyze(steps_recording, odom_topic="/no/such/topic")
    assert "/no/such/topic" in str(caught.value)


def test_identify_is_guppy_identify(tmp_path, excite_recording):
    out, report = tmp_path / "model.yaml", tmp_path / "report"
    params_file = CONFIG / "guppy.yaml"
    run_cli(["identify", str(excite_recording), "--params", str(params_file), "--out", str(out), "--report", str(report)])
    got = gc.identify(excite_recording, gc.Params.from_file(params_file))
    assert got["report"] == json.loads((report / "identify.json").read_text())
    model_lines = [l for l in out.read_text().splitlines() if not l.startswith("#")]
    assert [l for l in got["model"].splitlines() if not l.startswith("#")] == model_lines
    sigma = json.loads(out.with_name("model.uncertainty.json").read_text())
    assert got["uncertainty"] == sigma
    # The model it wrote runs in the simulator.
    path = tmp_path / "identified.yaml"
    path.write_text(got["model"])
    gc.Simulator(model=path).step(10)
