#!/usr/bin/env python3
"""Glue of bench/peers/run.sh: the shared states, the peers' input, the check and the table.

    peers.py states      --root ROOT --out states.json
    peers.py peer-input  --states states.json --brace brace.json --out peer-input.txt
    peers.py check       --brace brace.json --peers peers.json      (exit 1 on a mismatch)
    peers.py report      --brace brace.*.json --peers peers.*.json --commit C --load L --out results.json

Only the standard library (tomllib: Python >= 3.11) and numpy (for the random states).
"""

import argparse
import datetime
import json
import math
import os
import platform
import sys
import tomllib
import xml.etree.ElementTree as ET

import numpy as np

N_STATES = 64
SEED = 20261214
# Unconstrained M, nle, qdd (and RNEA): all three sides; constrained qdd and f_n: brace and Pinocchio.
TOL_UNCONSTRAINED = 1e-10
TOL_CONSTRAINED = 1e-8

ROBOTS = {
    # The paper arm, its elbow (tip of link 2) held on the table y = 0 by the paper's law.
    "paper-4link": {
        "urdf": "scenarios/robots/paper-4link.urdf",
        "contact": {"link": "link2", "point": [0.5, 0.0, 0.0], "normal": [0.0, 1.0, 0.0], "plane_point": [0.0, 0.0, 0.0]},
        # The whole-run row: brace's 10 s Sec 4.1 braced run at RK4 10 ms (brace::study::run:
        # controller, IK, recorder, metrics) against MuJoCo's 1000 RK4 mj_step of 10 ms.
        "run_10s": {"scenario": "scenarios/paper/sec4.1-braced.toml"},
    },
    # The 7-DoF arm, the hand point of link 7 on the plane z = const through its current position.
    "arm7": {
        "urdf": "scenarios/robots/arm7.urdf",
        "contact": {"link": "link7", "point": [0.1, 0.0, 0.05], "normal": [0.0, 0.0, 1.0], "plane_through_current_position": True},
    },
    # Robots of the PyPI package example-robot-data (installed into the venv by run.sh, ROBOTS_DIR
    # below): a point of the forearm or wrist link on the plane z = const through its position at
    # each state. MuJoCo cannot load these URDFs without their meshes, so only brace and
    # Pinocchio. Mimic joints read as independent joints, as Pinocchio does.
    "ur5": {
        "erd_urdf": "ur_description/urdf/ur5_robot.urdf",
        "sidecar_text": 'mimic = "independent"\n',
        "contact": {"link": "forearm_link", "point": [0.2, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "plane_through_current_position": True},
    },
    # Panda with its two finger joints locked (brace: the sidecar's `locked`; Pinocchio:
    # buildReducedModel at the same values), 7 DoF.
    "panda": {
        "erd_urdf": "panda_description/urdf/panda.urdf",
        "sidecar_text": 'mimic = "independent"\nlocked = { panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }\n',
        "contact": {"link": "panda_link7", "point": [0.0, 0.0, 0.1], "normal": [0.0, 0.0, 1.0], "plane_through_current_position": True},
    },
    # Talos, the full humanoid on a fixed base: 44 joints in a tree (legs, torso, arms, grippers, head).
    "talos": {
        "erd_urdf": "talos_data/robots/talos_full_v2.urdf",
        "sidecar_text": 'mimic = "independent"\n',
        "contact": {"link": "arm_left_5_link", "point": [0.0, 0.0, -0.1], "normal": [0.0, 0.0, 1.0], "plane_through_current_position": True},
        # The two-contact row (constrained_2c): both forearms braced, the left as above and the
        # right's point (0, 0, -0.1) of arm_right_5_link on its own plane z = const.
        "contact2": {"link": "arm_right_5_link", "point": [0.0, 0.0, -0.1], "normal": [0.0, 0.0, 1.0], "plane_through_current_position": True},
    },
}


def movable_joints(urdf, sidecar_text):
    """The number of joints brace and Pinocchio move: the URDF's non-fixed joints less the locked."""
    kinds = {"revolute", "continuous", "prismatic"}
    joints = [j.get("name") for j in ET.parse(urdf).getroot().iter("joint") if j.get("type") in kinds]
    locked = tomllib.loads(sidecar_text).get("locked", {})
    return len(joints) - len([j for j in joints if j in locked])


def cmd_states(args):
    rng = np.random.default_rng(SEED)
    robots = {}
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    for name, spec in ROBOTS.items():
        spec = dict(spec)
        if "erd_urdf" in spec:
            spec["urdf"] = os.path.join(os.path.abspath(args.robots_dir), spec.pop("erd_urdf"))
            if not os.path.isfile(spec["urdf"]):
                sys.exit(f"peers: {name}: {spec['urdf']} not found (is example-robot-data installed in the venv?)")
            # The sidecar goes into the build directory beside states.json (the package's
            # directory is not ours to write in).
            spec["sidecar"] = os.path.join(os.path.dirname(os.path.abspath(args.out)), f"{name}.sidecar.toml")
            with open(spec["sidecar"], "w") as f:
                f.write(spec["sidecar_text"])
            spec["mujoco"] = False
        n = movable_joints(os.path.join(args.root, spec["urdf"]), spec.get("sidecar_text", ""))
        spec.pop("sidecar_text", None)
        states = []
        for _ in range(N_STATES):
            q = rng.uniform(-3.0, 3.0, n)
            v = rng.uniform(-2.0, 2.0, n)
            if name == "paper-4link":
                # Elbow on the table: y_elbow = 0.5 sin q1 + 0.5 sin(q1 + q2) = 0 and its rate
                # zero, so the states are braced ones (Baumgarte's terms vanish up to round-off).
                q[1] = -2.0 * q[0]
                v[1] = -2.0 * v[0]
            states.append(
                {
                    "q": q.tolist(),
                    "v": v.tolist(),
                    "a": rng.uniform(-5.0, 5.0, n).tolist(),
                    "tau": rng.uniform(-3.0, 3.0, n).tolist(),
                    # Motor currents (A) and inputs (V for a motorized joint, N m without a motor).
                    "i": rng.uniform(-2.0, 2.0, n).tolist(),
                    "u": rng.uniform(-6.0, 6.0, n).tolist(),
                }
            )
        robots[name] = dict(spec, nv=n, states=states)
    out = {"root": os.path.abspath(args.root), "seed": SEED, "robots": robots}
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


def fmt(xs):
    return " ".join(repr(float(x)) for x in xs)


def cmd_peer_input(args):
    """A plain token file for peers.cpp (no JSON parser on the C++ side)."""
    states = json.load(open(args.states))
    brace = json.load(open(args.brace))
    lines = [f"robots {len(states['robots'])}"]
    for name, spec in states["robots"].items():
        b = brace["robots"][name]
        n = b["nv"]
        c = b["contact"]
        normal = c["normal"]
        axis = [i for i, x in enumerate(normal) if x != 0.0]
        if len(axis) != 1 or normal[axis[0]] != 1.0:
            sys.exit(f"peers: {name}: the peers take one world axis as the contact normal, got {normal}")
        lines += [
            f"robot {name}",
            f"urdf {b['urdf']}",
            f"nv {n}",
            f"gravity {fmt(b['gravity'])}",
            f"armature {fmt(b['armature'])}",
            f"damping {fmt(b['damping'])}",
            f"baumgarte {b['baumgarte']!r}",
            f"rk4_step {b['rk4_step']!r}",
            f"contact {c['link']} {fmt(c['point'])} {axis[0]}",
            f"joints {' '.join(b['joints'])}",
            f"locked {len(b['locked'])} " + " ".join(f"{j} {float(v)!r}" for j, v in b["locked"]),
            f"mujoco {1 if spec.get('mujoco', True) else 0}",
            # The whole run (run_10s): steps, step (s) and the initial pose of brace's scenario; 0 steps: none.
            (f"run10s {b['run_10s']['steps']} {b['run_10s']['step']!r} {fmt(b['run_10s']['q0'])}" if "run_10s" in b else "run10s 0 0.0"),
        ]
        c2 = b.get("contact2")
        if c2 is not None:
            normal2 = c2["normal"]
            axis2 = [i for i, x in enumerate(normal2) if x != 0.0]
            if len(axis2) != 1 or normal2[axis2[0]] != 1.0:
                sys.exit(f"peers: {name}: the peers take one world axis as the contact normal, got {normal2}")
            lines.append(f"contact2 1 {c['link']} {fmt(c['point'])} {axis[0]} {c2['link']} {fmt(c2['point'])} {axis2[0]}")
        else:
            lines.append("contact2 0")
        lines.append(f"states {len(spec['states'])}")
        for s, r in zip(spec["states"], b["states"]):
            plane = r["plane_point"][axis[0]]
            extra = [] if c2 is None else [repr(float(r["plane_point"][axis[0]])), repr(float(r["plane_point2"][axis2[0]]))]
            lines.append(" ".join([fmt(s["q"]), fmt(s["v"]), fmt(s["a"]), fmt(s["tau"]), fmt(r["tau_link"]), repr(float(plane))] + extra))
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")


def rel_diff(x, ref):
    """max |x - ref| / max |ref| (infinity norms), flattened."""
    x = np.asarray(x, dtype=float).ravel()
    ref = np.asarray(ref, dtype=float).ravel()
    scale = max(np.max(np.abs(ref)), 1e-300)
    return float(np.max(np.abs(x - ref)) / scale)


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}"


