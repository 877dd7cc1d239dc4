"""Campaign summary: rates, percentiles, the paper's Table 2 comparison and plots.

Percentiles (50, 90, 99, max) use ``numpy.percentile`` (linear interpolation) over the runs
that reached MECO, of the absolute terminal errors (Tables 1-2 quantities), of the final speed
and of the wall-clock time of every guidance solve. Rates are over all runs of the campaign
(failed runs count as not converged):

* ``convergence_rate``: runs whose every guidance update converged *and* that reached MECO;
* ``meco_rate`` and ``all_solves_converged_rate`` separately;
* ``n_retried_solves`` / ``runs_with_retried_solves``: guidance updates whose first attempt
  failed and that were retried cold with one more node (``fsw.scheduler``), and the runs that
  had one (a retried update that converged counts as converged).

Table 2 (Calise, Melamed & Lee 1998, closed loop, perfect navigation): the bound of each
terminal error is the largest |error| printed for the six cases in that column
(``ascent_guidance.paper_data.TABLE2``: 2.9725 ft, 6.0564 ft, 2.9980 ft/s, 9.0229e-3 deg);
``table2`` compares each p99 with it.

``percentiles`` holds the same statistics under SI-suffixed keys (altitude_m,
lateral_position_m, lateral_velocity_m_s, flight_path_angle_deg, final_speed_m_s,
solve_time_s). ``sensitivity`` is the Pearson correlation, over the MECO runs, of each signed
terminal error with each dispersed value (wind direction as its sine and cosine): a pointer to
the dispersions that drive the errors, not a causal analysis.
"""
from __future__ import annotations

import math
import os

import numpy as np

__all__ = ["summarize", "write_plots", "code_versions", "TABLE2_BOUNDS", "PERCENTILES"]

from ..paper_data import TABLE2

FT = 0.3048
PERCENTILES = (50, 90, 99)
# terminal error -> (report unit, SI per report unit, paper_data column)
_COLS = {"altitude": ("ft", FT, "altitude_ft"),
         "lateral_position": ("ft", FT, "lateral_position_ft"),
         "lateral_velocity": ("ft/s", FT, "lateral_velocity_ft_s"),
         "flight_path_angle": ("deg", math.radians(1.0), "flight_path_angle_deg")}
# terminal error -> (report unit, SI per report unit, Table 2 bound in report units)
TABLE2_BOUNDS = {k: (u, sc, max(abs(row[col]) for row in TABLE2.values()))
                 for k, (u, sc, col) in _COLS.items()}
ERRORS = tuple(TABLE2_BOUNDS)
# key of ``percentiles`` -> (terminal error, divisor from SI)
_PCT_KEYS = {"altitude_m": ("altitude", 1.0), "lateral_position_m": ("lateral_position", 1.0),
             "lateral_velocity_m_s": ("lateral_velocity", 1.0),
             "flight_path_angle_deg": ("flight_path_angle", math.radians(1.0))}


def _pct(values, scale: float = 1.0) -> dict | None:
    a = np.asarray(values, dtype=float) / scale
    if a.size == 0:
        return None
    out = {f"p{p}": float(np.percentile(a, p)) for p in PERCENTILES}
    out["max"] = float(np.max(a))
    out["n"] = int(a.size)
    return out


def code_versions(records) -> dict[str, int]:
    """{code fingerprint: number of records} of the flown (status ok) ``records``."""
    out: dict[str, int] = {}
    for r in records:
        if r.get("status") == "ok":
            c = str(r.get("code"))
            out[c] = out.get(c, 0) + 1
    return out


def summarize(records: dict[int, dict], n_runs: int) -> dict:
    """Statistics of runs 0..n_runs-1 (see the module docstring)."""
    recs = [records[i] for i in sorted(records) if i < n_runs]
    ok = [r for r in recs if r.get("status") == "ok"]
    meco = [r for r in ok if r.get("meco") and r.get("terminal_errors")]
    n = max(n_runs, 1)
    out = {"n_runs": n_runs, "n_recorded": len(recs), "n_ok": len(ok),
           "n_failed": sum(1 for r in recs if r.get("status") != "ok"),
           "n_meco": len(meco),
           "n_converged": sum(1 for r in recs if r.get("converged")),
           "convergence_rate": sum(1 for r in recs if r.get("converged")) / n,
           "meco_rate": len(meco) / n,
           "all_solves_converged_rate": sum(1 for r in recs if r.get("all_solves_converged")) / n,
           "n_retried_solves": sum(int(r.get("n_retried_solves") or 0) for r in recs),
           "runs_with_retried_solves": [r["run_id"] for r in recs
                                        if r.get("n_retried_solves")][:200],
           "failures": [{"run_id": r["run_id"], "error": r.get("error")}
                        for r in recs if r.get("status") != "ok"][:50],
           "not_converged_run_ids": [r["run_id"] for r in recs if not r.get("converged")][:200],
           "code_versions": code_versions(ok)}
    te = {}
    for k in ERRORS:
        unit, scale, bound = TABLE2_BOUNDS[k]
        vals = [abs(r["terminal_errors"][k]) for r in meco
                if r["terminal_errors"].get(k) is not None]
        te[k] = {"si": _pct(vals), "report_unit": unit, "report": _pct(vals, scale)}
    out["terminal_errors_abs"] = te
    out["final_speed_m_s"] = _pct([r["terminal_errors"]["speed"] for r in meco])
    out["final_speed_ft_s"] = _pct([r["terminal_errors"]["speed"] for r in meco], FT)
    out["t_meco_s"] = _pct([r["t_meco"] for r in meco])
    out["solve_time_s"] = _pct([t for r in ok for t in r.get("solve_times") or []])
    out["run_wall_time_s"] = _pct([r["wall_time_s"] for r in ok
                                   if r.get("wall_time_s") is not None])
    pct = {key: te[k]["si"] if div == 1.0 else _pct([abs(r["terminal_errors"][k]) for r in meco
                                                       if r["terminal_errors"].get(k)
                                                       is not None], div)
           for key, (k, div) in _PCT_KEYS.items()}
    pct["final_speed_m_s"] = out["final_speed_m_s"]
    pct["solve_time_s"] = out["solve_time_s"]
    out["percentiles"] = pct
    out["sensitivity"] = sensitivity(meco)
    t2 = {}
    for k in ERRORS:
        unit, scale, bound = TABLE2_BOUNDS[k]
        rep = te[k]["report"]
        inside = [abs(r["terminal_errors"][k]) / scale < bound for r in meco]
        t2[k] = {"bound": bound, "unit": unit, "p99": rep["p99"] if rep else None,
                 "p99_within_bound": bool(rep and rep["p99"] < bound),
                 "fraction_within_bound": (sum(inside) / len(inside)) if inside else None}
    all_in = [all(abs(r["terminal_errors"][k]) / TABLE2_BOUNDS[k][1] < TABLE2_BOUNDS[k][2]
                  for k in ERRORS) for r in meco]
    out["table2"] = {"source": "Calise, Melamed & Lee 1998, Table 2 (perfect navigation): "
                               "bound = largest |error| of the six cases per column",
                     "errors": t2,
                     "fraction_of_meco_runs_within_all": (sum(all_in) / len(all_in))
                     if all_in else None}
    return out


