"""Eq. 46 aerodynamic model: symmetry, partials vs finite differences, table, validation."""
import os

import numpy as np
import pytest
import yaml

from vehicle_sim.aero import AeroConfigError, aero_from_dict, default_aero, load_aero

CFG = os.path.join(os.path.dirname(__file__), "..", "config", "aero_x33.yaml")


@pytest.fixture(scope="module")
def model():
    return default_aero()


@pytest.fixture()
def doc():
    with open(CFG, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def test_symmetry(model):
    a = np.linspace(0.0, 0.6, 31)
    M = np.linspace(0.0, 16.0, 31)
    A, MM = np.meshgrid(a, M)
    p, n = model.coefficients(A, MM, 20000.0), model.coefficients(-A, MM, 20000.0)
    np.testing.assert_array_equal(n.CN, -p.CN)
    np.testing.assert_array_equal(n.CA, p.CA)
    np.testing.assert_array_equal(n.dCN_dalpha, p.dCN_dalpha)
    np.testing.assert_array_equal(n.dCA_dalpha, -p.dCA_dalpha)


@pytest.mark.parametrize("alpha", [-0.3, -0.05, 0.0, 0.02, 0.17, 0.4])
@pytest.mark.parametrize("mach", [0.1, 0.9, 1.07, 1.9, 4.5, 12.0, 20.0])
@pytest.mark.parametrize("h", [500.0, 23000.0, 61000.0, 95000.0])
def test_partials_against_finite_differences(model, alpha, mach, h):
    c = model.coefficients(alpha, mach, h)
    da, dM, dh = 1e-8, 1e-6, 1e-2   # C_N is only C1 at alpha = 0 (a|a| term): small da

    def f(a, m, hh):
        x = model.coefficients(a, m, hh)
        return np.array([x.CN, x.CA])
    fa = (f(alpha + da, mach, h) - f(alpha - da, mach, h)) / (2 * da)
    fM = (f(alpha, mach + dM, h) - f(alpha, mach - dM, h)) / (2 * dM)
    fh = (f(alpha, mach, h + dh) - f(alpha, mach, h - dh)) / (2 * dh)
    assert c.dCN_dalpha == pytest.approx(fa[0], rel=1e-6, abs=1e-8)
    assert c.dCA_dalpha == pytest.approx(fa[1], rel=1e-6, abs=1e-8)
    assert c.dCN_dM == pytest.approx(fM[0], rel=1e-5, abs=1e-8)
    assert c.dCA_dM == pytest.approx(fM[1], rel=1e-5, abs=1e-8)
    assert c.dCA_dh == pytest.approx(fh[1], rel=1e-5, abs=1e-12)


def _random_inputs(seed, n=400):
    """Random (alpha, Mach, h) covering both signs of alpha, Mach below/inside/beyond the
    table (0 and the table end exactly too) and h below/inside/above the viscous range."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-0.6, 0.6, n)
    M = rng.uniform(0.0, 20.0, n)
    h = rng.uniform(-2000.0, 1.5e5, n)
    a[:4], M[:4] = 0.0, [0.0, 15.0, 0.3, 20.0]
    return a, M, h


def test_scalar_path_is_bit_identical_to_vectorised(model):
    """The float fast paths evaluate the same functions (mach_cubics, eq46, eq46_partials) on
    the same spline coefficients as the vectorised path: equal to the last bit."""
    a, M, h = _random_inputs(4)
    v = model.coefficients(a, M, h)
    for i in range(len(a)):
        s = model.coefficients_scalar(float(a[i]), float(M[i]), float(h[i]))
        assert s == tuple(float(x[i]) for x in v), (a[i], M[i], h[i])
        assert model.cn_ca_scalar(float(a[i]), float(M[i]), float(h[i])) == (v.CN[i], v.CA[i])
        one = model.coefficients(float(a[i]), float(M[i]), float(h[i]))
        assert tuple(one) == s


def test_mach_cubics_equal_scipy_spline(model, doc):
    """Independent evaluation of the same clamped spline by scipy's PPoly (power basis, not
    Horner): agreement to rounding, a few ulp of each coefficient's scale (measured 2e-16
    for values, 4e-16 for slopes; bound 1e-14)."""
    from scipy.interpolate import CubicSpline
    t = model.table
    L, (k1, k2, k3) = t.scale_m, t.factors
    cav = np.array(doc["ca0_visc"])
    ys = np.column_stack([doc["cn1"], doc["cn2"], doc["cn3"], doc["ca0_inv"], doc["ca2_inv"],
                          cav, cav * k1 / L, cav * k2 / L**2, cav * k3 / L**3])
    sp = CubicSpline(np.array(doc["mach"]), ys, axis=0, bc_type="clamped")
    M = np.random.default_rng(8).uniform(doc["mach"][0], doc["mach"][-1], 500)
    v, d = model.mach_coefficients(M)
    scale = np.max(np.abs(ys), axis=0)
    assert np.max(np.abs(v - sp(M)) / scale) < 1e-14
    assert np.max(np.abs(d - sp(M, 1)) / scale) < 1e-14


def test_spline_reproduces_table_and_holds_beyond(model, doc):
    M = np.array(doc["mach"])
    L = doc["viscous_altitude_scale_m"]
    k1, k2, k3 = doc["viscous_altitude_factors"]
    h = 30000.0
    x = h / L
    c = model.coefficients(np.full_like(M, 0.1), M, h)
    CN = np.array(doc["cn1"]) * 0.1 + np.array(doc["cn2"]) * 0.01 + np.array(doc["cn3"]) * 1e-3
    CA = (np.array(doc["ca0_inv"]) + np.array(doc["ca2_inv"]) * 0.01
          + np.array(doc["ca0_visc"]) * (1 + k1 * x + k2 * x**2 + k3 * x**3))
    np.testing.assert_allclose(c.CN, CN, rtol=1e-12)
    np.testing.assert_allclose(c.CA, CA, rtol=1e-12)
    beyond = model.coefficients(0.1, np.array([15.0, 20.0, 40.0]), h)
    assert np.all(beyond.CN == beyond.CN[0]) and np.all(beyond.dCN_dM[1:] == 0.0)
    # clamped (zero) end slopes: d/dM is continuous at the table end
    assert abs(model.coefficients(0.1, 15.0 - 1e-9, h).dCA_dM) < 1e-6
    # viscous term held outside its altitude range
    assert model.coefficients(0.1, 3.0, 1e6).CA == model.coefficients(0.1, 3.0, 80000.0).CA
    assert model.coefficients(0.1, 3.0, 1e6).dCA_dh == 0.0


def test_realistic_magnitudes(model):
    M = np.linspace(0.0, 15.0, 1501)
    c = model.coefficients(0.0, M, 0.0)
    assert 0.1 <= c.CA.min() and c.CA.max() <= 0.4
    peak = M[np.argmax(c.CA)]
    assert 1.0 <= peak <= 1.2
    slope = c.dCN_dalpha
    assert 1.45 <= slope.min() and slope.max() <= 3.0


@pytest.mark.parametrize("mutate,needle", [
    (lambda d: d.update(cn4=[0.0]), "unknown key 'cn4'"),
    (lambda d: d.pop("cn2"), "missing key 'cn2'"),
    (lambda d: d["cn1"].__setitem__(3, "big"), "cn1[3]: expected a number"),
    (lambda d: d["ca0_inv"].__setitem__(0, -0.1), "ca0_inv[0]: -0.1 out of range"),
    (lambda d: d["mach"].__setitem__(2, 0.1), "mach: expected at least 4 strictly increasing"),
    (lambda d: d.update(cn3=[0.0, 1.0]), "cn3: expected a list of 13 numbers"),
    (lambda d: d.update(viscous_altitude_range_m=[5.0, 1.0]), "viscous_altitude_range_m"),
])
def test_bad_tables_one_line(doc, mutate, needle):
    mutate(doc)
    with pytest.raises(AeroConfigError) as exc:
        aero_from_dict(doc, source="t.yaml")
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg


def test_bad_inputs_and_files(model, tmp_path):
    with pytest.raises(AeroConfigError, match="mach"):
        model.coefficients(0.1, -1.0, 0.0)
    with pytest.raises(AeroConfigError, match="alpha"):
        model.coefficients(float("nan"), 1.0, 0.0)
    with pytest.raises(AeroConfigError, match="cannot read"):
        load_aero(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("mach: [1, 2\n")
    with pytest.raises(AeroConfigError, match="not valid YAML"):
        load_aero(str(bad))


def test_values_only_fast_path_matches(model):
    a, M, h = _random_inputs(5)
    c = model.coefficients(a, M, h)
    for i in range(len(a)):
        cn, ca = model.cn_ca_scalar(float(a[i]), float(M[i]), float(h[i]))
        assert cn == c.CN[i] and ca == c.CA[i]


def test_point_evaluation_is_nan_for_a_nan_mach(model):
    import math
    from vehicle_sim.aero import aero_point
    c = aero_point(0.01, math.nan, 1000.0, *model.tables()[:4])
    assert len(c) == 7 and all(math.isnan(v) for v in c)


def test_nested_dispersions_fold_into_one_pair_of_factors(model):
    """ScaledAero of a ScaledAero keeps one pair of factors, so the vectorised and float paths
    (and the compiled loops of dynamics.aero_state) give the same numbers."""
    from vehicle_sim.aero import ScaledAero
    s = ScaledAero(ScaledAero(model, 1.1, 0.9), 1.2, 0.8)
    assert (s.base is model and s.ca_scale == 1.1 * 1.2 and s.cn_scale == 0.9 * 0.8)
    a, M, h = _random_inputs(6)
    v = s.coefficients(a, M, h)
    for i in range(len(a)):
        assert s.coefficients_scalar(float(a[i]), float(M[i]), float(h[i])) == tuple(
            float(x[i]) for x in v)
