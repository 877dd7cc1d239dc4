"""Warm start of a re-solve from a previous solution (the 10 s closed-loop updates, Sec. IV).

The previous solution's costates are propagated in closed form (Eqs. 28/36) to the new t0,
t_co (absolute time) and the lagged mass costate are reused, and the filtered collocation
terms are carried over to the new nodes at the same times: each new interval takes the
previous solution's interval values of the same thrust phase interpolated to its midpoint
(:func:`_carry`, in phases 1 and 2: logarithmically where a component keeps its sign over
the phase, as the atmospheric terms, which scale with the density, do; values at an
interval's ends at its nodes; on the limit arc, and for its A_bar, the values of the
interval containing the midpoint). Measured on the 17 warm
re-solves of a case 1 flight (12 nodes): 256 outer iterations in all, median 11, with the
values of the interval containing the midpoint everywhere; 252, median 10, interpolated
(linearly only: 255; on the limit arc too: 251, but a re-solve from a solution's own state
then no longer starts from its own terms). Inner-loop-only updates (SolveOptions.
warm_inner_only, the paper's Sec. IV.B, which solve with the lagged terms as they are) keep
the values of the interval containing the midpoint: with interpolated ones their result
came out mixed (perturbed states at the launch solution's nodes 2, 3, 4, uniform nodes:
final speed 10.3, 7.6, 8.7 m/s off the full re-solve, against 7.4, 11.5, 17.7), and the
refresh test of test_core_problem (node 2) no longer met its measured factor. The homotopy
is skipped (x = SolveOptions.warm_x_max from the first outer iteration). The node-placement monitor
of :mod:`.grid` travels with the solution (key "grid", optional: without it the re-solve
places its nodes as a cold solve does; with SolveOptions.node_grid = 'uniform' it uses equal
intervals per phase) and is re-sampled along the re-solve's own solution (outer._node_shift).
The interval split per phase is not carried: problem.solve passes the split a cold solve
from the new state would use (its x = 0 pre-phase), so that warm and cold re-solves from the
same state solve the same discrete problem (measured, offline closed loop case 1, 12 nodes:
warm vs cold final speed within 2e-9 relative at every 10 s re-solve; before up to 2.1e-3).
"""
from __future__ import annotations

import numpy as np

from vehicle_sim.jit import njit

from .atmospheric import INTERVAL_KEYS, KEYS, apply_filtered
from .errors import GuidanceInputError
from .segments import PH_LIMIT, build_segments
from .vacuum import costate_at

VERSION = 2


def to_dict(data: dict) -> dict:
    """JSON-serialisable copy of a result's internal data."""
    if not data:
        return {}

    def lst(a):
        return None if a is None else np.asarray(a, dtype=float).tolist()

    out = {"version": VERSION, "t_scale_s": float(data["t_scale"]),
           "t_nodes": lst(data["t_nodes"]), "P": lst(data["P"]), "W": lst(data["W"]),
           "kind": [int(k) for k in data["kind"]],
           "coll_q": None if data["coll_q"] is None else [lst(q) for q in data["coll_q"]],
           "t_co": data["t_co"], "lam_m_co": float(data["lam_m_co"]),
           "filt": None if data["filt"] is None else {k: lst(v) for k, v in data["filt"].items()},
           "success": bool(data["success"])}
    if data.get("grid") is not None:
        out["grid"] = [lst(data["grid"][0]), lst(data["grid"][1])]
    return out


def _arr(d, key, shape_tail, name):
    try:
        a = np.asarray(d[key], dtype=float)
    except (KeyError, TypeError, ValueError):
        raise GuidanceInputError(f"warm_start.{key}: missing or not numeric") from None
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail or not np.all(np.isfinite(a)):
        raise GuidanceInputError(f"warm_start.{key}: expected finite array of shape (n,{','.join(map(str, shape_tail))})"
                                 if shape_tail else f"warm_start.{key}: expected a finite list")
    return a