def compute_checks(brace, peers):
    """The largest differences per (quantity, robot, pair) over the states."""
    checks = []
    for name, b in brace["robots"].items():
        p = peers["robots"][name]
        if len(b["states"]) != len(p["states"]):
            sys.exit(f"peers: {name}: brace has {len(b['states'])} states, the peers {len(p['states'])}")
        pairs = {}
        for k, (bs, ps) in enumerate(zip(b["states"], p["states"])):
            pin, mj = ps["pinocchio"], ps["mujoco"]
            if mj is None:  # no MuJoCo for this robot (example-robot-data's URDFs need their meshes)
                mj = {"mass": None, "nle": None, "qdd": None}
            entries = [
                ("M + J_m", "brace-pinocchio", bs["mass"], pin["mass"], TOL_UNCONSTRAINED),
                ("M + J_m", "brace-mujoco", bs["mass"], mj["mass"], TOL_UNCONSTRAINED),
                ("M + J_m", "pinocchio-mujoco", pin["mass"], mj["mass"], TOL_UNCONSTRAINED),
                ("nle = h + g", "brace-pinocchio", bs["nle"], pin["nle"], TOL_UNCONSTRAINED),
                ("nle = h + g", "brace-mujoco", bs["nle"], mj["nle"], TOL_UNCONSTRAINED),
                ("nle = h + g", "pinocchio-mujoco", pin["nle"], mj["nle"], TOL_UNCONSTRAINED),
                ("qdd (ABA)", "brace-pinocchio", bs["qdd"], pin["qdd"], TOL_UNCONSTRAINED),
                ("qdd (ABA)", "brace-mujoco", bs["qdd"], mj["qdd"], TOL_UNCONSTRAINED),
                ("qdd (ABA)", "pinocchio-mujoco", pin["qdd"], mj["qdd"], TOL_UNCONSTRAINED),
                ("RNEA + J_m qdd + D qd", "brace-pinocchio", bs["rnea"], pin["rnea"], TOL_UNCONSTRAINED),
                ("constrained qdd", "brace-pinocchio", bs["qdd_c"], pin["qdd_c"], TOL_CONSTRAINED),
                ("constrained f_n", "brace-pinocchio", [bs["f_n"]], [pin["f_n"]], TOL_CONSTRAINED),
            ]
            if "qdd_c2" in bs:  # both forearms braced: two contact rows
                entries += [
                    ("constrained qdd, 2 contacts", "brace-pinocchio", bs["qdd_c2"], pin["qdd_c2"], TOL_CONSTRAINED),
                    ("constrained f_n, 2 contacts", "brace-pinocchio", bs["f_n2"], pin["f_n2"], TOL_CONSTRAINED),
                ]
                if bs["active_rows2"] != 2:
                    sys.exit(f"peers: {name} state {k}: brace has {bs['active_rows2']} rows with two contacts, expected 2")
            if ps["mujoco"] is None:
                entries = [e for e in entries if "mujoco" not in e[1]]
            for what, pair, x, ref, tol in entries:
                d = rel_diff(x, ref)
                key = (what, pair)
                if key not in pairs or d > pairs[key][0]:
                    pairs[key] = (d, tol, k)
            if bs["active_rows"] != 1:
                sys.exit(f"peers: {name} state {k}: brace has {bs['active_rows']} contact rows, expected 1")
        for (what, pair), (d, tol, k) in pairs.items():
            checks.append({"quantity": what, "robot": name, "pair": pair, "max_rel_diff": d, "tolerance": tol, "worst_state": k})
        frames = p.get("frame_bias_cat_vs_fk")
        if frames is not None:
            checks.append({"quantity": "contact bias: CAT's data.a vs forwardKinematics(q, v, 0)", "robot": name,
                           "pair": "pinocchio-pinocchio", "max_rel_diff": frames, "tolerance": TOL_UNCONSTRAINED, "worst_state": None})
    return checks


