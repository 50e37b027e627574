#!/usr/bin/env python3
"""How far floating bodies sit from their Archimedes draft, in particle radii.

Usage: bench/interface_offsets.py FLOTSAM [--radius R ...] [--shape S ...]
                                  [--density F ...] [--jobs N] [--set KEY=VALUE ...]

For each shape (plank 0.12 x 0.06 x 0.12 m, sphere of radius 0.06 m,
cylinder and capsule of radius 0.05 m lying along x, 0.16 m of straight
part), density (a fraction of rho0) and particle radius R, `flotsam run`s a
0.4 m square tank filled 0.2 m deep with the body released at its draft
0.3 r high, for 6 s, and prints the body's offset (its lowest point minus
where Archimedes puts it, over the last 2 s, in r) against two surfaces:

  volume   the level the fluid's volume gives, (N (2r)^3 + the displaced
           volume) / the floor's area;
  visible  the surface six height probes read in the tank's corners and
           edges, 4-5 r from the walls (the top particles + r, as
           ../shared/scene-format.md defines `height`).

The settled water's top layers pack closer than 2r, so the visible surface
lies about 0.45 r under the volume's level: a body at its true draft reads
a negative `volume` offset and about zero `visible` offset. The draft of
each shape from the submerged volume rho/rho0 V: exact for the box, the
spherical cap and the circular segment (the capsule's ends as a sphere's).
Extra `--set`s go to every run (e.g. simulation.solver=wcsph). Only the
Python standard library; the results: bench/results/2core-x86_64/
interface_offsets.md.
"""
import argparse
import concurrent.futures
import csv
import json
import math
import subprocess
import tempfile
from pathlib import Path

WIDTH, DEPTH, HEIGHT, DURATION, WINDOW = 0.4, 0.2, 0.5, 6.0, 2.0
PROBES = [(0.06, 0.06), (0.34, 0.06), (0.06, 0.34), (0.34, 0.34), (0.2, 0.05), (0.05, 0.2)]
PROBE_Y = 0.05  # a height probe reads the top of the water above its point


def bisect(f, target, hi):
    """h in [0, hi] with f(h) = target, f increasing."""
    lo = 0.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) < target else (lo, mid)
    return lo


def shape_of(name):
    """(scene shape, rotation or None, half height, volume, draft(fraction))."""
    if name == "plank":
        return ({"type": "box", "half_extents": [0.06, 0.03, 0.06]}, None, 0.03,
                0.12 * 0.06 * 0.12, lambda f: f * 0.06)
    if name == "sphere":
        R = 0.06
        volume = 4 / 3 * math.pi * R**3
        cap = lambda h: math.pi * h * h * (3 * R - h) / 3
        return ({"type": "sphere", "radius": R}, None, R, volume,
                lambda f: bisect(cap, f * volume, 2 * R))
    R, L = 0.05, 0.16
    segment = lambda h: R * R * math.acos((R - h) / R) - (R - h) * math.sqrt(max(0.0, 2 * R * h - h * h))
    volume = math.pi * R * R * L
    ends = lambda h: 0.0
    if name == "capsule":
        volume += 4 / 3 * math.pi * R**3
        ends = lambda h: math.pi * h * h * (3 * R - h) / 3
    submerged = lambda h: segment(h) * L + ends(h)
    return ({"type": name, "radius": R, "height": L}, {"axis": [0, 0, 1], "angle_deg": 90}, R,
            volume, lambda f: bisect(submerged, f * volume, 2 * R))


def run(flotsam, shape, fraction, r, extra, root):
    scene_shape, rotation, half, volume, draft_of = shape_of(shape)
    draft = draft_of(fraction)
    body = {"name": "body", "shape": scene_shape, "density": 1000 * fraction,
            "position": [WIDTH / 2, DEPTH - draft + half + 0.3 * r, WIDTH / 2]}
    if rotation:
        body["rotation"] = rotation
    scene = {
        "name": "interface",
        "simulation": {"particle_radius": r, "duration": DURATION, "output_fps": 20},
        "fluid": {"blocks": [{"min": [0, 0, 0], "max": [WIDTH, DEPTH, WIDTH]}]},
        "container": {"min": [0, 0, 0], "max": [WIDTH, HEIGHT, WIDTH]},
        "bodies": [body],
        "probes": [{"name": f"h{k}", "kind": "height", "at": [x, PROBE_Y, z]}
                   for k, (x, z) in enumerate(PROBES)],
    }
    out = Path(root) / f"{shape}_{fraction}_{r}"
    out.mkdir(parents=True)
    (out / "scene.json").write_text(json.dumps(scene))
    sets = [a for s in extra for a in ("--set", s)]
    done = subprocess.run([flotsam, "run", str(out / "scene.json"), "--out", str(out), "--quiet",
                           "--threads", "1"] + sets, capture_output=True, text=True)
    summary_file = out / "summary.json"
    if not summary_file.exists():  # refused before it ran (exit 2): say why
        lines = done.stderr.strip().splitlines()
        return shape, fraction, r, None, None, lines[-1] if lines else "failed"
    summary = json.loads(summary_file.read_text())
    if done.returncode != 0 or summary["status"] != "ok":
        return shape, fraction, r, None, None, summary["status"]
    level = (summary["fluid_particles"] * (2 * r) ** 3 + fraction * volume) / (WIDTH * WIDTH)
    late = lambda row: float(row["time"]) >= DURATION - WINDOW - 1e-9
    ys = [float(row["y"]) for row in csv.DictReader(open(out / "bodies.csv")) if late(row)]
    heights = [float(row[f"h{k}"]) for row in csv.DictReader(open(out / "probes.csv")) if late(row)
               for k in range(len(PROBES))]
    bottom = sum(ys) / len(ys) - half
    visible = sum(heights) / len(heights) + PROBE_Y
    return (shape, fraction, r, (bottom - (level - draft)) / r, (bottom - (visible - draft)) / r,
            summary["status"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("flotsam")
    parser.add_argument("--radius", type=float, nargs="+", default=[0.0125, 0.02])
    parser.add_argument("--shape", nargs="+", default=["plank", "sphere", "cylinder", "capsule"])
    parser.add_argument("--density", type=float, nargs="+",
                        default=[0.001, 0.01, 0.05, 0.3, 0.5, 0.7, 0.95])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--set", dest="extra", action="append", default=[])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as root, \
            concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        jobs = [pool.submit(run, args.flotsam, s, f, r, args.extra, root)
                for r in args.radius for s in args.shape for f in args.density]
        print("| shape | rho/rho0 | r (mm) | volume (r) | visible (r) |")
        print("|---|---|---|---|---|")
        for job in jobs:
            shape, fraction, r, volume, visible, status = job.result()
            if volume is None:
                print(f"| {shape} | {fraction} | {r * 1000:g} | {status} | {status} |")
            else:
                print(f"| {shape} | {fraction} | {r * 1000:g} | {volume:+.2f} | {visible:+.2f} |")


if __name__ == "__main__":
    main()
