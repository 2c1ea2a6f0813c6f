#!/usr/bin/env python3
"""Shard folders of a large sweep for timing `brace merge`, without simulating.

    python3 bench/merge/make_shards.py TEMPLATE_DIR OUT_DIR --mu 100 --shards 8

TEMPLATE_DIR is a finished sweep folder of the shipped scenario (its sweep-spec.json gives the
scenario, the files' fingerprint and the fixed overrides; its first row gives the metric names
and typical values). OUT_DIR/shard-I (I = 1..N) is shard I/N of the sweep brace.x = 0.45..0.90:100
x path.radius = 0.15..0.35:10 x contact.mu = 0.0..0.5:MU (10^3 MU points): each point's row is
the template's metrics, each scaled by a factor of its index (so every number has its own digits),
written as `brace sweep --shard I/N` writes them: two logs (a run and its resume), each with the
points of two threads interleaved (a rayon split: one from the start of the log's points, one
from the middle), so not in index order.
"""
import argparse
import json
import os
import sys


def fmt(x):
    """Shortest text that reads back to the same float, as brace writes axis values."""
    s = repr(float(x))
    return s if ("." in s or "e" in s or "inf" in s or "nan" in s) else s + ".0"


def linspace(a, b, n):
    return [fmt(a + (b - a) * k / (n - 1)) for k in range(n)]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("template")
    p.add_argument("out")
    p.add_argument("--mu", type=int, default=100, help="values of contact.mu (10^3 x this points)")
    p.add_argument("--shards", type=int, default=8)
    a = p.parse_args()
    spec = json.load(open(os.path.join(a.template, "sweep-spec.json")))
    logs = sorted(f for f in os.listdir(os.path.join(a.template, "points")) if f.endswith(".jsonl"))
    first = json.loads(open(os.path.join(a.template, "points", logs[0])).readline())
    metrics = first["metrics"]
    axes = [["brace.x", linspace(0.45, 0.90, 100)], ["path.radius", linspace(0.15, 0.35, 10)], ["contact.mu", linspace(0.0, 0.5, a.mu)]]
    lens = [len(v) for _, v in axes]
    total = lens[0] * lens[1] * lens[2]

    def params(k):
        d2 = k % lens[2]
        d1 = (k // lens[2]) % lens[1]
        d0 = k // (lens[1] * lens[2])
        return [[axes[0][0], axes[0][1][d0]], [axes[1][0], axes[1][1][d1]], [axes[2][0], axes[2][1][d2]]]

    def line(k, pid):
        f = 1.0 + k * 1.0e-7
        m = [[n, v * f if isinstance(v, float) else v] for n, v in metrics]
        return json.dumps({"index": k, "pid": pid, "params": params(k), "metrics": m}, separators=(",", ":")) + "\n"

    for i in range(1, a.shards + 1):
        d = os.path.join(a.out, f"shard-{i}")
        os.makedirs(os.path.join(d, "points"), exist_ok=True)
        s = dict(spec, axes=axes, points=total, shard={"index": i, "count": a.shards})
        json.dump(s, open(os.path.join(d, "sweep-spec.json"), "w"), indent=2)
        mine = list(range(i - 1, total, a.shards))
        cut = len(mine) * 2 // 5
        for run, part in enumerate([mine[:cut], mine[cut:]]):
            h = len(part) // 2
            order = [x for pair in zip(part[:h], part[h:]) for x in pair] + part[2 * h:]
            with open(os.path.join(d, "points", f"rows-{1000 + 10 * i + run}-{run}.jsonl"), "w") as f:
                for k in order:
                    f.write(line(k, 1000 + 10 * i + run))
        print(f"{d}: {len(mine)} rows", file=sys.stderr)
    print(f"{total} points in {a.shards} shards", file=sys.stderr)


if __name__ == "__main__":
    main()
