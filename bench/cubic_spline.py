"""The cubic spline kernel of the library's default (src/kernels), in units
of the particle radius r = 1: smoothing length h = 2r, support 2h = 4r.
Shared by the pure-Python direct sums in bench/ (edge_term.py,
held_cube.py)."""
import math

H = 2.0  # smoothing length, 2r
SUPPORT = 2 * H
ALPHA = 3 / (2 * math.pi * H**3)


def kernel(d):
    q = d / H
    if q < 1:
        return ALPHA * (2 / 3 - q * q + q**3 / 2)
    return ALPHA * (2 - q) ** 3 / 6 if q < 2 else 0.0


def kernel_slope(d):
    q = d / H
    if q < 1:
        return ALPHA * (-2 * q + 1.5 * q * q) / H
    return -ALPHA * (2 - q) ** 2 / 2 / H if q < 2 else 0.0
