"""Scenario.run against `brace run --json`: the summary exactly, the time series exactly; the
overrides of Scenario.set; every error path."""

import csv
import math

import numpy as np
import pytest

import brace
from conftest import ROOT, SCENARIO


def cli_run(cli, tmp_path, scenario, *sets, extra=()):
    args = ["run", scenario, "--json", "--no-plots", "--out", tmp_path / "run", *extra]
    for s in sets:
        args += ["--set", s]
    return cli.json(*args)


@pytest.mark.parametrize(
    "overrides,cli_sets",
    [
        ({"duration": 3.0}, ["duration=3.0"]),
        ({}, []),
        ({"duration": 4.0, "brace.x": 0.6, "controller.reading": "nominal"}, ["duration=4.0", "brace.x=0.6", "controller.reading=nominal"]),
        ({"duration": 3.0, "contact.enabled": False}, ["duration=3.0", "contact.enabled=false"]),
        ({"duration": 3.0, "integrator": {"method": "rk4", "step": 0.01}}, ["duration=3.0", 'integrator={method = "rk4", step = 0.01}']),
    ],
)
def test_the_summary_equals_the_cli(cli, tmp_path, overrides, cli_sets):
    s = brace.Scenario.from_file(SCENARIO)
    for k, v in overrides.items():
        s.set(k, v)
    r = s.run()
    want = cli_run(cli, tmp_path, SCENARIO, *cli_sets)
    assert r.summary == want
    assert r.summary["scenario"]["source"] == str(SCENARIO)
    assert r.run_time > 0