def from_any(ws, sc) -> dict:
    """Internal data from a GuidanceResult or from :func:`to_dict` output (validated)."""
    if hasattr(ws, "_data"):
        if not ws._data:
            raise GuidanceInputError("warm_start: the previous result has no trajectory")
        return ws._data
    if not isinstance(ws, dict) or not ws:
        raise GuidanceInputError("warm_start: expected a previous result or its warm_start_data")
    if ws.get("version") != VERSION:
        raise GuidanceInputError(f"warm_start.version: expected {VERSION}")
    try:
        ts = float(ws["t_scale_s"])
    except (KeyError, TypeError, ValueError):
        raise GuidanceInputError("warm_start.t_scale_s: missing or not a number") from None
    if not np.isfinite(ts) or ts <= 0:
        raise GuidanceInputError("warm_start.t_scale_s: expected a positive number")
    # times are stored in units of t_scale_s; the same scale maps back bit for bit
    ratio = None if ts == sc.t else ts / sc.t
    tn = _arr(ws, "t_nodes", (), "t_nodes")
    if ratio is not None:
        tn = tn * ratio
    n = tn.size
    if n < 2 or np.any(np.diff(tn) <= 0):
        raise GuidanceInputError("warm_start.t_nodes: expected increasing times")
    P = _arr(ws, "P", (3,), "P")
    W = _arr(ws, "W", (3,), "W")
    kind = np.asarray(ws.get("kind", []), dtype=int)
    if P.shape[0] != n or W.shape[0] != n or kind.shape != (n - 1,):
        raise GuidanceInputError("warm_start: P, W, kind sizes do not match t_nodes")
    cq = ws.get("coll_q")
    coll_q = None
    if cq is not None:
        if not isinstance(cq, list) or len(cq) != 4:
            raise GuidanceInputError("warm_start.coll_q: expected [q_V_l, q_V_r, q_R_l, q_R_r]")
        coll_q = tuple(_arr({"coll_q": q}, "coll_q", (3,), "coll_q") for q in cq)
        if any(q.shape[0] != n - 1 for q in coll_q):
            raise GuidanceInputError("warm_start.coll_q: size does not match t_nodes")
    t_co = ws.get("t_co")
    if t_co is not None:
        try:
            t_co = float(t_co) if ratio is None else float(t_co) * ratio
        except (TypeError, ValueError):
            raise GuidanceInputError("warm_start.t_co: expected a number or null") from None
    try:
        lam = float(ws["lam_m_co"])
    except (KeyError, TypeError, ValueError):
        raise GuidanceInputError("warm_start.lam_m_co: missing or not a number") from None
    filt = ws.get("filt")
    if filt is not None:
        if not isinstance(filt, dict) or any(k not in filt for k in KEYS):
            raise GuidanceInputError(f"warm_start.filt: expected keys {', '.join(KEYS)}")
        try:
            filt = {k: np.asarray(filt[k], dtype=float) for k in KEYS}
        except (TypeError, ValueError):
            raise GuidanceInputError("warm_start.filt: not numeric") from None
        _check_filt(filt, n - 1)
    grid = ws.get("grid")
    if grid is not None:
        if not isinstance(grid, list) or len(grid) != 2:
            raise GuidanceInputError("warm_start.grid: expected [times, monitor] or null")
        gt = _arr({"grid": grid[0]}, "grid", (), "grid")
        if ratio is not None:
            gt = gt * ratio
        gw = _arr({"grid": grid[1]}, "grid", (), "grid")
        if gt.size != gw.size + 1 or gw.size < 1 or np.any(np.diff(gt) <= 0) or np.any(gw < 0):
            raise GuidanceInputError("warm_start.grid: expected increasing times (k+1) and "
                                     "k monitor values >= 0")
        grid = (gt, gw)
    return {"t_scale": sc.t, "t_nodes": tn, "P": P, "W": W, "coll_q": coll_q, "kind": kind,
            "t_co": t_co, "lam_m_co": lam, "filt": filt, "success": bool(ws.get("success")),
            "grid": grid}


