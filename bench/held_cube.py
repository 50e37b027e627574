#!/usr/bin/env python3
"""The wall term's load on a held cube in water at exact hydrostatic pressure.

Separates the interface's geometry from the pressure solve: a cube of half
extent `half` (particle radii, r = 1), sampled as coupling/src/
shape_sampling.cpp samples a box (the first layer r under the faces on a
grid of spacing at most 2r up to the edges, a second layer r further in
along the face's normal where that point is at least 1.99 r deep, so none
under an edge), sits in a rest lattice of fluid (spacing 2r, V = (2r)^3,
the first layer r outside each face; `shift` moves it sideways) whose
pressure is set, not solved: p_i = rho0 g (depth of x_i), with the top face
`depth` r under the surface. Each fluid particle i pushes each sample b
with the DFSPH/WCSPH density solve's wall term, m Psi_b (p_i + p_b)/rho0^2
grad W_ib, p_b mirrored hydrostatically (p_b = p_i + rho0 g.(x_b - x_i));
the sum of the vertical components is the cube's load, printed in rho0 V g.
Cubic spline, h = 2r, support 4r, as the library's default.

The volumes compared:
  akinci      V_b = 1 / sum_k W_bk over the cube's own samples (eq. 4 of
              Akinci et al. 2012, src/boundary/akinci2012.cpp): the library.
  missing     the cube filled with the lattice itself (V = (2r)^3): the
              fluid the samples stand for; its load is the lattice's own
              gradient normalisation (1.020 here), which the fluid shares.
  gradient    Akinci's samples with each Psi_b fitted (least squares, a
              1e-3 pull towards Akinci's) so that the samples' gradient sum
              sum_b V_b grad W(x_q - x_b) at every lattice point q outside
              the cube within the support equals the missing fluid's.

    python3 bench/held_cube.py            # half extents 3 and 6 r (about 10 s)
    python3 bench/held_cube.py 3 6 9

Pure Python. The results: bench/results/2core-x86_64/held_cube.md.
"""
import math
import sys

from cubic_spline import ALPHA, H, SUPPORT, kernel, kernel_slope

CELL = 8.0  # (2r)^3


def grad(a, b):
    """grad_a W(a - b)."""
    d = math.dist(a, b)
    if not 0 < d < SUPPORT:
        return (0.0, 0.0, 0.0)
    s = kernel_slope(d) / d
    return tuple(s * (a[k] - b[k]) for k in range(3))


def box_samples(half):
    inner = half - 1
    n = max(1, math.ceil(2 * inner / 2.0 - 1e-6))
    points, seen = [], set()
    for axis in range(3):
        u, w = (axis + 1) % 3, (axis + 2) % 3
        for side in (-1, 1):
            for i in range(n + 1):
                for j in range(n + 1):
                    p = [0.0] * 3
                    p[axis] = side * inner
                    p[u] = -inner + 2 * inner * i / n
                    p[w] = -inner + 2 * inner * j / n
                    q = list(p)
                    q[axis] -= side
                    layers = [p] + ([q] if half - max(abs(c) for c in q) >= 1.99 else [])
                    for c in layers:
                        key = tuple(round(v, 6) for v in c)
                        if key not in seen:
                            seen.add(key)
                            points.append(tuple(c))
    return points


def akinci_volumes(points):
    return [1 / sum(kernel(math.dist(p, q)) for q in points) for p in points]


def lattice(half, shift, inside):
    """Lattice points (first layer r outside the faces when shift = 0): outside
    the cube within the support of its faces, or inside it."""
    n = int(half) + 4
    out = []
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            for k in range(-n, n + 1):
                x = (half + 1 + 2 * i + shift[0], half + 1 + 2 * j + shift[1],
                     half + 1 + 2 * k + shift[2])
                d = max(abs(c) for c in x) - half
                if inside and d < 0:
                    out.append(x)
                if not inside and 0.5 <= d < SUPPORT + 0.5:
                    out.append(x)
    return out


def load(half, depth, samples, volumes, shift=(0, 0, 0)):
    """Vertical load in rho0 V g, and its split by where the particles lie."""
    top = half + depth
    parts = {"over the top": 0.0, "under the bottom": 0.0, "beside": 0.0}
    for x in lattice(half, shift, False):
        p = top - x[1]
        f = 0.0
        for xb, v in zip(samples, volumes):
            g = grad(x, xb)
            if g[1] == 0.0:
                continue
            pb = p - (xb[1] - x[1])
            f += CELL * v * (p + pb) * g[1]
        inside = max(abs(x[0]), abs(x[2])) < half
        key = "over the top" if x[1] > half and inside else \
            "under the bottom" if x[1] < -half and inside else "beside"
        parts[key] += f
    volume = (2 * half) ** 3
    return sum(parts.values()) / volume, {k: v / volume for k, v in parts.items()}


def face_density(half, samples, volumes):
    """Density / rho0 at the lattice point r over the top face's centre: the
    lattice's own part plus the samples' sum_b V_b W_qb (1 on the rest
    lattice of a full fluid)."""
    q = (0.0, half + 1, 0.0) if half % 2 == 1 else (1.0, half + 1, 1.0)
    fluid = sum(CELL * kernel(math.dist(q, x)) for x in lattice(half, (0, 0, 0), False))
    return fluid + sum(v * kernel(math.dist(q, xb)) for xb, v in zip(samples, volumes))