def _draw_columns(meco: list[dict]) -> dict[str, np.ndarray]:
    cols: dict[str, list] = {}
    for r in meco:
        for name, v in (r.get("draw") or {}).items():
            if name == "nav_seed":
                continue
            if name == "wind_direction_deg":
                a = math.radians(float(v))
                cols.setdefault("sin_wind_direction", []).append(math.sin(a))
                cols.setdefault("cos_wind_direction", []).append(math.cos(a))
            else:
                cols.setdefault(name, []).append(float(v))
    return {k: np.asarray(v) for k, v in cols.items() if len(v) == len(meco)}


def sensitivity(meco: list[dict]) -> dict | None:
    """{terminal error: {dispersed value: Pearson r}} over the MECO runs (None with < 3 runs);
    a constant column (a disabled group) gives null."""
    if len(meco) < 3:
        return None
    cols = _draw_columns(meco)
    out = {}
    for k in ERRORS + ("speed",):
        y = np.array([r["terminal_errors"][k] for r in meco], dtype=float)
        row = {}
        for name, x in cols.items():
            if np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
                row[name] = None
            else:
                row[name] = float(np.corrcoef(x, y)[0, 1])
        out[k] = row
    return out


def write_plots(records: dict[int, dict], n_runs: int, plots_dir: str) -> list[str]:
    """Histograms of the terminal errors, final speed and solve times, and error scatter
    plots (report units, Table 2 bounds dashed); returns the files written."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(plots_dir, exist_ok=True)
    recs = [records[i] for i in sorted(records) if i < n_runs]
    meco = [r for r in recs if r.get("status") == "ok" and r.get("terminal_errors")]
    files = []

    def col(k):
        unit, scale, _ = TABLE2_BOUNDS[k]
        return np.array([r["terminal_errors"][k] / scale for r in meco], dtype=float)

    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, k in zip(axes.ravel(), ERRORS):
        unit, _, bound = TABLE2_BOUNDS[k]
        ax.hist(col(k), bins=max(5, min(40, len(meco) // 2 or 1)), color="tab:blue")
        for s in (-bound, bound):
            ax.axvline(s, ls="--", color="tab:red")
        ax.set_xlabel(f"{k} error [{unit}]")
        ax.set_ylabel("runs")
    fig.suptitle(f"Terminal errors at MECO ({len(meco)} runs; dashed: Table 2 bounds)")
    fig.tight_layout()
    files.append(os.path.join(plots_dir, "terminal_errors_hist.png"))
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (kx, ky) in zip(axes, (("lateral_position", "altitude"),
                                  ("lateral_velocity", "flight_path_angle"))):
        ax.scatter(col(kx), col(ky), s=12)
        bx, by = TABLE2_BOUNDS[kx][2], TABLE2_BOUNDS[ky][2]
        ax.plot([-bx, bx, bx, -bx, -bx], [-by, -by, by, by, -by], "--", color="tab:red")
        ax.set_xlabel(f"{kx} [{TABLE2_BOUNDS[kx][0]}]")
        ax.set_ylabel(f"{ky} [{TABLE2_BOUNDS[ky][0]}]")
    fig.suptitle("Terminal error scatter (dashed: Table 2 box)")
    fig.tight_layout()
    files.append(os.path.join(plots_dir, "error_scatter.png"))
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].hist([r["terminal_errors"]["speed"] / FT for r in meco], bins=20, color="tab:green")
    axes[0].set_xlabel("final speed [ft/s]")
    axes[0].set_ylabel("runs")
    st = [t for r in recs if r.get("status") == "ok" for t in r.get("solve_times") or []]
    axes[1].hist(st, bins=30, color="tab:gray")
    axes[1].set_xlabel("guidance solve time [s] (wall clock)")
    axes[1].set_ylabel("solves")
    fig.tight_layout()
    files.append(os.path.join(plots_dir, "speed_and_solve_time_hist.png"))
    fig.savefig(files[-1], dpi=100)
    plt.close(fig)
    return files