def _check_filt(filt: dict, n: int):
    """The shapes of the filtered collocation data for ``n`` intervals: (n, 3) for the
    p_V / q_V / q_R ends, (n,) for D_l / D_r, a 1-D A_bar, one value for D_a, D_f, PpV_f
    (else GuidanceInputError naming the key)."""
    for k in KEYS:
        a = filt[k]
        want = {"D_l": (n,), "D_r": (n,)}.get(k, (n, 3))
        if k in ("D_a", "D_f", "PpV_f"):
            ok, text = a.size == 1, "one value"
        elif k == "A_bar":
            ok, text = a.ndim == 1, "a list"
        else:
            ok, text = a.shape == want, f"shape ({', '.join(map(str, want))})"
        if not ok or not np.all(np.isfinite(a)):
            raise GuidanceInputError(f"warm_start.filt.{k}: expected finite {text} for the "
                                     f"{n} intervals of t_nodes")


def _map_intervals(tn_old, kind_old, t_mid_new, kind_new):
    """Index of the previous interval used for each new interval (same phase): the one
    containing the new midpoint (the first such), else the one with the nearest midpoint
    (the first of equals); -1 when the previous solution has no interval of that phase."""
    return _map_kernel(np.asarray(tn_old, dtype=float), np.asarray(kind_old, dtype=np.int64),
                       np.asarray(t_mid_new, dtype=float), np.asarray(kind_new, dtype=np.int64))


@njit
def _map_kernel(tn_old, kind_old, t_mid_new, kind_new):
    """:func:`_map_intervals` on arrays."""
    idx = np.full(t_mid_new.size, -1, dtype=np.int64)
    for i in range(t_mid_new.size):
        tm = t_mid_new[i]
        inside = -1
        near = -1
        best = np.inf
        for c in range(kind_old.size):
            if kind_old[c] != kind_new[i]:
                continue
            if inside < 0 and tn_old[c] <= tm and tn_old[c + 1] >= tm:
                inside = c
            d = abs(0.5 * (tn_old[c] + tn_old[c + 1]) - tm)
            if near < 0 or d < best:
                near, best = c, d
        idx[i] = inside if inside >= 0 else near
    return idx


@njit
def _carry(t_old, kind_old, old, t_new, kind_new, idx, interpolate, grp):
    """The interval values ``old`` (rows: old intervals, phases kind_old; columns:
    components, column j with the times of row grp[j] of t_old) at the new intervals
    (phases kind_new, times row grp[j] of t_new): interpolated in time between those of
    the old intervals of the same phase (held beyond the first and last), logarithmically
    where a component keeps one strict sign over that phase (the atmospheric terms scale
    with the density, about exponential in time along the ascent), linearly otherwise; a
    phase with one old interval gives its value, one with none zeros; on the limit arc (and
    everywhere when not ``interpolate``) the value of the old interval ``idx``
    (:func:`_map_intervals`: containing the midpoint; < 0: none, zeros)."""
    n, nc, ng = t_new.shape[1], old.shape[1], t_old.shape[0]
    out = np.zeros((n, nc))
    lo = np.empty(ng, dtype=np.int64)
    hi = np.empty(ng, dtype=np.int64)
    for i in range(n):
        if idx[i] < 0:
            continue
        ph = kind_new[i]
        if ph == PH_LIMIT or not interpolate:
            # the limit arc: the values of the old interval containing the midpoint (its
            # intervals follow from the final mass and the lagged A_bar, which the warm
            # start's segments do not have yet: their midpoints are not those of the
            # re-solve, and a re-solve from the same state must start from its own terms)
            for j in range(nc):
                out[i, j] = old[idx[i], j]
            continue
        first = last = -1
        lo[:] = -1                    # per row of times: the old times of this phase
        hi[:] = -1                    # around the new one
        for c in range(kind_old.size):
            if kind_old[c] != ph:
                continue
            if first < 0:
                first = c
            last = c
            for g in range(ng):
                if t_old[g, c] <= t_new[g, i]:
                    lo[g] = c
                elif hi[g] < 0:
                    hi[g] = c
        for j in range(nc):
            g = grp[j]
            tm, l, h = t_new[g, i], lo[g], hi[g]
            if first == last or l < 0 or h < 0 or t_old[g, l] == tm:
                # (an old time at tm: its value exactly, so that a re-solve on the same
                # intervals starts from the same terms)
                out[i, j] = old[first if l < 0 else (last if h < 0 else l), j]
                continue
            pos = neg = True
            for c in range(first, last + 1):
                if kind_old[c] == ph:
                    pos = pos and old[c, j] > 0.0
                    neg = neg and old[c, j] < 0.0
            w = (tm - t_old[g, l]) / (t_old[g, h] - t_old[g, l])
            a, b = old[l, j], old[h, j]
            if pos or neg:
                s = 1.0 if pos else -1.0
                out[i, j] = s * np.exp((1.0 - w) * np.log(s * a) + w * np.log(s * b))
            else:
                out[i, j] = (1.0 - w) * a + w * b
    return out


