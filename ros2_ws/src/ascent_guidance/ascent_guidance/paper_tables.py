"""``scripts/paper-tables``: the paper's Tables 1-2 and Figs. 4-9 (Sec. IV) from our flights.

    scripts/paper-tables [--out DIR] [--sil] [--nodes N] [--cases 1,2,...] [--fig4-nodes N]
                         [--no-figures] [--no-reports] [--quiet]

Flies each selected case open loop (Table 1: the launch solution flown, 1 s command updates)
and closed loop (Table 2: re-solve every 10 s), offline (``runner.fly``) or, with --sil,
through the three ROS node processes (``fly.fly_sil``). Writes into DIR (default
``runs/paper-tables-<YYYYmmdd-HHMMSS>/``):

* ``tables.md``: Tables 1 and 2 in the paper's layout and units (rows Case 1..6; columns
  Altitude ft, Lat. pos. ft, Lat. vel. ft/s, Gamma deg, V_f ft/s), ours beside the paper's.
* ``tables.json``: ``{"open_loop"|"closed_loop": {"1".."6": {altitude_ft,
  lateral_position_ft, lateral_velocity_ft_s, flight_path_angle_deg, final_speed_ft_s}}}``
  (ours; the paper's values under ``"paper"``, run facts under ``"runs"``).
* ``figures/``: Fig. 4 (launch solve, ``--fig4-nodes``, default 33 as in the paper), and if
  case 6 is selected Figs. 5-9 (see :mod:`ascent_guidance.paper_figures`).
* ``runs/case<N>-<open|closed>/``: each flight's FlightLog and report (``report.write_report``).

The 12 offline flights take 1-4 s each and run one after the other (deterministic order,
one process: a pool would save ~15 s of ~50 s); the per-iteration replays of Figs. 4 and 9
(:mod:`ascent_guidance.paper_replay`) take 10-20 s more.
Exit status: 0 if every flight reached MECO, 1 otherwise, 2 on bad arguments.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

from . import paper_data
from .cli import OneLineParser
from .paper_data import COLUMNS, KEYS

REPO = os.environ.get("ASCENT_REPO") or os.path.abspath(
    os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "..", ".."))


class PaperTablesError(RuntimeError):
    """A run of the tables could not be completed (the message is the one line printed)."""


def parse_cases(text: str) -> list[int]:
    """'1,2,6' or '1-6' -> sorted case numbers in 1..6 (one-line error otherwise)."""
    out: set[int] = set()
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                a, b = (int(x) for x in part.split("-", 1))
                out.update(range(a, b + 1))
            else:
                out.add(int(part))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a list of case numbers (e.g. 1,2,6 or 1-6)") from None
    if not out or min(out) < 1 or max(out) > 6:
        raise argparse.ArgumentTypeError(f"{text!r} out of range [1, 6]")
    return sorted(out)


def fly_one(case: int, closed_loop: bool, nodes: int, sil: bool, run_dir: str, record=False,
            vehicle=None, timeout_s: float = 600.0):
    """One flight -> (FlightLog, RecordingSolver or None). Offline unless ``sil``."""
    if sil:
        from .fly import FlyError, fly_sil
        try:
            log, _ = fly_sil(case, closed_loop, nodes, run_dir, False, timeout_s,
                             progress=lambda s: None)
        except FlyError as exc:
            raise PaperTablesError(f"case {case} {'closed' if closed_loop else 'open'} loop "
                                   f"(SIL): {exc}") from None
        return log, None
    from .fsw import GuidanceConfig
    from .runner import fly
    solver = None
    if record:
        from .paper_replay import RecordingSolver
        solver = RecordingSolver(vehicle, GuidanceConfig(closed_loop=closed_loop, nodes=nodes))
    return fly(case, closed_loop=closed_loop, nodes=nodes, vehicle=vehicle, solver=solver), solver


def table_markdown(rows: dict, paper: dict, number: int, title: str, cases) -> str:
    """One table in the paper's layout: rows Case 1..6, each column ours / paper."""
    head = "| Errors | " + " | ".join(f"{h} (ours) | {h} (paper)" for _, h in COLUMNS) + " |"
    out = [f"### Table {number}: {title}", "", head, "|---|" + "---:|" * (2 * len(COLUMNS))]
    for c in cases:
        ours = rows.get(str(c))
        cells = []
        for k in KEYS:
            o = "no MECO" if ours is None or ours.get(k) is None else f"{ours[k]:.4E}"
            cells += [o, f"{paper[c][k]:.4E}"]
        out.append(f"| Case {c} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def tables_markdown(doc: dict, cases, nodes: int, mode: str) -> str:
    run = doc["runs"]
    lines = ["# Calise, Melamed & Lee (1998), Tables 1-2: ours beside the paper's", "",
             f"{mode} flights, {nodes} collocation nodes per solve, guidance commands every "
             "1.0 s, closed loop re-solves every 10.0 s. Errors at MECO: altitude |R_f| - r_fs, "
             "Lat. pos. R_f . 1_f, Lat. vel. V_f . 1_f, Gamma the flight-path angle; "
             "ft = 0.3048 m. Paper values as printed (its Lat. vel. header says ft; the unit is "
             "ft/s).", "",
             table_markdown(doc["open_loop"], paper_data.TABLE1, 1,
                            "Terminal errors for the open-loop case", cases), "",
             table_markdown(doc["closed_loop"], paper_data.TABLE2, 2,
                            "Terminal errors for the closed-loop case", cases), "",
             "### Runs", "", "| Run | MECO t, s | solves | failed | outer it. (launch) | "
             "solve ms median / max | wall s |", "|---|---:|---:|---:|---:|---:|---:|"]
    for key in sorted(run):
        r = run[key]
        g = r.get("guidance") or {}
        lines.append(f"| {key} | {_fmt(r.get('meco_time_s'), '{:.3f}')} | "
                     f"{g.get('updates', '-')} | {g.get('failed_updates', '-')} | "
                     f"{g.get('outer_iterations_total', '-')} "
                     f"({g.get('launch_outer_iterations', '-')}) | "
                     f"{_fmt(g.get('solve_ms_median'), '{:.1f}')} / "
                     f"{_fmt(g.get('solve_ms_max'), '{:.1f}')} | {_fmt(r.get('wall_s'), '{:.2f}')} |")
    return "\n".join(lines) + "\n"


def _fmt(x, f):
    return "-" if x is None else f.format(x)


def run(out_dir: str, cases, nodes: int = 12, sil: bool = False, figures: bool = True,
        reports: bool = True, fig4_nodes: int = 33, say=print) -> dict:
    """Fly, tabulate and draw; returns the tables.json document."""
    from vehicle_sim.vehicle import load_vehicle

    from .report import ReportError, build_report, write_report
    vehicle = load_vehicle()
    os.makedirs(out_dir, exist_ok=True)
    doc = {"open_loop": {}, "closed_loop": {},
           "paper": {"open_loop": {str(c): dict(paper_data.TABLE1[c]) for c in cases},
                     "closed_loop": {str(c): dict(paper_data.TABLE2[c]) for c in cases}},
           "runs": {}, "mode": "sil" if sil else "offline", "nodes": nodes}
    keep: dict = {}
    failures = []
    for c in cases:
        for closed in (False, True):
            loop = "closed_loop" if closed else "open_loop"
            name = f"case{c}-{'closed' if closed else 'open'}"
            run_dir = os.path.join(out_dir, "runs", name)
            w0 = time.perf_counter()
            log, rec = fly_one(c, closed, nodes, sil, run_dir, record=(figures and c == 6),
                               vehicle=vehicle)
            wall = time.perf_counter() - w0
            if c == 6:
                keep[closed] = (log, rec)
            try:
                rep = build_report(log, vehicle)
            except ReportError as exc:
                failures.append(f"{name}: {exc}")
                doc[loop][str(c)] = None
                doc["runs"][name] = {"status": log.meta.get("status"), "wall_s": wall}
                say(f"{name}: no MECO ({log.meta.get('status')}), {wall:.2f} s")
                continue
            doc[loop][str(c)] = {k: rep["paper_units"][k] for k in KEYS}
            doc["runs"][name] = {"status": rep["status"], "meco_time_s": rep["meco"]["time_s"],
                                 "guidance": rep["guidance"], "events": rep["events"],
                                 "wall_s": wall}
            if reports:
                log.save(run_dir)
                write_report(log, run_dir, vehicle)
            pu = rep["paper_units"]
            say(f"{name}: dh={pu['altitude_ft']:+.4g} ft R.1f={pu['lateral_position_ft']:+.4g} ft "
                f"V.1f={pu['lateral_velocity_ft_s']:+.4g} ft/s gamma="
                f"{pu['flight_path_angle_deg']:+.3e} deg Vf={pu['final_speed_ft_s']:.1f} ft/s "
                f"({rep['guidance']['updates']} solves, {wall:.2f} s)")
    with open(os.path.join(out_dir, "tables.json"), "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1, sort_keys=True, allow_nan=False)
        fh.write("\n")
    with open(os.path.join(out_dir, "tables.md"), "w", encoding="utf-8") as fh:
        fh.write(tables_markdown(doc, cases, nodes, "SIL" if sil else "Offline"))
    if figures:
        doc["figures"] = make_figures(os.path.join(out_dir, "figures"), vehicle, keep,
                                      fig4_nodes, say)
    doc["failures"] = failures
    return doc


def make_figures(fig_dir: str, vehicle, keep: dict, fig4_nodes: int, say=print) -> list[str]:
    """Fig. 4 (launch solve replay) and, from the case 6 flights in ``keep``, Figs. 5-9."""
    from .core import Environment, GuidanceProblem
    from .fsw import GuidanceConfig
    from .paper_figures import all_figures
    from .paper_replay import solve_iterations
    w0 = time.perf_counter()
    g = GuidanceConfig()
    R0, V0, m0 = vehicle.initial_state()
    launch = GuidanceProblem(vehicle, 0.0, R0, V0, m0, True,
                             Environment(g.atmosphere, g.gravity, g.wind), fig4_nodes)
    launch_its = solve_iterations(launch)
    kw = {}
    if True in keep and False in keep:
        (olog, orec), (clog, crec) = keep[False], keep[True]
        kw = {"open_log": olog, "closed_log": clog}
        if orec is not None and crec is not None:
            calls = crec.per_solution()          # one per update (a retry replaces its try)
            kw["open_results"] = [r for _, _, r in orec.per_solution()]
            kw["closed_results"] = [r for _, _, r in calls]
            if all(p is not None for p, _, _ in calls):
                kw["update_its"] = [solve_iterations(p, ws, r) for p, ws, r in calls]
    paths = all_figures(fig_dir, launch_its=launch_its, launch_nodes=fig4_nodes, **kw)
    say(f"figures: {', '.join(os.path.basename(p) for p in paths)} ({time.perf_counter() - w0:.1f} s)")
    return paths


def main(argv=None) -> int:
    ap = OneLineParser(prog="paper-tables", description="the paper's Tables 1-2 and "
                                 "Figs. 4-9 from open- and closed-loop flights of cases 1-6")
    ap.add_argument("--out", metavar="DIR", help="output directory "
                    "(default runs/paper-tables-<timestamp>/)")
    ap.add_argument("--sil", action="store_true",
                    help="fly through the ROS node processes (scripts/fly's SIL) instead of offline")
    ap.add_argument("--nodes", type=int, default=12, help="collocation nodes (default 12)")
    ap.add_argument("--cases", type=parse_cases, default=list(range(1, 7)), metavar="LIST",
                    help="cases to fly, e.g. 1,2,6 or 1-6 (default 1-6)")
    ap.add_argument("--fig4-nodes", type=int, default=33,
                    help="nodes of the Fig. 4 launch solve (default 33, as in the paper)")
    ap.add_argument("--no-figures", action="store_true", help="tables only")
    ap.add_argument("--no-reports", action="store_true",
                    help="do not write each flight's log and report under runs/")
    ap.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    a = ap.parse_args(argv)
    from .fsw import FswConfigError, GuidanceConfig
    for opt, n in (("--nodes", a.nodes), ("--fig4-nodes", a.fig4_nodes)):
        try:
            GuidanceConfig(nodes=n)
        except FswConfigError as exc:
            print(f"paper-tables: error: {str(exc).replace('GuidanceConfig.nodes', opt)}",
                  file=sys.stderr)
            return 2
    out = a.out or os.path.join(REPO, "runs", f"paper-tables-{time.strftime('%Y%m%d-%H%M%S')}")
    if os.path.exists(out) and os.listdir(out):
        print(f"paper-tables: error: output directory {out} exists and is not empty",
              file=sys.stderr)
        return 1
    say = (lambda s: None) if a.quiet else (lambda s: print(s, flush=True))
    w0 = time.perf_counter()
    try:
        doc = run(out, a.cases, nodes=a.nodes, sil=a.sil, figures=not a.no_figures,
                  reports=not a.no_reports, fig4_nodes=a.fig4_nodes, say=say)
    except PaperTablesError as exc:
        print(f"paper-tables: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("paper-tables: error: interrupted", file=sys.stderr)
        return 1
    say(f"wrote {out}/ (tables.md, tables.json{', figures/' if not a.no_figures else ''}"
        f"{', runs/' if not a.no_reports else ''}) in {time.perf_counter() - w0:.1f} s")
    for f in doc["failures"]:
        print(f"paper-tables: error: {f}", file=sys.stderr)
    return 1 if doc["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
