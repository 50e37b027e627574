#!/usr/bin/env python3
"""The fluid's memory per array, and a model of a run's peak from its counts.

Reads the cases that `bench_performance --one SCENE --steps N --result
DIR/result.txt` left in each DIR: memory.csv (FluidWorld::memory() after
the timed steps, each array by its capacity and by what it grows with) and
result.txt (the counts and the peak resident memory, VmHWM). Prints, per
case, the bytes per fluid particle by scale and the listed arrays against
the peak; then the model

    peak = start + (a N + b P + c Q + d S) (1 + overhead)

with N fluid particles, P fluid-pair slots (the lists' entries and their
slack, P = k N), Q boundary-pair slots, S boundary samples; a, b, c, d are
bytes per unit read from the largest case's arrays (b with 12 bytes more
under DFSPH while P is at most 2^24, its cache of the pairs' gradients), `start` its
resident memory before the scene was read, `overhead` what the peak holds
beyond the listed arrays (the allocator, transient buffers), as a fraction
of them. The model, built from the largest case, is checked against the
others; then it predicts the run asked for.

    python3 bench/memory_model.py DIR...                     # the table and the check
    python3 bench/memory_model.py DIR... --predict 38e6 --pairs 45 \\
        --samples 4.4e7 --boundary-pairs 2e8                  # and a prediction
"""
import argparse
import csv
import os
import sys

SCALES = ["particle", "fluid_pair", "boundary_pair", "sample", "cell", "other"]


def read_case(path):
    values = {}
    with open(os.path.join(path, "result.txt")) as f:
        for line in f:
            key, _, value = line.rstrip("\n").partition(" ")
            values[key] = value
    bytes_by = {s: 0.0 for s in SCALES}
    arrays = []
    cache = None  # DFSPH's cached gradients; None under another solver
    with open(os.path.join(path, "memory.csv")) as f:
        for row in csv.DictReader(f):
            b = float(row["bytes"])
            bytes_by[row["scale"]] += b
            arrays.append((row["array"], row["scale"], b))
            if row["array"] == "fluid pairs: indices":
                pair_slots = b / 4
            if row["array"] == "boundary pairs: indices":
                boundary_slots = b / 4
            if row["array"] == "DFSPH fluid pairs: gradients":
                cache = b
    n = float(values["fluid_particles"])
    return {
        "name": os.path.basename(os.path.normpath(path)),
        "n": n,
        "samples_all": float(values["boundary_particles"]),
        "pairs": pair_slots,
        "boundary_pairs": boundary_slots,
        "bytes": bytes_by,
        "cache": cache,
        "arrays": arrays,
        "start": float(values["rss_start_bytes"]),
        "peak": float(values["peak_rss_bytes"]),
    }


def gathered_samples(case):
    # The gathered samples' own arrays: 12 + 12 + 4 + 4 + 1 bytes each
    # (x, v, psi, set, kept) and the boundary grid's 24 a point; the sets'
    # storage counts all samples. Both are the "sample" scale.
    return case["samples_all"]


def model_from(case):
    n, listed = case["n"], sum(case["bytes"].values())
    return {
        "a": case["bytes"]["particle"] / n,
        # The lists' own bytes a slot; DFSPH adds its cache below.
        "b": (case["bytes"]["fluid_pair"] - (case["cache"] or 0)) / case["pairs"],
        "dfsph": case["cache"] is not None,
        "c": case["bytes"]["boundary_pair"] / max(1.0, case["boundary_pairs"]),
        "d": (case["bytes"]["sample"] + case["bytes"]["cell"] + case["bytes"]["other"])
        / max(1.0, gathered_samples(case)),
        "start": case["start"],
        "overhead": (case["peak"] - case["start"]) / listed - 1,
    }


# DFSPH keeps each fluid pair's gradient (12 bytes a slot) up to this many
# slots (kMaxCachedGradients, src/solvers/dfsph_jacobi.h).
MAX_CACHED_SLOTS = 2 ** 24


def predict(m, n, pairs, boundary_pairs, samples):
    cache = 12 if m["dfsph"] and pairs <= MAX_CACHED_SLOTS else 0
    arrays = m["a"] * n + (m["b"] + cache) * pairs + m["c"] * boundary_pairs + m["d"] * samples
    return m["start"] + arrays * (1 + m["overhead"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cases", nargs="+", help="folders with memory.csv and result.txt")
    ap.add_argument("--predict", type=float, help="fluid particles of the run to predict")
    ap.add_argument("--pairs", type=float, help="fluid-pair slots per particle (default: the largest case's)")
    ap.add_argument("--samples", type=float, default=0, help="boundary samples")
    ap.add_argument("--boundary-pairs", type=float, default=0, help="boundary-pair slots")
    ap.add_argument("--arrays", action="store_true", help="every array of the largest case")
    o = ap.parse_args()
    cases = sorted((read_case(c) for c in o.cases), key=lambda c: c["n"])
    print("case        particles  pairs/p  " + "  ".join(f"{s:>13}" for s in SCALES) +
          "   listed B/p  peak B/p  peak/(start+listed)")
    for c in cases:
        n = c["n"]
        listed = sum(c["bytes"].values())
        print(f"{c['name']:<10} {n:>10.0f}  {c['pairs'] / n:7.1f}  " +
              "  ".join(f"{c['bytes'][s] / n:13.1f}" for s in SCALES) +
              f"   {listed / n:10.1f}  {c['peak'] / n:8.1f}  {c['peak'] / (c['start'] + listed):.3f}")
    big = cases[-1]
    if o.arrays:
        print(f"\narrays of {big['name']}, bytes per fluid particle:")
        for name, scale, b in sorted(big["arrays"], key=lambda a: -a[2]):
            if b > 0:
                print(f"  {b / big['n']:8.1f}  {scale:<13}  {name}")
    m = model_from(big)
    print(f"\nmodel from {big['name']}: {m['a']:.1f} B a particle, {m['b']:.2f} B a fluid-pair slot, "
          f"{m['c']:.2f} B a boundary-pair slot, {m['d']:.1f} B a boundary sample, "
          f"start {m['start'] / 1e6:.1f} MB, overhead {100 * m['overhead']:.1f}%")
    for c in cases[:-1]:
        p = predict(m, c["n"], c["pairs"], c["boundary_pairs"], gathered_samples(c))
        print(f"  {c['name']}: predicted peak {p / 1e6:.1f} MB, measured {c['peak'] / 1e6:.1f} MB "
              f"({100 * (p / c['peak'] - 1):+.1f}%)")
    if o.predict:
        k = o.pairs if o.pairs else big["pairs"] / big["n"]
        p = predict(m, o.predict, k * o.predict, o.boundary_pairs, o.samples)
        print(f"\npredicted peak for {o.predict:.3g} particles ({k:.1f} pair slots each), "
              f"{o.samples:.3g} samples, {o.boundary_pairs:.3g} boundary-pair slots: "
              f"{p / 1e9:.2f} GB ({p / o.predict:.0f} B a particle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