def _at(key, linear):
    """The times of an interval value of ``key`` (:func:`remap_filtered`): 0 the midpoints,
    1 the left nodes, 2 the right nodes."""
    end = key[-2:] if (linear or key in ("D_l", "D_r")) else ""
    return {"_l": 1, "_r": 2}.get(end, 0)


@njit
def _remap(tn_old, kind_old, old_flat, ncol, tn_new, kind_new, interpolate, grp, A_old):
    """:func:`remap_filtered` on arrays: the interval values ``old_flat`` (key after key,
    each (old intervals, ncol[key]) row-major, its times those of row grp[key]: midpoints,
    left or right nodes) carried by :func:`_carry` into the same layout on the new
    intervals, and the limit arc's A_bar from the old interval containing the new
    midpoint; (values, A_bar)."""
    # midpoints as Segments.t_mid forms them: a re-solve on the same intervals meets the
    # old times exactly and takes the old values
    n_old, n_new = tn_old.size - 1, tn_new.size - 1
    t_old = np.empty((3, n_old))
    t_new = np.empty((3, n_new))
    for i in range(n_old):
        t_old[0, i] = tn_old[i] + 0.5 * (tn_old[i + 1] - tn_old[i])
        t_old[1, i], t_old[2, i] = tn_old[i], tn_old[i + 1]
    for i in range(n_new):
        t_new[0, i] = tn_new[i] + 0.5 * (tn_new[i + 1] - tn_new[i])
        t_new[1, i], t_new[2, i] = tn_new[i], tn_new[i + 1]
    idx = _map_kernel(tn_old, kind_old, t_new[0], kind_new)
    nc = np.sum(ncol)
    old = np.empty((n_old, nc))          # the keys side by side (columns)
    g = np.empty(nc, dtype=np.int64)
    j = c0 = 0
    for key in range(ncol.size):
        for r in range(n_old):
            for c in range(ncol[key]):
                old[r, c0 + c] = old_flat[j + r * ncol[key] + c]
        g[c0:c0 + ncol[key]] = grp[key]
        j += n_old * ncol[key]
        c0 += ncol[key]
    cols = _carry(t_old, kind_old, old, t_new, kind_new, idx, interpolate, g)
    out = np.empty(n_new * nc)
    j = c0 = 0
    for key in range(ncol.size):
        for r in range(n_new):
            for c in range(ncol[key]):
                out[j + r * ncol[key] + c] = cols[r, c0 + c]
        j += n_new * ncol[key]
        c0 += ncol[key]
    # A_bar: the limit arc's intervals, counted from its first
    pos = np.full(n_old, -1, dtype=np.int64)
    c = 0
    for i in range(n_old):
        if kind_old[i] == PH_LIMIT:
            pos[i] = c
            c += 1
    n_lim = 0
    for i in range(n_new):
        n_lim += kind_new[i] == PH_LIMIT
    Ab = np.zeros(n_lim)
    c = 0
    for i in range(n_new):
        if kind_new[i] == PH_LIMIT:
            j = idx[i]
            if j >= 0 and pos[j] >= 0 and pos[j] < A_old.size:
                Ab[c] = A_old[pos[j]]
            c += 1
    return out, Ab