def cmd_check(args):
    checks = compute_checks(json.load(open(args.brace)), json.load(open(args.peers)))
    print("Correctness on the shared states (largest relative difference, max|x - y| / max|y| per state):")
    print(f"  {'quantity':<58} {'robot':<12} {'pair':<18} {'max rel diff':>12}  {'tol':>7}")
    failed = []
    for c in checks:
        ok = c["max_rel_diff"] <= c["tolerance"]
        if not ok:
            failed.append(c)
        print(f"  {c['quantity']:<58} {c['robot']:<12} {c['pair']:<18} {c['max_rel_diff']:12.2e}  {c['tolerance']:7.0e}{'' if ok else '  MISMATCH'}")
    if failed:
        print(file=sys.stderr)
        print("peers: MISMATCH: brace, Pinocchio and MuJoCo do not compute the same numbers on the same states,", file=sys.stderr)
        print("peers: and a speed figure on different answers means nothing. Nothing is timed, no results.json.", file=sys.stderr)
        for c in failed:
            print(f"peers:   {c['quantity']}, {c['robot']}, {c['pair']}: {c['max_rel_diff']:.3e} > {c['tolerance']:.0e} (state {c['worst_state']})",
                  file=sys.stderr)
        sys.exit(1)
    print("  all within tolerance")


