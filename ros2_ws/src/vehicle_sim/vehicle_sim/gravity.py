"""Gravity models in the launch inertial frame (paper Eqs. 1-2 and 4).

* ``inverse-square`` (default, the paper's truth model): g = -mu R / r^3, plus the J2 term
  when the vehicle's ``j2`` is non-zero (x33.yaml: 0, i.e. off by default);
* ``linear``: the guidance approximation of Eq. 2, g = -omega^2 R with omega^2 = mu / r_e^3;
* ``none``: zero (for tests, e.g. the ideal rocket equation).

J2 (oblate Earth, spin axis k = omega_e / |omega_e| = [sin(lat), 0, cos(lat)] in the launch
frame, z = R . k):
    g_J2 = -(3/2) J2 mu r_e^2 / r^5 [(1 - 5 z^2 / r^2) R + 2 z k]
"""
from __future__ import annotations

import math

import numpy as np

from .jit import njit

__all__ = ["GravityError", "MODELS", "acceleration", "central_point", "make_scalar",
           "spin_axis"]

MODELS = ("inverse-square", "linear", "none")


class GravityError(ValueError):
    """Unknown gravity model or bad position input."""


def spin_axis(vehicle) -> np.ndarray:
    """Unit Earth spin axis in the launch inertial frame (x up at the site, y east, z north)."""
    return np.array([math.sin(vehicle.latitude), 0.0, math.cos(vehicle.latitude)])


def _check_model(model: str) -> None:
    if model not in MODELS:
        raise GravityError(f"gravity: unknown model {model!r} (allowed: {', '.join(MODELS)})")


def acceleration(R, vehicle, model: str = "inverse-square", j2: float | None = None):
    """Gravitational acceleration [m/s^2] at position(s) R [m], shape (3,) or (n, 3).

    ``j2`` defaults to ``vehicle.j2`` (only used by the inverse-square model).
    """
    _check_model(model)
    R = np.asarray(R, dtype=float)
    if R.shape[-1:] != (3,) or not np.all(np.isfinite(R)):
        raise GravityError("R: expected finite position vector(s) of shape (3,) or (n, 3)")
    if model == "none":
        return np.zeros_like(R)
    if model == "linear":
        return -(vehicle.mu / vehicle.r_e**3) * R
    r2 = np.sum(R * R, axis=-1, keepdims=True)
    if np.any(r2 <= 0.0):
        raise GravityError("R: position at the Earth's centre")
    r = np.sqrt(r2)
    g = -vehicle.mu * R / (r2 * r)
    J2 = vehicle.j2 if j2 is None else j2
    if J2:
        k = spin_axis(vehicle)
        z = R @ k
        z = z[..., None]
        g = g - 1.5 * J2 * vehicle.mu * vehicle.r_e**2 / r2**2 / r * (
            (1.0 - 5.0 * z * z / r2) * R + 2.0 * z * k)
    return g


@njit
def central_point(x, y, z, mu):
    """The central (inverse-square) term of :func:`acceleration` at one position [m]: the
    same operations, so the same bits, as a tuple (gx, gy, gz) [m/s^2] (compiled; for the
    guidance's nodal kernels). No validation."""
    r2 = x * x + y * y + z * z
    d = r2 * np.sqrt(r2)
    return -mu * x / d, -mu * y / d, -mu * z / d


def make_scalar(vehicle, model: str = "inverse-square", j2: float | None = None):
    """A fast float closure ``g(x, y, z) -> (gx, gy, gz)`` of :func:`acceleration` (same
    formulas, no numpy), for the RK4 right-hand side."""
    _check_model(model)
    mu = vehicle.mu
    if model == "none":
        return lambda x, y, z: (0.0, 0.0, 0.0)
    if model == "linear":
        w2 = mu / vehicle.r_e**3
        return lambda x, y, z: (-w2 * x, -w2 * y, -w2 * z)
    J2 = vehicle.j2 if j2 is None else j2
    if not J2:
        def g_central(x, y, z):
            r2 = x * x + y * y + z * z
            f = -mu / (r2 * math.sqrt(r2))
            return f * x, f * y, f * z
        return g_central
    kx, ky, kz = (float(v) for v in spin_axis(vehicle))
    cj = 1.5 * J2 * mu * vehicle.r_e**2

    def g_j2(x, y, z):
        r2 = x * x + y * y + z * z
        r = math.sqrt(r2)
        f = -mu / (r2 * r)
        zz = x * kx + y * ky + z * kz
        c = -cj / (r2 * r2 * r)
        u = 1.0 - 5.0 * zz * zz / r2
        return (f * x + c * (u * x + 2.0 * zz * kx), f * y + c * (u * y + 2.0 * zz * ky),
                f * z + c * (u * z + 2.0 * zz * kz))
    return g_j2
