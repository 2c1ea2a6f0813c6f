#!/usr/bin/env python3
"""Compare two `brace paper --out DIR` folders: every number in every JSON and CSV file bitwise
equal (apart from the wall-clock timings, which are listed), report.md and index.html equal once
their timing sentences are masked, PNG/SVG files byte-equal or else pixel-equal, and the GIF's
frames decoded and compared pixel by pixel (needs Pillow for images that differ in bytes).

Usage: compare_paper.py BEFORE AFTER  (exit status 1 on any difference)
"""
import csv, json, math, re, struct, sys
from pathlib import Path

# Keys and CSV columns that hold wall-clock times, not results.
TIMING_KEYS = {"wall_time_s", "sim_s"}
TIMING_TEXT = re.compile(r"\d+(\.\d+)? s\b")

def bits(x):
    return struct.pack("<d", x)

def same_json(a, b, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{where}: keys {sorted(a.keys() ^ b.keys())}")
        for k in a.keys() & b.keys():
            if k in TIMING_KEYS:
                continue
            same_json(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} against {len(b)} items")
        for i, (p, q) in enumerate(zip(a, b)):
            same_json(p, q, f"{where}[{i}]", out)
    elif isinstance(a, float) or isinstance(b, float):
        if not (isinstance(a, (int, float)) and isinstance(b, (int, float))) or bits(float(a)) != bits(float(b)):
            out.append(f"{where}: {a!r} against {b!r}")
    elif a != b:
        out.append(f"{where}: {a!r} against {b!r}")

def timing_columns(header):
    return {i for i, h in enumerate(header) if h in TIMING_KEYS or "simulation time" in h or h == "sim_s"}

def same_csv(pa, pb, out):
    ra, rb = list(csv.reader(open(pa))), list(csv.reader(open(pb)))
    if len(ra) != len(rb):
        out.append(f"{pa.name}: {len(ra)} against {len(rb)} lines")
        return
    skip = timing_columns(ra[0]) if ra else set()
    for n, (x, y) in enumerate(zip(ra, rb)):
        for i, (p, q) in enumerate(zip(x, y)):
            if i in skip or p == q:
                continue
            try:
                if bits(float(p)) == bits(float(q)):
                    continue
            except ValueError:
                pass
            out.append(f"{pa.name} line {n + 1} column {i + 1}: {p} against {q}")

def masked(text):
    # The method table's timing row and the sentences with wall times.
    lines = []
    for l in text.splitlines():
        if "wall time" in l or "threads in" in l or "simulation time" in l or "run time" in l:
            l = TIMING_TEXT.sub("<t> s", l)
        lines.append(l)
    return lines

def gif_frames(p):
    from PIL import Image, ImageSequence
    im = Image.open(p)
    return [f.convert("RGB").tobytes() for f in ImageSequence.Iterator(im)], im.size

def main(a, b):
    a, b = Path(a), Path(b)
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    out, stats = [], {"json numbers": 0, "identical bytes": 0, "pixel-equal": 0}
    if fa != fb:
        out.append(f"file lists differ: {sorted(set(map(str, fa)) ^ set(map(str, fb)))[:10]}")
    for rel in sorted(set(fa) & set(fb)):
        pa, pb = a / rel, b / rel
        if pa.read_bytes() == pb.read_bytes():
            stats["identical bytes"] += 1
            continue
        ext = rel.suffix
        if ext == ".json":
            same_json(json.loads(pa.read_text()), json.loads(pb.read_text()), str(rel), out)
        elif ext == ".csv":
            same_csv(pa, pb, out)
        elif ext in (".md", ".html"):
            la, lb = masked(pa.read_text()), masked(pb.read_text())
            if la != lb:
                diff = [(i + 1, x, y) for i, (x, y) in enumerate(zip(la, lb)) if x != y][:3]
                out.append(f"{rel}: differs beyond timings, e.g. {diff} ({len(la)} against {len(lb)} lines)")
        elif ext in (".gif", ".png"):
            (xa, sa), (xb, sb) = gif_frames(pa), gif_frames(pb)
            if sa != sb or xa != xb:
                out.append(f"{rel}: {len(xa)} frames {sa} against {len(xb)} frames {sb}, "
                           f"{sum(p != q for p, q in zip(xa, xb))} frames differ in pixels")
            else:
                stats["pixel-equal"] += 1
                print(f"{rel}: {len(xa)} frames of {sa[0]}x{sa[1]}, every pixel equal "
                      f"({pa.stat().st_size} against {pb.stat().st_size} bytes)")
        else:
            out.append(f"{rel}: bytes differ")
    print(f"{len(fa)} files; {stats['identical bytes']} byte-identical, {stats['pixel-equal']} images pixel-equal")
    for o in out:
        print("DIFF", o)
    return 1 if out else 0

if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
