"""``scripts/campaign``: a dispersion (Monte Carlo) campaign of offline closed-loop flights.

    scripts/campaign --runs N [--workers W | --scheduler tcp://HOST:PORT [--worker-wait S]]
                     [--seed S] [--out DIR] [--case 1..6] [--nodes 4..200] [--dispersions FILE.json]
                     [--disable GROUP[,GROUP]] [--nav-filter kalman|none] [--retry-failed]
                     [--allow-mixed-code] [--no-progress] [--no-plots]

Writes DIR (default ``runs/campaign-case<C>-seed<S>``): manifest.json, runs.jsonl (one line
per run, streamed), campaign.json (dispersion table, rates, percentiles, Table 2 comparison,
sensitivity of the errors to each dispersion, throughput of every invocation) and plots/.
A rerun with the same DIR skips the runs already recorded (and is refused if they were
flown by other code, unless --allow-mixed-code).
Before the first run every worker that has joined must import the flight code of this
checkout (same code fingerprint), else nothing is flown (exit 2, the error names a worker);
a worker of other code joining later stops the campaign at its first result (not stored;
exit 2, the records so far kept).
Exit status: 0 campaign complete (failed runs are results, see campaign.json), 1 interrupted
or the cluster could not run it, 2 bad arguments or unfit workers (one line on stderr).
"""
from __future__ import annotations

import argparse
import math
import signal
import sys

from ..cli import OneLineParser as _Parser
from .errors import CampaignError

PROG = "campaign"


def _ranged(name, lo, hi):
    def conv(text):
        try:
            v = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: {text!r} is not an integer") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name}: {v} out of range [{lo}, {hi}]")
        return v
    conv.__name__ = name
    return conv


def parser() -> argparse.ArgumentParser:
    from .dispersion import GROUPS, SEED_MAX
    from .driver import MAX_RUNS, MAX_WORKER_WAIT_S, MAX_WORKERS, WORKER_WAIT_S
    ap = _Parser(prog=PROG, description="Dispersion campaign of offline closed-loop HG "
                 "flights on Dask (see ascent_guidance.campaign).")
    ap.add_argument("--runs", type=_ranged("--runs", 1, MAX_RUNS), required=True,
                    help="number of runs (run ids 0..N-1)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--workers", type=_ranged("--workers", 1, MAX_WORKERS),
                   help="LocalCluster worker processes (default: CPU count)")
    g.add_argument("--scheduler", help="address of an existing Dask scheduler, tcp://HOST:PORT")
    ap.add_argument("--worker-wait", type=_ranged("--worker-wait", 1, int(MAX_WORKER_WAIT_S)),
                    default=None, metavar="S",
                    help=f"with --scheduler: seconds to wait for a first worker (default "
                         f"{WORKER_WAIT_S:g})")
    ap.add_argument("--seed", type=_ranged("--seed", 0, SEED_MAX), default=0)
    ap.add_argument("--out", help="result directory (default runs/campaign-case<C>-seed<S>)")
    ap.add_argument("--case", type=_ranged("--case", 1, 6), default=1,
                    help="base case of the paper (1..6, default 1)")
    ap.add_argument("--nodes", type=_ranged("--nodes", 4, 200), default=12,
                    help="collocation nodes of every guidance solve (default 12)")
    ap.add_argument("--dispersions", metavar="FILE.json",
                    help="override rows of the dispersion table, e.g. "
                         '{"thrust_factor": {"distribution": "normal", "mean": 1, "sigma": 0.02}}')
    ap.add_argument("--disable", default="", metavar="GROUPS",
                    help=f"comma-separated groups kept nominal: {','.join(GROUPS)}")
    ap.add_argument("--nav-filter", choices=("kalman", "none"), default="kalman",
                    help="navigation: the Kalman filter blending the noisy fixes with the "
                         "accelerometer (default), or the noisy fixes themselves")
    ap.add_argument("--retry-failed", action="store_true", help="re-fly runs recorded as failed")
    ap.add_argument("--allow-mixed-code", action="store_true",
                    help="add runs to a directory whose records were flown by other code")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-plots", action="store_true", help="no plots/")
    return ap


def _fmt(x, spec=".3g"):
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _sigterm(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv=None) -> int:
    ap = parser()
    a = ap.parse_args(argv)
    if a.worker_wait is not None and a.scheduler is None:
        ap.error("--worker-wait: only with --scheduler (a LocalCluster starts its workers)")
    signal.signal(signal.SIGTERM, _sigterm)   # SIGTERM stops like Ctrl-C: records kept
    from .dispersion import load_model
    from .driver import WORKER_WAIT_S, CampaignConfig, run_campaign
    try:
        disabled = tuple(s.strip() for s in a.disable.split(",") if s.strip())
        model = load_model(a.dispersions, disabled, nav_filter=a.nav_filter)
        cfg = CampaignConfig(runs=a.runs, seed=a.seed, case=a.case, nodes=a.nodes, model=model,
                             out=a.out or f"runs/campaign-case{a.case}-seed{a.seed}",
                             workers=a.workers, scheduler=a.scheduler,
                             retry_failed=a.retry_failed, progress=not a.no_progress,
                             plots=not a.no_plots,
                             worker_wait_s=float(a.worker_wait or WORKER_WAIT_S),
                             allow_mixed_code=a.allow_mixed_code)
        res = run_campaign(cfg)
    except CampaignError as exc:
        print(f"{PROG}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - e.g. the cluster did not start: one line
        msg = str(exc).splitlines()[0] if str(exc) else ""
        print(f"{PROG}: error: campaign could not run ({type(exc).__name__}: {msg})",
              file=sys.stderr)
        return 1
    s = res.summary
    te = s["terminal_errors_abs"]

    def p99(k):
        r = te[k]["report"]
        return _fmt(r["p99"] if r else None)
    print(f"campaign: {res.message}; convergence {s['n_converged']}/{s['n_runs']} "
          f"({_fmt(s['convergence_rate'], '.3f')}); p99 |dh| {p99('altitude')} ft, "
          f"|R.1f| {p99('lateral_position')} ft, |V.1f| {p99('lateral_velocity')} ft/s, "
          f"|gamma| {p99('flight_path_angle')} deg; {_fmt(res.runs_per_s)} runs/s on "
          f"{res.workers} workers -> {res.summary_path}")
    if len(s.get("code_versions", {})) > 1:
        print(f"{PROG}: warning: runs.jsonl mixes records of {len(s['code_versions'])} code "
              "versions (see code_versions in campaign.json)", file=sys.stderr)
    if res.status != "complete":
        print(f"{PROG}: interrupted; rerun with the same --out to resume", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
