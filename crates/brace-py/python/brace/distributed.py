"""brace.distributed: sweeps and the optimiser's grid on a Ray cluster.

    import brace, brace.distributed as bd
    s = brace.Scenario.from_file("scenarios/paper/sec4.3-middle-r0.25.toml")
    t = bd.sweep(s, {"brace.x": "0.45..0.90:46", "path.radius": [0.2, 0.25, 0.3]})
    t.to_pandas(); t.to_polars(); t.to_parquet("sweep.parquet")

The points are cut into batches, one Ray task each (1 CPU); a task runs its batch in Rust with
the GIL released and returns the rows as text. Results stream back as tasks finish (a tqdm bar);
a task whose worker dies is retried (`retries`); with `out=DIR` every finished batch is written
to DIR (a brace sweep folder: `brace sweep ... --out DIR` and `brace merge` read it), and a sweep
started again with the same `out` runs only the points not yet there. The table is the one
`brace.sweep` returns, number for number.

Workers read the scenario and robot files by path: on a cluster of several machines the files
must be at the same path on every node (a shared file system, or Ray's runtime_env working_dir).

Ray is optional: `pip install './crates/brace-py[ray]'` (ray, tqdm, pandas, pyarrow).
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _brace

try:  # Ray is an optional extra.
    import ray
except ImportError:  # pragma: no cover - exercised only without the extra
    ray = None

MISSING_RAY = (
    "brace.distributed needs Ray, an optional extra: pip install './crates/brace-py[ray]' "
    "(from a checkout of brace), or pip install 'ray[default]>=2.9' tqdm pandas pyarrow"
)

# Measured on the build machine (docs/distributed.md: 1.1-2.1 ms on a loaded 2-core machine): a
# Ray task on a local cluster costs about this much beyond its work, scheduling and result
# transfer included; twice the measured figure, for a loaded machine.
TASK_OVERHEAD_S = 0.004
# Every CPU gets this many tasks (load balance at the end of the sweep) ...
TASKS_PER_CPU = 4
# ... and no task runs longer than this (a retried task loses at most this much work; results
# and the progress bar move at least this often).
TASK_SECONDS_CAP = 30.0

__all__ = ["SweepTable", "sweep", "optimize", "default_batch", "overhead_batch", "MISSING_RAY"]


def _require_ray():
    if ray is None:
        raise ImportError(MISSING_RAY)
    return ray


class SweepTable(dict):
    """The columns of a sweep (as `brace.sweep` returns them: parameters, then metrics, each a
    numpy array), with conversions. `stats` says how the sweep ran."""

    stats: Dict[str, Any]

    def __init__(self, columns: Mapping[str, Any], stats: Optional[Dict[str, Any]] = None):
        super().__init__(columns)
        self.stats = dict(stats or {})

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.items()})

    def to_polars(self):
        import polars as pl

        return pl.DataFrame({k: np.asarray(v) for k, v in self.items()})

    def to_arrow(self):
        import pyarrow as pa

        return pa.table({k: pa.array(np.asarray(v)) for k, v in self.items()})

    def to_parquet(self, path) -> None:
        """Write the table as one Parquet file (pyarrow)."""
        import pyarrow.parquet as pq

        pq.write_table(self.to_arrow(), str(path))


def default_batch(total: int, seconds_per_point: float, cpus: int) -> int:
    """Points per task: as many as give every CPU TASKS_PER_CPU tasks (fewest tasks, so the least
    overhead and scheduler load), but no task longer than TASK_SECONDS_CAP; at least 1. The
    overhead TASK_OVERHEAD_S is then under 5 % of a task whenever the sweep is large enough to
    allow it (total >= cpus * TASKS_PER_CPU * overhead_batch(seconds_per_point))."""
    per = max(seconds_per_point, 1e-9)
    fair = math.ceil(total / (max(cpus, 1) * TASKS_PER_CPU))
    cap = max(1, math.floor(TASK_SECONDS_CAP / per))
    return max(1, min(fair, cap))


def overhead_batch(seconds_per_point: float, target: float = 0.05) -> int:
    """The smallest batch whose task overhead is under `target` of its work."""
    return max(1, math.ceil(TASK_OVERHEAD_S / (target * max(seconds_per_point, 1e-9))))


def _run_batch(path: str, overrides, axes, indices: List[int], crash_dir: Optional[str] = None) -> List[str]:
    """One task: the rows of `indices` as row-log lines. `crash_dir` (tests only): on its first
    attempt the worker process exits halfway through the batch."""
    if crash_dir is not None:
        marker = os.path.join(crash_dir, f"crashed-{indices[0]}")
        if not os.path.exists(marker):
            open(marker, "w").close()
            _brace._sweep_batch(path, overrides, axes, indices[: max(1, len(indices) // 2)])
            os._exit(1)
    return _brace._sweep_batch(path, overrides, axes, indices)


def _write_batch(out: str, lines: Sequence[str]) -> None:
    """A finished batch into the sweep folder's points/, atomically (a new log file)."""
    name = f"rows-ray-{os.getpid()}-{time.time_ns()}.jsonl"
    tmp = os.path.join(out, "points", name + ".tmp")
    with open(tmp, "w") as f:
        f.write("".join(line + "\n" for line in lines))
    os.replace(tmp, os.path.join(out, "points", name))


def _connect(address: Optional[str], num_cpus: Optional[int]):
    r = _require_ray()
    if not r.is_initialized():
        kw: Dict[str, Any] = {"include_dashboard": False, "ignore_reinit_error": True, "log_to_driver": False}
        if address is not None:
            kw["address"] = address
        elif num_cpus is not None:
            kw["num_cpus"] = num_cpus
        r.init(**kw)
    return r


