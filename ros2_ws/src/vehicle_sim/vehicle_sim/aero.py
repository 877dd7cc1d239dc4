"""Aerodynamic coefficient model of the paper, Eq. 46, with analytic partials.

    C_N(a, M)    = C_N1(M) a + C_N2(M) a|a| + C_N3(M) a^3
    C_A(a, M, h) = C_A0^inv(M) + C_A2^inv(M) a^2
                   + C_A0^v(M) + C_A1^v(M) h + C_A2^v(M) h^2 + C_A3^v(M) h^3

Deviation from the printed Eq. 46: the even term C_N2 a^2 is written C_N2 a|a| so that
C_N(-a) = -C_N(a) (a normal force must reverse with the crossflow). The viscous altitude
polynomial is stored as C_A0^v(M) (1 + k1 x + k2 x^2 + k3 x^3) with x = h / L, which is exactly
the paper's form with C_Ai^v = C_A0^v k_i / L^i; h is clamped to a validity range (dC_A/dh = 0
outside it). Every Mach-dependent coefficient is a clamped cubic spline (zero end slopes,
``scipy.interpolate.CubicSpline``) over the Mach table and is held at its end value beyond the
table, so values and first derivatives are continuous everywhere (dC/dM = 0 beyond the table).
One point evaluation, :func:`aero_point` (compiled), serves the float paths of the truth's RK4
right-hand side and the vectorised path of the guidance.
The forces themselves (Eqs. 43-45) are assembled in :mod:`vehicle_sim.dynamics`.

Units: alpha in rad, h in m, coefficients dimensionless (reference area S of the vehicle).
The X-33 numbers are engineering estimates (config/aero_x33.yaml, docs/MODELS.md).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import yaml
from scipy.interpolate import CubicSpline

from .jit import njit

__all__ = ["AeroCoefficients", "AeroConfigError", "AeroModel", "ScaledAero", "default_aero",
           "eq46", "eq46_partials", "load_aero", "mach_cubic_slopes", "mach_cubics"]

_DEFAULT_FILE = os.path.join(os.path.dirname(__file__), "..", "config", "aero_x33.yaml")
_COLUMNS = ("cn1", "cn2", "cn3", "ca0_inv", "ca2_inv", "ca0_visc")
_RANGES = {"cn1": (0.0, 20.0), "cn2": (-20.0, 20.0), "cn3": (-20.0, 20.0),
           "ca0_inv": (0.0, 5.0), "ca2_inv": (-20.0, 20.0), "ca0_visc": (0.0, 5.0)}


class AeroConfigError(ValueError):
    """A bad aerodynamic table (unknown key, wrong type, value out of range) or bad input."""


class AeroCoefficients(NamedTuple):
    """Force coefficients and their partials (per rad, per unit Mach, per m)."""

    CN: float | np.ndarray
    CA: float | np.ndarray
    dCN_dalpha: float | np.ndarray
    dCN_dM: float | np.ndarray
    dCA_dalpha: float | np.ndarray
    dCA_dM: float | np.ndarray
    dCA_dh: float | np.ndarray


@dataclass(frozen=True)
class AeroTable:
    """Validated Eq. 46 table (see config/aero_x33.yaml for the meaning of each field)."""

    mach: np.ndarray
    columns: dict
    scale_m: float
    factors: tuple
    h_range: tuple


def mach_cubics(x, r):
    """The 9 Mach-dependent Eq. 46 coefficients: one cubic each in x = M - M_i, Horner form;
    ``r`` = (c3, c2, c1, c0) for each of the 9 functions, flattened (36 entries). Floats or
    arrays alike; compiled into :func:`aero_point`, which every path of :class:`AeroModel`
    evaluates."""
    return (r[3] + x * (r[2] + x * (r[1] + x * r[0])),
            r[7] + x * (r[6] + x * (r[5] + x * r[4])),
            r[11] + x * (r[10] + x * (r[9] + x * r[8])),
            r[15] + x * (r[14] + x * (r[13] + x * r[12])),
            r[19] + x * (r[18] + x * (r[17] + x * r[16])),
            r[23] + x * (r[22] + x * (r[21] + x * r[20])),
            r[27] + x * (r[26] + x * (r[25] + x * r[24])),
            r[31] + x * (r[30] + x * (r[29] + x * r[28])),
            r[35] + x * (r[34] + x * (r[33] + x * r[32])))


def mach_cubic_slopes(x, r, inside):
    """d/dM of :func:`mach_cubics` (``inside`` = 0/1 or a boolean mask: 0 beyond the table,
    where the coefficients are held)."""
    return ((r[2] + x * (2.0 * r[1] + 3.0 * x * r[0])) * inside,
            (r[6] + x * (2.0 * r[5] + 3.0 * x * r[4])) * inside,
            (r[10] + x * (2.0 * r[9] + 3.0 * x * r[8])) * inside,
            (r[14] + x * (2.0 * r[13] + 3.0 * x * r[12])) * inside,
            (r[18] + x * (2.0 * r[17] + 3.0 * x * r[16])) * inside,
            (r[22] + x * (2.0 * r[21] + 3.0 * x * r[20])) * inside,
            (r[26] + x * (2.0 * r[25] + 3.0 * x * r[24])) * inside,
            (r[30] + x * (2.0 * r[29] + 3.0 * x * r[28])) * inside,
            (r[34] + x * (2.0 * r[33] + 3.0 * x * r[32])) * inside)


def eq46(alpha, v, hc):
    """(C_N, C_A) of Eq. 46 from the 9 coefficient values ``v`` (CN1, CN2, CN3, CA0inv,
    CA2inv, CA0v, CA1v, CA2v, CA3v) at the clamped altitude ``hc``. The single
    implementation of the formula (floats or arrays)."""
    n1, n2, n3, ca0, ca2, v0, v1, v2, v3 = v
    al2 = alpha * alpha
    CN = alpha * (n1 + n2 * abs(alpha) + n3 * al2)
    CA = ca0 + ca2 * al2 + v0 + hc * (v1 + hc * (v2 + hc * v3))
    return CN, CA


def eq46_partials(alpha, v, d, hc, h_in):
    """(dCN/dalpha, dCN/dM, dCA/dalpha, dCA/dM, dCA/dh) of :func:`eq46`; ``d`` = d/dM of the
    9 coefficients, ``h_in`` = 0/1 (or mask): dC_A/dh = 0 outside the altitude range."""
    n1, n2, n3, _, ca2, _, v1, v2, v3 = v
    dn1, dn2, dn3, da0, da2, dv0, dv1, dv2, dv3 = d
    aa = abs(alpha)
    al2 = alpha * alpha
    dCN_da = n1 + 2.0 * n2 * aa + 3.0 * n3 * al2
    dCN_dM = alpha * (dn1 + dn2 * aa + dn3 * al2)
    dCA_da = 2.0 * ca2 * alpha
    dCA_dM = da0 + da2 * al2 + dv0 + hc * (dv1 + hc * (dv2 + hc * dv3))
    dCA_dh = (v1 + hc * (2.0 * v2 + 3.0 * hc * v3)) * h_in
    return dCN_da, dCN_dM, dCA_da, dCA_dM, dCA_dh


_mach_cubics = njit(mach_cubics)
_mach_cubic_slopes = njit(mach_cubic_slopes)
_eq46 = njit(eq46)
_eq46_partials = njit(eq46_partials)


@njit
def mach_row(mach, breaks, flat):
    """(x = M - M_i, interval i, inside) of the clamped spline for Mach ``mach`` >= 0: held at
    the end values beyond the table (inside = 0, dC/dM = 0 there)."""
    nint = flat.shape[0]
    if mach >= breaks[nint]:
        return breaks[nint] - breaks[nint - 1], nint - 1, 0.0
    if mach <= breaks[0]:
        return 0.0, 0, 0.0
    i = np.searchsorted(breaks, mach, side="right") - 1
    return mach - breaks[i], i, 1.0


@njit
def aero_point(alpha, mach, h, breaks, flat, h_min, h_max):
    """(C_N, C_A, dCN/dalpha, dCN/dM, dCA/dalpha, dCA/dM, dCA/dh) at one (alpha, mach >= 0,
    h) (NaNs for a NaN Mach number): the Mach interval of the clamped spline (``breaks``,
    ``flat`` (n-1, 36): the 9 cubics per interval, :class:`AeroModel`; :func:`mach_row`) and
    :func:`mach_cubics`, :func:`eq46`, :func:`eq46_partials` (compiled from the same source).
    The one evaluation of the model, for the float paths and the vectorised one alike."""
    if mach != mach:
        nan = math.nan
        return nan, nan, nan, nan, nan, nan, nan
    x, i, inside = mach_row(mach, breaks, flat)
    row = flat[i]
    v = _mach_cubics(x, row)
    d = _mach_cubic_slopes(x, row, inside)
    if h < h_min:
        hc, h_in = h_min, 0.0
    elif h > h_max:
        hc, h_in = h_max, 0.0
    else:
        hc, h_in = h, 1.0
    CN, CA = _eq46(alpha, v, hc)
    dCN_da, dCN_dM, dCA_da, dCA_dM, dCA_dh = _eq46_partials(alpha, v, d, hc, h_in)
    return CN, CA, dCN_da, dCN_dM, dCA_da, dCA_dM, dCA_dh


@njit
def scaled(c, cn_scale, ca_scale):
    """The 7 coefficients of :func:`aero_point` with C_N and C_A (and their partials)
    multiplied by the dispersion factors (:class:`ScaledAero`)."""
    return (cn_scale * c[0], ca_scale * c[1], cn_scale * c[2], cn_scale * c[3],
            ca_scale * c[4], ca_scale * c[5], ca_scale * c[6])


@njit
def _mach_many(mach, breaks, flat):
    """Values and d/dM of the 9 Mach functions at every entry of ``mach``: (n, 9) each."""
    n = mach.size
    v = np.empty((n, 9))
    d = np.empty((n, 9))
    for k in range(n):
        x, i, inside = mach_row(mach[k], breaks, flat)
        a = _mach_cubics(x, flat[i])
        b = _mach_cubic_slopes(x, flat[i], inside)
        for j in range(9):
            v[k, j] = a[j]
            d[k, j] = b[j]
    return v, d


@njit
def _aero_many(alpha, mach, h, breaks, flat, h_min, h_max, cn_scale, ca_scale):
    """:func:`aero_point` (scaled) at every entry of the 1-D arrays: (7, n)."""
    n = alpha.size
    out = np.empty((7, n))
    for k in range(n):
        c = scaled(aero_point(alpha[k], mach[k], h[k], breaks, flat, h_min, h_max),
                   cn_scale, ca_scale)
        for j in range(7):
            out[j, k] = c[j]
    return out


class AeroModel:
    """Eq. 46 aerodynamic model: ``coefficients(alpha, mach, h)`` (vectorised, validated) and
    the float fast paths ``coefficients_scalar`` / ``cn_ca_scalar`` (RK4 right-hand side). All
    three evaluate the same functions :func:`mach_cubics`, :func:`eq46` and
    :func:`eq46_partials` on the same spline coefficients, so they agree bit for bit."""

    def __init__(self, table: AeroTable):
        self.table = table
        m = table.mach
        L = table.scale_m
        k1, k2, k3 = table.factors
        cav = table.columns["ca0_visc"]
        # order of the stacked spline columns:
        # CN1, CN2, CN3, CA0inv, CA2inv, CA0v, CA1v, CA2v, CA3v   (paper's Eq. 46 names)
        ys = np.column_stack([table.columns["cn1"], table.columns["cn2"], table.columns["cn3"],
                              table.columns["ca0_inv"], table.columns["ca2_inv"],
                              cav, cav * k1 / L, cav * k2 / L**2, cav * k3 / L**3])
        # clamped cubic spline: its piecewise coefficients are the model (evaluated by
        # mach_cubics, not by scipy)
        spline = CubicSpline(m, ys, axis=0, bc_type="clamped")
        c = spline.c  # (4, n-1, 9): highest power first, in (M - M_i)
        self.mach_min, self.mach_max = float(m[0]), float(m[-1])
        self.h_min, self.h_max = float(table.h_range[0]), float(table.h_range[1])
        self._breaks = np.array([float(x) for x in m])
        # per interval: the 9 cubics flattened (c3, c2, c1, c0 each), (n-1, 36)
        nint = len(m) - 1
        self._flat = np.array([[float(c[p, i, j]) for j in range(9) for p in range(4)]
                               for i in range(nint)])

    # -- Mach-dependent coefficients --------------------------------------------------------
    def mach_coefficients(self, mach):
        """(values, d/dM) of the 9 Eq. 46 coefficient functions, shape (..., 9) each."""
        M = np.asarray(mach, dtype=float)
        v, d = _mach_many(np.array(M, dtype=float).ravel(), self._breaks, self._flat)
        return v.reshape(M.shape + (9,)), d.reshape(M.shape + (9,))

    def coefficients(self, alpha, mach, h) -> AeroCoefficients:
        """C_N, C_A and partials at angle of attack ``alpha`` [rad], Mach ``mach`` and
        altitude ``h`` [m]; broadcast over array inputs (floats in, floats out)."""
        return _coefficients(self, alpha, mach, h)

    def tables(self) -> tuple:
        """The arguments of :func:`aero_point` after (alpha, mach, h), and the C_N and C_A
        scale factors (1, 1): the model for compiled loops (``dynamics._aero_many``)."""
        return self._breaks, self._flat, self.h_min, self.h_max, 1.0, 1.0

    def cn_ca_scalar(self, alpha: float, mach: float, h: float) -> tuple[float, float]:
        """(C_N, C_A) only, floats; bit-identical to :meth:`coefficients` (no validation:
        mach >= 0, finite inputs)."""
        c = aero_point(alpha, mach, h, self._breaks, self._flat, self.h_min, self.h_max)
        return c[0], c[1]

    def coefficients_scalar(self, alpha: float, mach: float, h: float) -> tuple:
        """Float fast path of :meth:`coefficients` (no validation; mach >= 0, finite inputs);
        bit-identical to it."""
        return aero_point(alpha, mach, h, self._breaks, self._flat, self.h_min, self.h_max)


def _coefficients(model, alpha, mach, h) -> AeroCoefficients:
    """``model.coefficients`` (:class:`AeroModel` or :class:`ScaledAero`): validated inputs,
    broadcast; one compiled loop over :func:`aero_point` with the model's factors."""
    a = np.asarray(alpha, dtype=float)
    M = np.asarray(mach, dtype=float)
    hh = np.asarray(h, dtype=float)
    for name, x in (("alpha", a), ("mach", M), ("h", hh)):
        if not np.all(np.isfinite(x)):
            raise AeroConfigError(f"{name}: expected finite values")
    if np.any(M < 0.0):
        raise AeroConfigError("mach: expected values >= 0")
    if a.ndim == 0 and M.ndim == 0 and hh.ndim == 0:
        return AeroCoefficients(*model.coefficients_scalar(float(a), float(M), float(hh)))
    a, M, hh = np.broadcast_arrays(a, M, hh)
    out = _aero_many(*(np.array(x, dtype=float).ravel() for x in (a, M, hh)),
                     *model.tables()).reshape((7,) + a.shape)
    return AeroCoefficients(*out)


