"""brace.paper writes the same study as `brace paper`: every number of data/paper-tables.json
bitwise equal (wall-clock timings aside), the same report.md, the same figure files."""

import json
import math
import re
import struct

import pytest

import brace
from conftest import ROOT

SCENARIOS = ROOT / "scenarios" / "paper"
TIMINGS = {"wall_time_s", "sim_s"}


def numbers_equal(a, b, where=""):
    """Every number bitwise equal, keys and shapes alike; timing keys skipped."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), where
        for k in a:
            if k not in TIMINGS:
                numbers_equal(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (p, q) in enumerate(zip(a, b)):
            numbers_equal(p, q, f"{where}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} against {b!r}"
    else:
        assert a == b, f"{where}: {a!r} against {b!r}"


def without_timings(text):
    return [re.sub(r"\d+(\.\d+)? s\b", "<t> s", l) if ("wall time" in l or "threads in" in l) else l for l in text.splitlines()]


@pytest.fixture(scope="module")
def both(cli, tmp_path_factory):
    py, sh = tmp_path_factory.mktemp("py-paper"), tmp_path_factory.mktemp("cli-paper")
    brace.paper(py, scenarios=SCENARIOS)
    cli("paper", "--out", sh, env={"BRACE_SCENARIOS": str(SCENARIOS)})
    return py, sh


def test_the_tables_equal_the_cli(both):
    py, sh = both
    a = json.loads((py / "data" / "paper-tables.json").read_text())
    b = json.loads((sh / "data" / "paper-tables.json").read_text())
    assert a["runs"] == b["runs"] and a["failed_runs"] == [] and len(a["tables"]) > 10
    numbers_equal(a, b)
    # Something real was compared: the claims table, and 97 runs with a finite efficiency each.
    assert "claims" in a["tables"]
    rows = a["tables"]["runs"]["rows"]
    assert len(rows) == a["runs"] and all(math.isfinite(r["eta"]) and r["eta"] > 0 for r in rows)


def test_the_report_and_files_equal_the_cli(both):
    py, sh = both
    assert without_timings((py / "report.md").read_text()) == without_timings((sh / "report.md").read_text())
    files = sorted(p.relative_to(py) for p in py.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(sh) for p in sh.rglob("*") if p.is_file())
    for rel in files:
        if rel.suffix in (".png", ".svg", ".gif"):
            assert (py / rel).read_bytes() == (sh / rel).read_bytes(), rel


def test_errors_raise_by_type(tmp_path):
    with pytest.raises(ValueError, match="sec4.1-braced.toml"):
        brace.paper(tmp_path / "out", scenarios=tmp_path)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError, match="creating"):
        brace.paper(blocker / "out", scenarios=SCENARIOS)