def flat_wall():
    """A flat face of the same two layers (spacing 2r, r and 2r deep), fluid
    lattice over it: its load per area against rho0 g D (D the face's depth),
    as a + b D, and the upward force per area on the same face standing
    vertical; the missing fluid (layers r, 3r, 5r deep, V = (2r)^3) alike."""
    n = 7
    plane = [(x, z) for x in range(-2 * n, 2 * n + 1, 2) for z in range(-2 * n, 2 * n + 1, 2)]
    wall = [(x, y, z) for x, z in plane for y in (-1.0, -2.0)]
    fluid = [(x, y, z) for x, z in plane for y in (1.0, 3.0, 5.0)]
    v = 1 / sum(kernel(math.dist((0, -1.0, 0), q)) for q in wall)
    out = []
    for name, column, vol in (("akinci", [(0, -1.0, 0), (0, -2.0, 0)], v),
                              ("missing", [(0, -1.0, 0), (0, -3.0, 0), (0, -5.0, 0)], CELL)):
        def push(depth, axis):
            f = 0.0
            for xb in column:
                for x in fluid:
                    g = grad(x, xb)
                    pi, pb = depth - x[axis], depth - xb[axis]
                    f += CELL * vol * (pi + pb) * g[axis]
            return f / 4.0  # one column of samples per 4 r^2
        a, b = -push(10, 1), -push(20, 1)
        slope = (b - a) / 10
        density = sum(CELL * kernel(math.dist((0, 1.0, 0), x)) for x in fluid) + \
            sum((vol if name == "akinci" else CELL) * kernel(math.dist((0, 1.0, 0), xb))
                for xb in (wall if name == "akinci" else
                           [(x, y, z) for x, z in plane for y in (-1.0, -3.0, -5.0)]))
        out.append(f"  flat face, {name:7s}: load {slope:.4f} rho0 g D {a - slope * 10:+.3f} rho0 g r"
                   f" per area; standing vertical, pushed up {push(10, 0):.3f} rho0 g r per area;"
                   f" density r out {density:.3f} rho0")
    return out


def solve(a, b):
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(c + 1, n):
            f = m[r][c] / m[c][c]
            if f:
                for k in range(c, n + 1):
                    m[r][k] -= f * m[c][k]
    x = [0.0] * n
    for c in range(n - 1, -1, -1):
        x[c] = (m[c][n] - sum(m[c][k] * x[k] for k in range(c + 1, n))) / m[c][c]
    return x


def gradient_fit(half, samples, volumes, pull=1e-3):
    missing = lattice(half, (0, 0, 0), True)
    rows, target = [], []
    for q in lattice(half, (0, 0, 0), False):
        if max(abs(c) for c in q) - half >= SUPPORT:
            continue
        gs = [grad(q, xb) for xb in samples]
        want = [sum(grad(q, xj)[k] for xj in missing) * CELL for k in range(3)]
        for k in range(3):
            rows.append([(b, g[k]) for b, g in enumerate(gs) if g[k]])
            target.append(want[k])
    n = len(samples)
    ata = [[0.0] * n for _ in range(n)]
    atb = [0.0] * n
    for row, t in zip(rows, target):
        for a, va in row:
            atb[a] += va * t
            for c, vc in row:
                ata[a][c] += va * vc
    scale = max(ata[a][a] for a in range(n))
    for a in range(n):
        ata[a][a] += pull * scale
        atb[a] += pull * scale * volumes[a]
    fitted = solve(ata, atb)

    def residual(v):
        e = sum((sum(g * v[b] for b, g in row) - t) ** 2 for row, t in zip(rows, target))
        return math.sqrt(e / sum(t * t for t in target))

    return fitted, residual(volumes), residual(fitted)


def main():
    halves = [float(a) for a in sys.argv[1:]] or [3.0, 6.0]
    depth = 5.7
    for line in flat_wall():
        print(line)
    for half in halves:
        samples = box_samples(half)
        akinci = akinci_volumes(samples)
        fitted, before, after = gradient_fit(half, samples, akinci)
        missing = lattice(half, (0, 0, 0), True)
        print(f"cube {2 * half:g} r across, {len(samples)} samples, top {depth} r deep;"
              f" gradient sum off the missing fluid's by {before:.3f} (Akinci),"
              f" {after:.3f} (fitted); density r over the top"
              f" {face_density(half, samples, akinci):.3f} (Akinci),"
              f" {face_density(half, samples, fitted):.3f} (fitted) rho0;"
              f" Akinci volumes {min(akinci):.2f}-{max(akinci):.2f} r^3")
        for name, pts, vol in (("akinci", samples, akinci),
                               ("missing", missing, [CELL] * len(missing)),
                               ("gradient", samples, fitted)):
            total, parts = load(half, depth, pts, vol)
            split = ", ".join(f"{k} {v:+.3f}" for k, v in parts.items())
            print(f"  {name:8s} load {total:.3f} rho0 V g ({split})")
        for shift in ((1, 0, 0), (1, 0, 1), (0.5, 0, 0.5)):
            a, _ = load(half, depth, samples, akinci, shift)
            f, _ = load(half, depth, samples, fitted, shift)
            print(f"  lattice shifted {shift}: akinci {a:.3f}, gradient {f:.3f}")


if __name__ == "__main__":
    main()