def remap_filtered(filt: dict, tn_old, kind_old, seg, interpolate: bool = True,
                   linear: bool = False) -> dict:
    """The filtered collocation data ``filt`` of intervals (tn_old, kind_old) carried over
    to the intervals of ``seg``: the interval values interpolated in time within each thrust
    phase (:func:`_carry`; ``interpolate`` False: those of the old interval containing the
    new midpoint), each at its own time: the interval means (the paper's constant terms,
    the Simpson means) at the midpoints, the values at an interval's left / right end
    (D_l / D_r, and the terms of ``linear`` collocation) at its left / right node; the
    limit-arc A_bar from the old interval containing the new midpoint (nearest one
    otherwise); the scalars D_a, D_f, PpV_f unchanged."""
    # all interval values in one vector (key after key, rows of components), each key with
    # the row of its times
    olds = [np.asarray(filt[k], dtype=float) for k in INTERVAL_KEYS]
    ncol = np.array([o[0].size if o.shape[0] else 1 for o in olds], dtype=np.int64)
    grp = np.array([_at(k, linear) for k in INTERVAL_KEYS], dtype=np.int64)
    flat, Ab = _remap(np.asarray(tn_old, dtype=float), np.asarray(kind_old, dtype=np.int64),
                      np.concatenate([o.ravel() for o in olds]), ncol, seg.t, seg.kind,
                      bool(interpolate), grp, np.asarray(filt["A_bar"], dtype=float))
    n = seg.tau.size
    new, j = {}, 0
    for k, o, c in zip(INTERVAL_KEYS, olds, ncol):
        new[k] = flat[j:j + n * c].reshape((n,) + o.shape[1:])
        j += n * c
    new["A_bar"] = Ab
    for k in ("D_a", "D_f", "PpV_f"):
        new[k] = np.asarray(filt[k], dtype=float).reshape(1)
    return new


def warm_state(data, problem, nv, sc, t0, m0, rl10_ahead, on_limit, terms, cold, counts=None,
               interpolate=True):
    """Outer-loop start from a previous solution (falls back to ``cold`` where it has none).

    ``counts``: the interval split per phase to use (that of a cold solve from this state,
    problem.solve); None: allocated from the previous solution's t_co and D_a."""
    tn, P, W, cq = data["t_nodes"], data["P"], data["W"], data["coll_q"]
    P0, W0 = costate_at(tn, P, W, cq, t0)
    st = cold
    st.lam0 = np.concatenate([P0, W0])
    if rl10_ahead:
        if data["t_co"] is not None and data["t_co"] > t0 + 1e-6:
            st.t_co = data["t_co"]
            st.lam_m_co = data["lam_m_co"]
    st.grid = data.get("grid")
    filt = data["filt"]
    if terms is None or filt is None:
        return st
    seg = build_segments(nv, t0, m0, rl10_ahead, on_limit, st.t_co, counts, problem.nodes - 1,
                         D_a=float(filt["D_a"][0]), grid=st.grid)
    st.counts = seg.counts
    new = remap_filtered(filt, tn, data["kind"], seg, interpolate, linear=terms.linear)
    st.filt = new
    apply_filtered(st, new)
    st.homotopy_started = True
    st.x_h = terms.x_warm
    terms.k_start = None
    return st