def _run(
    path: str,
    overrides: List[Tuple[str, str]],
    axes: List[Tuple[str, List[str]]],
    total: int,
    address: Optional[str],
    batch: Optional[int],
    retries: int,
    progress: bool,
    out: Optional[str],
    num_cpus: Optional[int],
    crash_dir: Optional[str],
    interrupt_after: Optional[int] = None,
) -> Tuple[List[str], Dict[str, Any]]:
    done: List[str] = []
    if out is not None:
        out = os.fspath(out)
        done = list(_brace._sweep_resume(out, path, overrides, axes))
    finished = {json.loads(line)["index"] for line in done}
    pending = [k for k in range(total) if k not in finished]
    stats: Dict[str, Any] = {"points": total, "resumed": len(finished), "computed": 0, "tasks": 0}
    if not pending:
        return done, stats
    r = _connect(address, num_cpus)
    cpus = max(1, int(r.cluster_resources().get("CPU", 1)))
    if batch is None:
        # One point timed here, in Rust, sets the batch size.
        t0 = time.perf_counter()
        probe = _brace._sweep_batch(path, overrides, axes, pending[:1])
        per = time.perf_counter() - t0
        if out is not None:
            _write_batch(out, probe)
        done.extend(probe)
        stats["computed"] += 1
        pending = pending[1:]
        batch = default_batch(len(pending) or 1, per, cpus)
    elif batch < 1:
        raise ValueError(f"batch = {batch}: give at least 1 point per task, or None to choose it")
    stats["batch"] = batch
    task = r.remote(_run_batch).options(num_cpus=1, max_retries=retries)
    refs = {}
    for b in range(0, len(pending), batch):
        idx = pending[b : b + batch]
        refs[task.remote(path, overrides, axes, idx, crash_dir)] = len(idx)
    stats["tasks"] = len(refs)
    bar = None
    if progress:
        try:
            from tqdm.auto import tqdm

            bar = tqdm(total=total, initial=total - len(pending), unit="run", desc="brace sweep")
        except ImportError:
            bar = None
    waiting = list(refs)
    try:
        while waiting:
            # A timeout, so that Ctrl-C reaches this loop between waits.
            ready, waiting = r.wait(waiting, num_returns=1, timeout=1.0)
            for ref in ready:
                lines = r.get(ref)
                if out is not None:
                    _write_batch(out, lines)
                done.extend(lines)
                stats["computed"] += len(lines)
                if bar is not None:
                    bar.update(len(lines))
                if interrupt_after is not None and stats["computed"] >= interrupt_after:
                    # Tests only: Ctrl-C at this point, deterministically (a signal from another
                    # thread may land after the last batch, outside the sweep).
                    raise KeyboardInterrupt
    except BaseException:
        for ref in waiting:
            r.cancel(ref, force=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    return done, stats


def sweep(
    scenario,
    axes: Mapping[str, Any],
    address: Optional[str] = None,
    batch: Optional[int] = None,
    *,
    retries: int = 3,
    progress: bool = True,
    out: Optional[str] = None,
    num_cpus: Optional[int] = None,
    _crash_once: Optional[str] = None,
    _interrupt_after: Optional[int] = None,
) -> SweepTable:
    """Run `scenario` over the Cartesian product of `axes` on a Ray cluster: the table of
    `brace.sweep(scenario, axes)`, to the last digit.

    address: a Ray cluster ("auto", "ray://host:10001"); None joins the running one or starts a
    local cluster (of `num_cpus` CPUs, default all). batch: points per task (None: measured,
    see default_batch: at 1-s runs of the paper arm, 50 points a task on 2 CPUs). retries: times a task is retried when its worker dies. out: a sweep
    folder to write every finished batch to, and to resume from. A sample of the points (every
    value of every axis, the grid's corners) is checked before
    any task starts, the others as their task loads them (ValueError, as brace.sweep raises); a
    failed simulation raises RuntimeError.
    """
    _require_ray()
    ax = _brace._sweep_axes(dict(axes))
    path, overrides = scenario.path, [tuple(o) for o in scenario.overrides]
    # The sample up front (every value of every axis, the corners); every point is loaded, so
    # checked, again by its task: checking all here would load every point twice.
    total, checked = _brace._sweep_check(path, overrides, ax, False)
    t0 = time.perf_counter()
    lines, stats = _run(path, overrides, ax, total, address, batch, retries, progress, out, num_cpus, _crash_once, _interrupt_after)
    stats["checked"] = checked
    stats["seconds"] = time.perf_counter() - t0
    return SweepTable(_brace._sweep_table(path, overrides, ax, lines), stats)


def optimize(
    scenario,
    vary: Mapping[str, Tuple[Any, Any]],
    objective: str = "efficiency",
    grid: int = 11,
    tol: float = 1e-4,
    address: Optional[str] = None,
    batch: Optional[int] = None,
    *,
    retries: int = 3,
    progress: bool = True,
    num_cpus: Optional[int] = None,
) -> Dict[str, Any]:
    """`brace.optimize(scenario, vary, objective, grid, tol)` with its grid stage (`grid`
    points per variable, the product for several) on a Ray cluster, then Brent or Nelder-Mead
    here: the same dict, number for number."""
    _require_ray()
    ax = _brace._optimize_grid(scenario, dict(vary), objective, grid)
    path, overrides = scenario.path, [tuple(o) for o in scenario.overrides]
    total = math.prod(len(v) for _, v in ax)
    lines, _ = _run(path, overrides, ax, total, address, batch, retries, progress, None, num_cpus, None)
    return _brace._optimize_finish(scenario, dict(vary), lines, objective, grid, tol)
