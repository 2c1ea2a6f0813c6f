"""A bracing design study on a Ray cluster: 10^5 short runs of the paper's arm (Sec 4.3), over
the bracing position x the circle's radius x its period x the table's friction, and the most
efficient bracing position as a function of the other three.

    pip install './crates/brace-py[ray]' matplotlib
    python examples/distributed/design_study.py [--address auto] [--scale 1.0] [--out design_study]

Without --address it starts a local Ray cluster on this machine's CPUs (`--cpus N` to limit).
Writes OUT/design_study.parquet (every run), OUT/best_bracing.png and OUT/rows/ (a brace sweep
folder: started again with the same --out, the study resumes where it stopped).
--scale 0.01 runs a 1000-run version in seconds.
"""

import argparse
import os
import pathlib
import sys
import time

# No usage report from Ray unless the environment asks for one.
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import numpy as np

import brace
import brace.distributed as bd

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "paper" / "sec4.3-middle-r0.25.toml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--address", help="a Ray cluster (default: a local one)")
    ap.add_argument("--cpus", type=int, help="CPUs of the local cluster (default all)")
    ap.add_argument("--scale", type=float, default=1.0, help="fraction of the 10^5 runs (per axis, roughly)")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated seconds of every run (default 0.5)")
    ap.add_argument("--out", default="design_study", help="output folder")
    a = ap.parse_args()

    f = a.scale ** 0.25
    n = lambda k: max(2, round(k * f))  # noqa: E731
    axes = {
        "brace.x": f"0.45..0.90:{n(50)}",
        "path.radius": f"0.2..0.3:{n(10)}",
        "path.period": f"2.0..6.0:{n(8)}",
        "contact.mu": f"0.0..0.45:{n(25)}",
    }
    s = brace.Scenario.from_file(str(SCENARIO))
    s.set("duration", a.duration)
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    t = bd.sweep(s, axes, address=a.address, num_cpus=a.cpus, out=str(out / "rows"))
    secs = time.perf_counter() - t0
    st = t.stats
    print(f"{st['points']} runs ({st['resumed']} resumed, {st['computed']} computed in {st.get('tasks', 0)} tasks of {st.get('batch', '-')}) in {secs:.1f} s: {st['computed'] / secs:.0f} runs/s")
    t.to_parquet(out / "design_study.parquet")

    # The most efficient bracing position for every (radius, period, mu).
    df = t.to_pandas()
    keys = ["path.radius", "path.period", "contact.mu"]
    best = df.loc[df.groupby(keys)["energy.efficiency"].idxmax(), keys + ["brace.x", "energy.efficiency"]]
    print(best.describe().loc[["min", "mean", "max"]].to_string())
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed, so no plot: `pip install matplotlib` for the PNG", file=sys.stderr)
        return 0
    mus = np.unique(best["contact.mu"])
    shown = mus[np.linspace(0, len(mus) - 1, min(4, len(mus))).round().astype(int)]
    fig, axs = plt.subplots(1, len(shown), figsize=(4.2 * len(shown), 4.0), sharey=True, squeeze=False)
    periods = np.unique(best["path.period"])
    cmap = plt.get_cmap("viridis")
    for ax, mu in zip(axs[0], shown):
        part = best[best["contact.mu"] == mu]
        for j, p in enumerate(periods):
            line = part[part["path.period"] == p].sort_values("path.radius")
            ax.plot(line["path.radius"], line["brace.x"], marker="o", ms=3, color=cmap(j / max(1, len(periods) - 1)), label=f"T = {p:.2f} s")
        ax.set_title(f"friction mu = {mu:.3f}")
        ax.set_xlabel("circle radius r (m)")
        ax.grid(alpha=0.3)
    axs[0][0].set_ylabel("most efficient bracing position x (m)")
    axs[0][-1].legend(fontsize=7, title="path period", title_fontsize=8)
    fig.suptitle(f"Best bracing of the paper's arm over {st['points']} runs of {a.duration} s (brace.distributed on Ray)")
    fig.tight_layout()
    fig.savefig(out / "best_bracing.png", dpi=110)
    print(f"wrote {out / 'best_bracing.png'} and {out / 'design_study.parquet'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