OPS = [  # (op, peer, brace's timing)
    ("rnea", "pinocchio", "rnea"),
    ("crba", "pinocchio", "crba"),
    ("aba", "pinocchio", "aba"),
    ("constrained", "pinocchio", "constrained"),
    ("constrained_2c", "pinocchio", "constrained_2c"),
    ("forward", "mujoco", "constrained"),
    ("step_rk4", "mujoco", "step_rk4"),
    ("run_10s", "mujoco", "run_10s"),
]


def cmd_report(args):
    braces = [json.load(open(f)) for f in args.brace]
    peerss = [json.load(open(f)) for f in args.peers]
    checks = compute_checks(braces[0], peerss[0])
    if any(c["max_rel_diff"] > c["tolerance"] for c in checks):
        sys.exit("peers: the timing runs' numbers fail the check (see peers.py check)")

    rows, rounds = [], []
    for name in ROBOTS:
        for op, peer, brace_op in OPS:
            if op not in peerss[0]["robots"][name]["timings"].get(peer, {}):
                continue
            b = [br["robots"][name]["timings"][brace_op] for br in braces]
            p = [pr["robots"][name]["timings"][peer][op] for pr in peerss]
            rows.append({"op": op, "robot": name, "peer": peer, "brace_ns": min(b), "peer_ns": min(p)})
            rounds.append({"op": op, "robot": name, "peer": peer, "brace_ns": b, "peer_ns": p})
    order = {"pinocchio": 0, "mujoco": 1}
    ops = [o for o, _, _ in OPS]
    robots = list(ROBOTS)
    key = lambda r: (order[r["peer"]], ops.index(r["op"]), robots.index(r["robot"]))
    rows.sort(key=key)
    rounds.sort(key=key)
    n = len(braces)
    print()
    print(f"Median ns per call over {args.batches} batches of {args.calls} calls, 64 states cycled; "
          f"{'the smallest of ' + str(n) + ' rounds' if n > 1 else 'one round'}; load average {args.load}")
    print(f"  {'operation':<12} {'robot':<12} {'peer':<10} {'brace ns':>10} {'peer ns':>10} {'ratio':>7}   rounds brace / peer")
    for r, rr in zip(rows, rounds):
        ratio = r["brace_ns"] / r["peer_ns"]
        spread = " ".join(f"{x:.0f}" for x in rr["brace_ns"]) + " / " + " ".join(f"{x:.0f}" for x in rr["peer_ns"])
        print(f"  {r['op']:<12} {r['robot']:<12} {r['peer']:<10} {r['brace_ns']:10.1f} {r['peer_ns']:10.1f} {ratio:7.2f}   {spread}")
    print("  ratio = brace / peer (below 1: brace faster). What each side computes: bench/peers/README.md.")
    extra = {}
    for name in ROBOTS:
        for k in peerss[0]["robots"][name].get("extra_timings", {}):
            v = min(pr["robots"][name]["extra_timings"][k] for pr in peerss)
            extra.setdefault(name, {})[k] = round(v, 1)
            print(f"  note: {name}, Pinocchio {k}: {v:.1f} ns")

    # brace's own spatial algorithms on a planar robot (which brace runs on its planar paths).
    spatial = {}
    for name in ROBOTS:
        keys = braces[0]["robots"][name].get("spatial_path_timings", {})
        for k in keys:
            v = min(br["robots"][name]["spatial_path_timings"][k] for br in braces)
            spatial.setdefault(name, {})[k] = round(v, 1)
            op_peer = {"step_rk4": "mujoco"}.get(k, "pinocchio")
            peer = next((r for r in rows if r["robot"] == name and r["op"] == k and r["peer"] == op_peer), None)
            ratio = f", {v / peer['peer_ns']:.2f} of {op_peer}" if peer else ""
            print(f"  note: {name} is planar; brace's spatial (non-planar) {k}: {v:.1f} ns{ratio}")

    if args.no_results:
        print("(--quick: results.json not written)")
        return
    out = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": machine(),
        "commit": args.commit,
        "rows": [{k: (round(v, 1) if isinstance(v, float) else v) for k, v in r.items()} for r in rows],
        "timing": f"median ns per call over {args.batches} batches of {args.calls} calls after 5 warm-up batches, "
                  f"64 states cycled; each row the smallest median of {n} rounds (brace then peers, alternating)",
        "load_average": args.load,
        "rounds": [{k: ([round(x, 1) for x in v] if isinstance(v, list) else v) for k, v in r.items()} for r in rounds],
        "versions": peerss[0].get("versions", {}),
        "build": {"brace": "cargo bench profile (release, codegen-units 4, no target-cpu)",
                  "peers": "g++ -O3 -march=native -DNDEBUG -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1, "
                           "Pinocchio instantiated in the benchmark's translation units; libmujoco.so as shipped"},
        "extra_timings": extra,
        "brace_spatial_path_timings": spatial,
        "checks": [{k: (float(f"{v:.3e}") if isinstance(v, float) else v) for k, v in c.items()} for c in checks],
    }
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(f"wrote {args.out}")


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("states")
    s.add_argument("--root", required=True)
    s.add_argument("--robots-dir", required=True, help="example-robot-data's robots directory")
    s.add_argument("--out", required=True)
    s = sub.add_parser("peer-input")
    s.add_argument("--states", required=True)
    s.add_argument("--brace", required=True)
    s.add_argument("--out", required=True)
    s = sub.add_parser("check")
    s.add_argument("--brace", required=True)
    s.add_argument("--peers", required=True)
    s = sub.add_parser("report")
    s.add_argument("--brace", required=True, nargs="+")
    s.add_argument("--peers", required=True, nargs="+")
    s.add_argument("--commit", default="unknown")
    s.add_argument("--load", default="")
    s.add_argument("--batches", type=int, default=50)
    s.add_argument("--calls", type=int, default=2000)
    s.add_argument("--out", required=True)
    s.add_argument("--no-results", action="store_true")
    args = ap.parse_args()
    {"states": cmd_states, "peer-input": cmd_peer_input, "check": cmd_check, "report": cmd_report}[args.cmd](args)


if __name__ == "__main__":
    main()