class ScaledAero:
    """An Eq. 46 model with C_A and C_N multiplied by constant factors (aerodynamic
    dispersions): C_A = ca_scale C_A^base, C_N = cn_scale C_N^base, and the partials likewise.
    Same interface as :class:`AeroModel` (``coefficients``, ``cn_ca_scalar``,
    ``coefficients_scalar``); other attributes are the base model's."""

    def __init__(self, base, ca_scale: float = 1.0, cn_scale: float = 1.0):
        for name, v in (("ca_scale", ca_scale), ("cn_scale", cn_scale)):
            _number(name, v, 0.0, 5.0)
        if isinstance(base, ScaledAero):    # one pair of factors: the same numbers on all paths
            base, ca_scale, cn_scale = (base.base, base.ca_scale * ca_scale,
                                        base.cn_scale * cn_scale)
        self.base = base
        self.ca_scale = float(ca_scale)
        self.cn_scale = float(cn_scale)

    def __getattr__(self, name):
        if name == "base":  # not yet set (e.g. during unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.base, name)

    def tables(self) -> tuple:
        """:meth:`AeroModel.tables` of the base model with this model's factors."""
        return self.base.tables()[:4] + (self.cn_scale, self.ca_scale)

    def coefficients(self, alpha, mach, h) -> AeroCoefficients:
        """Scaled :meth:`AeroModel.coefficients`."""
        return _coefficients(self, alpha, mach, h)

    def cn_ca_scalar(self, alpha: float, mach: float, h: float) -> tuple[float, float]:
        """Scaled :meth:`AeroModel.cn_ca_scalar`."""
        c = self.coefficients_scalar(alpha, mach, h)
        return c[0], c[1]

    def coefficients_scalar(self, alpha: float, mach: float, h: float) -> tuple:
        """Scaled :meth:`AeroModel.coefficients_scalar` (:func:`scaled`)."""
        return scaled(aero_point(alpha, mach, h, *self.base.tables()[:4]), self.cn_scale,
                      self.ca_scale)


