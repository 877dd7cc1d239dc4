"""Attitude helpers: body-axis unit vector -> quaternion, shortest-arc rotation of a
vector (launch inertial frame)."""
from __future__ import annotations

import math

import numpy as np


def unit(v) -> np.ndarray:
    """v / |v| (float64, shape (3,)); raises ValueError for a zero or non-finite vector."""
    v = np.asarray(v, dtype=float).reshape(3)
    n = math.sqrt(float(v @ v))
    if not (math.isfinite(n) and n > 0.0):
        raise ValueError(f"body axis {v.tolist()} has no direction")
    return v / n


def shortest_arc_quaternion(b) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of the shortest rotation taking the frame x axis onto unit b.

    q = [ (1_x cross b), 1 + 1_x . b ] normalised; for b = -1_x a rotation of pi about z.
    """
    b = unit(b)
    w = 1.0 + b[0]
    if w < 1e-12:
        return (0.0, 0.0, 1.0, 0.0)
    x, y, z = 0.0, -b[2], b[1]
    n = math.sqrt(w * w + y * y + z * z)
    return (x / n, y / n, z / n, w / n)


def rotate_shortest_arc(v, b0, b1) -> np.ndarray:
    """v rotated by the shortest-arc rotation taking the direction b0 onto b1 (Rodrigues);
    v unchanged if b0 and b1 are parallel."""
    u0, u1 = unit(b0), unit(b1)
    k = np.cross(u0, u1)
    s, c = math.sqrt(float(k @ k)), float(u0 @ u1)
    if s == 0.0:
        return v
    k = k / s
    return v * c + np.cross(k, v) * s + k * (float(k @ v) * (1.0 - c))
