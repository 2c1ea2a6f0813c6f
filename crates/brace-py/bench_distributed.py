"""Benchmark of brace.distributed (docs/distributed.md), in one run on one machine:

- runs per second of brace.sweep (rayon, 2 threads) and of brace.distributed.sweep on a local
  Ray cluster of 2 CPUs at its default batch, on the same points;
- the per-task overhead of Ray: empty tasks, and a batch of 1 point against the point alone;
- the batch size that keeps the overhead under 5 % (and under the default's 2 %).

    python crates/brace-py/bench_distributed.py [--points 400] [--duration 1.0] [--json FILE]
"""

import argparse
import json
import math
import os
import pathlib
import platform
import time

# No usage report from Ray unless the environment asks for one.
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import ray

import brace
import brace._brace as core
import brace.distributed as bd

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds of every run")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", type=pathlib.Path)
    a = ap.parse_args()

    s = brace.Scenario.from_file(str(ROOT / "scenarios/paper/sec4.3-middle-r0.25.toml"))
    s.set("duration", a.duration)
    axes = {"brace.x": f"0.5..0.85:{a.points // 4}", "path.radius": [0.2, 0.22, 0.25, 0.28]}
    n = (a.points // 4) * 4

    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    init_s = time.perf_counter() - t0
    bd.sweep(s, {"brace.x": [0.5, 0.6, 0.7, 0.8]}, batch=1, progress=False)  # start the workers
    brace.sweep(s, {"brace.x": [0.6]}, threads=2)  # warm

    # Rounds alternate the two so that a change of the machine's load hits both; best of rounds.
    rayon_t, ray_t = [], []
    for _ in range(a.rounds):
        t0 = time.perf_counter()
        ref = brace.sweep(s, axes, threads=2)
        rayon_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        got = bd.sweep(s, axes, progress=False)
        ray_t.append(time.perf_counter() - t0)
        assert list(got) == list(ref) and all(got[k].tobytes() == ref[k].tobytes() for k in ref), "Ray and rayon differ"
    rayon_s, ray_s = min(rayon_t), min(ray_t)

    # Per-task overhead, 1: empty tasks, 2 CPUs busy.
    @ray.remote(num_cpus=1)
    def nothing():
        return None

    ray.get([nothing.remote() for _ in range(50)])
    m = 400
    t0 = time.perf_counter()
    ray.get([nothing.remote() for _ in range(m)])
    empty_ms = (time.perf_counter() - t0) * 2 / m * 1e3

    # Per-task overhead, 2: batches of one point against the same points run in Rust alone.
    ax = core._sweep_axes(axes)
    ov = [tuple(o) for o in s.overrides]
    k = 64
    t0 = time.perf_counter()
    core._sweep_batch(s.path, ov, ax, list(range(k)))
    local_per_point = (time.perf_counter() - t0) / k
    task = ray.remote(bd._run_batch).options(num_cpus=1)
    t0 = time.perf_counter()
    ray.get([task.remote(s.path, ov, ax, [i]) for i in range(2 * k)])
    ray_per_point = (time.perf_counter() - t0) * 2 / (2 * k)
    overhead_ms = max(ray_per_point - local_per_point, 0.0) * 1e3
    ray.shutdown()

    per_point = rayon_s * 2 / n
    # The larger of the two overheads (the second is the difference of two noisy timings).
    need5 = math.ceil(max(overhead_ms, empty_ms) / 1e3 / (0.05 * per_point))
    res = {
        "machine": f"{platform.machine()}, {platform.system()}, python {platform.python_version()}, ray {ray.__version__}",
        "points": n,
        "duration_s": a.duration,
        "rayon_2_threads_runs_per_s": n / rayon_s,
        "ray_2_cpus_runs_per_s": n / ray_s,
        "ray_over_rayon": rayon_s / ray_s,
        "rayon_s_rounds": rayon_t,
        "ray_s_rounds": ray_t,
        "load_average_1min": os.getloadavg()[0],
        "ray_default_batch": got.stats.get("batch"),
        "ray_tasks": got.stats.get("tasks"),
        "ray_init_s": init_s,
        "seconds_per_point_cpu": per_point,
        "empty_task_ms": empty_ms,
        "task_overhead_ms": overhead_ms,
        "one_point_local_ms": local_per_point * 1e3,
        "one_point_task_ms": ray_per_point * 1e3,
        "batch_for_5_percent": need5,
    }
    text = json.dumps(res, indent=2)
    print(text)
    if a.json:
        # Appended to the runs already there.
        runs = json.loads(a.json.read_text())["runs"] if a.json.exists() else []
        a.json.write_text(json.dumps({"runs": runs + [res]}, indent=2) + "\n")


if __name__ == "__main__":
    main()