def _number(where: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise AeroConfigError(f"{where}: expected a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value) or not (lo <= value <= hi):
        raise AeroConfigError(f"{where}: {value!r} out of range [{lo:g}, {hi:g}]")
    return value


def aero_from_dict(doc: Any, source: str = "<dict>") -> AeroModel:
    """Validate a parsed aerodynamic table (see :func:`load_aero`)."""
    allowed = ("mach",) + _COLUMNS + ("viscous_altitude_scale_m", "viscous_altitude_factors",
                                      "viscous_altitude_range_m")
    if not isinstance(doc, dict):
        raise AeroConfigError(f"{source}: expected a mapping with keys {', '.join(allowed)}")
    for key in doc:
        if key not in allowed:
            raise AeroConfigError(f"{source}: unknown key {key!r} (allowed: {', '.join(allowed)})")
    for key in allowed:
        if key not in doc:
            raise AeroConfigError(f"{source}: missing key {key!r}")

    def vector(key, lo, hi, n=None):
        val = doc[key]
        if not isinstance(val, list) or (n is not None and len(val) != n):
            want = f"a list of {n} numbers" if n else "a list of numbers"
            raise AeroConfigError(f"{source}: {key}: expected {want}")
        return np.array([_number(f"{source}: {key}[{i}]", v, lo, hi) for i, v in enumerate(val)])

    mach = vector("mach", 0.0, 100.0)
    if len(mach) < 4 or np.any(np.diff(mach) <= 0.0):
        raise AeroConfigError(f"{source}: mach: expected at least 4 strictly increasing values")
    cols = {k: vector(k, *_RANGES[k], n=len(mach)) for k in _COLUMNS}
    L = _number(f"{source}: viscous_altitude_scale_m", doc["viscous_altitude_scale_m"], 1.0, 1e7)
    k = tuple(vector("viscous_altitude_factors", -100.0, 100.0, n=3))
    hr = vector("viscous_altitude_range_m", -1e4, 1e6, n=2)
    if hr[1] <= hr[0]:
        raise AeroConfigError(
            f"{source}: viscous_altitude_range_m: expected [low, high], low < high")
    return AeroModel(AeroTable(mach, cols, L, k, (float(hr[0]), float(hr[1]))))


def load_aero(path: str | None = None) -> AeroModel:
    """Load and validate an Eq. 46 table (default: the X-33-like ``config/aero_x33.yaml``).
    Raises :class:`AeroConfigError` with one line naming the offending key."""
    path = os.path.normpath(path or _default_path())
    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except OSError as exc:
        raise AeroConfigError(f"{path}: cannot read aero file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise AeroConfigError(f"{path}: not valid YAML ({exc.__class__.__name__})") from None
    return aero_from_dict(doc, source=path)


def _default_path() -> str:
    """The X-33 table: installed share/ when available, else the source tree's config/."""
    try:
        from ament_index_python.packages import get_package_share_directory
        p = os.path.join(get_package_share_directory("vehicle_sim"), "config", "aero_x33.yaml")
        if os.path.exists(p):
            return p
    except Exception:  # noqa: BLE001 - no ament index (plain checkout): use the source tree
        pass
    return _DEFAULT_FILE


_DEFAULT: AeroModel | None = None


def default_aero() -> AeroModel:
    """The X-33-like model (cached; the model is immutable)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load_aero()
    return _DEFAULT