def test_the_timeseries_equals_timeseries_csv(cli, tmp_path):
    s = brace.Scenario.from_file(SCENARIO)
    s.set("duration", 3.0)
    r = s.run()
    cli_run(cli, tmp_path, SCENARIO, "duration=3.0")
    with open(tmp_path / "run" / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert r.columns == header
    table = np.array([[float(x) for x in row] for row in body])
    # pandas' names for repeated columns: elbow_x, ..., elbow_x.1
    seen = {}
    names = []
    for h in header:
        names.append(h if h not in seen else f"{h}.{seen[h]}")
        seen[h] = seen.get(h, 0) + 1
    assert list(r.timeseries) == names
    for k, name in enumerate(names):
        col = r.timeseries[name]
        assert col.dtype == np.float64 and col.shape == (len(body),)
        assert np.array_equal(col, table[:, k], equal_nan=True), name
    assert r.timeseries["t"][-1] == pytest.approx(3.0)


def test_set_replaces_keeps_order_and_copy_is_independent():
    s = brace.Scenario.from_file(SCENARIO)
    s.set("duration", 3.0)
    s.set("brace.x", 0.6)
    s.set("duration", 2)
    assert s.overrides == [("brace.x", "0.6"), ("duration", "2")]
    c = s.copy()
    c.set("path.radius", 0.2)
    assert s.overrides == [("brace.x", "0.6"), ("duration", "2")]
    assert c.overrides[-1] == ("path.radius", "0.2")
    s.set("path.center", np.array([0.95, 0.5, 0.0]))
    assert s.overrides[-1] == ("path.center", "[0.95, 0.5, 0.0]")
    s.set("contact.enabled", np.bool_(True))
    assert s.overrides[-1] == ("contact.enabled", "true")
    assert s.name == "sec4.3-middle-r0.25" and s.braced and s.q0.shape == (4,)


def test_errors_raise_value_error_and_keep_the_scenario(cli, tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        brace.Scenario.from_file(tmp_path / "missing.toml")
    s = brace.Scenario.from_file(SCENARIO)
    s.set("duration", 3.0)
    with pytest.raises(ValueError) as e:
        s.set("brace.y", 0.6)
    assert str(e.value) == cli.error("run", SCENARIO, "--no-plots", "--out", tmp_path / "x", "--set", "brace.y=0.6")
    assert "unknown field `brace.y`: did you mean `brace.x`?" in str(e.value)
    with pytest.raises(ValueError) as e:
        s.set("brace.x", 2.0)  # out of the braced links' reach
    assert str(e.value) == cli.error("run", SCENARIO, "--no-plots", "--out", tmp_path / "x", "--set", "brace.x=2.0")
    assert "beyond the reach" in str(e.value)
    with pytest.raises(ValueError, match="brace.x"):
        s.set("brace.x", math.nan)
    with pytest.raises(ValueError, match="duration"):
        s.set("duration", -1.0)
    with pytest.raises(ValueError, match="invalid type"):
        s.set("contact.mu", "lots")
    with pytest.raises(ValueError, match="dotted key"):
        s.set("brace..x", 0.5)
    with pytest.raises(ValueError, match="cannot be written"):
        s.set("brace.x", object())
    assert s.overrides == [("duration", "3.0")]  # unchanged by the failures
    assert s.run().summary["integrator"]["steps"] > 0


def test_a_simulation_that_blows_up_raises_runtime_error(cli, tmp_path):
    s = brace.Scenario.from_file(SCENARIO)
    s.set("integrator", {"method": "rk4", "step": 0.2})
    with pytest.raises(RuntimeError) as e:
        s.run()
    assert "the state is not finite" in str(e.value)
    want = cli.error("run", SCENARIO, "--no-plots", "--out", tmp_path / "x", "--set", 'integrator={method="rk4",step=0.2}')
    assert str(e.value) == want


def test_robot_paths_are_relative_to_the_scenario(tmp_path):
    text = SCENARIO.read_text().replace('robot = "../robots/paper-4link.toml"', f'robot = "{ROOT}/scenarios/robots/paper-4link.urdf"')
    p = tmp_path / "urdf.toml"
    p.write_text(text)
    s = brace.Scenario.from_file(p)
    s.set("duration", 1.0)
    assert s.run().summary["scenario"]["robot"].endswith("paper-4link.urdf")


# Errors raise by the kind of the library's typed error, not by their message: one case per kind.


def test_bad_input_raises_input_error_by_type():
    s = brace.Scenario.from_file(SCENARIO)
    with pytest.raises(brace.InputError) as e:
        s.set("brace.y", 0.6)
    assert isinstance(e.value, ValueError) and not isinstance(e.value, OSError)
    assert (e.value.kind, e.value.variant) == ("input", "Value")
    with pytest.raises(brace.InputError) as e:
        s.set("brace..x", 0.5)
    assert (e.value.kind, e.value.variant) == ("input", "Key")
    with pytest.raises(brace.InputError) as e:
        brace.Robot.from_file(ROOT / "scenarios" / "robots" / "paper-4link.toml").dynamics([0.0])
    assert (e.value.kind, e.value.variant) == ("input", "Length")


def test_a_failed_simulation_raises_simulation_error_by_type():
    s = brace.Scenario.from_file(SCENARIO)
    s.set("integrator", {"method": "rk4", "step": 0.2})
    with pytest.raises(brace.SimulationError) as e:
        s.run()
    assert isinstance(e.value, RuntimeError) and not isinstance(e.value, ValueError)
    assert (e.value.kind, e.value.variant) == ("numerical", "NotFinite")


def test_an_unreadable_file_raises_file_error_by_type(tmp_path):
    with pytest.raises(brace.FileError) as e:
        brace.Scenario.from_file(tmp_path / "missing.toml")
    # An OSError, and still the ValueError (InputError) it always was.
    assert isinstance(e.value, OSError) and isinstance(e.value, brace.InputError) and isinstance(e.value, ValueError)
    assert (e.value.kind, e.value.variant) == ("io", "Read")
    with pytest.raises(brace.FileError) as e:
        brace.Robot.from_file(tmp_path / "missing.toml")
    assert (e.value.kind, e.value.variant) == ("io", "Io")


def test_set_converts_values_directly_as_the_text_would_read():
    # The value converted from the Python object equals the one its --set text parses to.
    a = brace.Scenario.from_file(SCENARIO)
    b = brace.Scenario.from_file(SCENARIO)
    for key, value, text in [("brace.x", 0.6, "0.6"), ("duration", 3, "3"), ("contact.enabled", True, "true"), ("path.center", [0.95, 0.5, 0.0], "[0.95, 0.5, 0.0]"), ("controller.reading", "nominal", "nominal")]:
        a.set(key, value)
        b.set(key, text)
        assert a.overrides[-1] == (key, text)
    assert np.array_equal(a.q0, b.q0)
