#!/usr/bin/env python3
"""The Akinci pair sum's push on a box from the half-space under it.

A box of half extent `half` (in particle radii r = 1) sampled as the
coupling samples it (two layers, r and 2r inside its faces, each face a grid
of spacing at most 2r up to its edges; Akinci volumes V_b = 1/sum_k W_bk over
the box's own samples) rests with its bottom face on the plane y = 0. Under
the plane lies either fluid (rest lattice of spacing 2r, V = (2r)^3, layers
at y = -r, -3r, -5r) or a wall (sampleContainerWalls: layers at y = -r and
-2r, the second shifted by r in-plane, Akinci volumes of the wall's own
samples). At a uniform pressure p the pair terms 2 p V_a V_b grad W push the
box up with F; the continuum's answer is p A. Prints F / (p A) for each
half extent and lattice offset given. Cubic spline, h = 2r, support 4r.
Pure Python; a few seconds per case.

    python3 bench/edge_term.py            # 2.95 r and 5.9 r, offsets 0 and r
"""
import math
import sys

from cubic_spline import H, kernel, kernel_slope

R = 1.0


def box_surface(e, spacing):
    points = set()
    for axis in range(3):
        u, w = (axis + 1) % 3, (axis + 2) % 3
        nu = max(1, math.ceil(2 * e[u] / spacing - 1e-6))
        nw = max(1, math.ceil(2 * e[w] / spacing - 1e-6))
        for side in (-1, 1):
            for i in range(nu + 1):
                for j in range(nw + 1):
                    p = [0.0, 0.0, 0.0]
                    p[axis] = side * e[axis]
                    p[u] = -e[u] + 2 * e[u] * i / nu
                    p[w] = -e[w] + 2 * e[w] * j / nw
                    points.add(tuple(round(c, 9) for c in p))
    return sorted(points)


def akinci_volumes(points):
    return [1 / sum(kernel(math.dist(p, q)) for q in points if math.dist(p, q) < 2 * H)
            for p in points]


def push(half, offset, under):
    body = []
    for depth in (1, 2):
        e = (half - depth * R,) * 3
        body += [(x, y + half, z) for x, y, z in box_surface(e, 2 * R)]
    vb = akinci_volumes(body)
    n = int(half / (2 * R)) + 5
    if under == "fluid":
        layers = [(-R, 0.0), (-3 * R, 0.0), (-5 * R, 0.0)]
    else:
        layers = [(-R, 0.0), (-2 * R, R)]
    below = [(offset + shift + 2 * R * i, y, offset + shift + 2 * R * j)
             for y, shift in layers for i in range(-n, n + 1) for j in range(-n, n + 1)]
    va = [8 * R**3] * len(below) if under == "fluid" else akinci_volumes(below)
    force = 0.0
    for xa, v in zip(below, va):
        for xb, w in zip(body, vb):
            d = math.dist(xa, xb)
            if 0 < d < 2 * H:
                force += 2 * v * w * kernel_slope(d) * (xa[1] - xb[1]) / d
    return force / (2 * half) ** 2


def main():
    halves = [float(a) for a in sys.argv[1:]] or [2.95, 5.9]
    for half in halves:
        for offset in (0.0, R):
            print(f"half extent {half} r, offset {offset} r: fluid {push(half, offset, 'fluid'):.3f}"
                  f" p A, wall {push(half, offset, 'wall'):.3f} p A")


if __name__ == "__main__":
    main()
