"""Dask driver of a dispersion campaign: runs 0..N-1 on a Dask distributed cluster, results
streamed to the :class:`~.store.ResultStore` as they finish, then the summary.

* Cluster: by default a ``LocalCluster(n_workers=W, threads_per_worker=1, processes=True,
  dashboard_address=None, host="127.0.0.1")`` (loopback only, no dashboard; the scheduler's
  plain HTTP health/metrics endpoint still listens, on 127.0.0.1), or an existing scheduler
  by address (``tcp://HOST:PORT``, HOST a name, an IPv4 address or [IPv6]; its workers,
  on any machine, must import ``ascent_guidance`` and ``vehicle_sim`` of the same code as
  this checkout). Dask moves pickles: connect only to a cluster you trust.
* Workers checked before the first run (:func:`check_workers`): an existing scheduler gets
  ``worker_wait_s`` (default WORKER_WAIT_S) for a first worker to join; every worker must
  import the flight code and have this checkout's code fingerprint
  (:func:`.flight.code_fingerprint`), otherwise nothing is flown and the error names a
  worker (so the runs of (seed, run_id) stay those of one code version). A worker that
  joins later is caught by its first record (each record carries its worker's fingerprint):
  that record is not stored and the campaign stops with the error (the records so far are
  kept; a rerun resumes).
* A rerun that would add runs of this checkout's code to records of other code in the same
  directory is refused before the cluster starts (``allow_mixed_code``, ``--allow-mixed-code``:
  add them anyway; campaign.json's code_versions then counts the records of each).
* Each run is a pure function of (seed, run_id, case, nodes, dispersion model)
  (:func:`.flight.run_one`), so the records do not depend on the worker count or the order
  in which runs finish. A run that raises, or whose worker dies, is recorded as failed.
* Throughput (``runs_per_s``) = runs flown by this invocation / wall time from the first
  submission to the last result (cluster start-up excluded, reported separately).
"""
from __future__ import annotations

import logging
import math
import os
import re
import sys
import time
import uuid
import warnings
from dataclasses import dataclass, field

from .dispersion import SEED_MAX, DispersionModel
from .errors import CampaignError
from .flight import RunSpec, code_fingerprint, failed_record, run_one
from .store import ResultStore
from .summary import code_versions, summarize, write_plots

__all__ = ["CampaignConfig", "CampaignResult", "run_campaign", "check_workers", "MAX_RUNS",
           "MAX_WORKERS", "WORKER_WAIT_S", "MAX_WORKER_WAIT_S"]

MAX_RUNS = 1_000_000
MAX_WORKERS = 256
WORKER_WAIT_S = 60.0     # an existing scheduler: time for a first worker to join
MAX_WORKER_WAIT_S = 86400.0
_ADDR = re.compile(r"^tcp://([A-Za-z0-9.\-]+|\[[0-9A-Fa-f:]+\]):(\d{1,5})$")


def _int(where, v, lo, hi):
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise CampaignError(f"{where}: {v!r} out of range [{lo}, {hi}]")


@dataclass(frozen=True)
class CampaignConfig:
    """One campaign: ``runs`` flights of base ``case`` with ``nodes`` collocation nodes."""

    runs: int
    out: str
    seed: int = 0
    case: int = 1
    nodes: int = 12
    model: DispersionModel = field(default_factory=DispersionModel)
    workers: int | None = None          # LocalCluster size (default: os.cpu_count())
    scheduler: str | None = None        # tcp://HOST:PORT of an existing cluster
    retry_failed: bool = False
    progress: bool = True
    plots: bool = True
    worker_wait_s: float = WORKER_WAIT_S   # existing scheduler: wait for a first worker
    allow_mixed_code: bool = False      # add runs to records of another code version

    def __post_init__(self) -> None:
        _int("runs", self.runs, 1, MAX_RUNS)
        _int("seed", self.seed, 0, SEED_MAX)
        _int("case", self.case, 1, 6)
        _int("nodes", self.nodes, 4, 200)
        if self.workers is not None and self.scheduler is not None:
            raise CampaignError("workers: give either --workers or --scheduler, not both")
        if self.workers is not None:
            _int("workers", self.workers, 1, MAX_WORKERS)
        if self.scheduler is not None:
            m = _ADDR.match(self.scheduler) if isinstance(self.scheduler, str) else None
            if m is None or not 1 <= int(m.group(2)) <= 65535:
                raise CampaignError(f"scheduler: {self.scheduler!r} is not tcp://HOST:PORT "
                                    "(PORT in [1, 65535])")
        if not isinstance(self.model, DispersionModel):
            raise CampaignError("model: expected a DispersionModel")
        if not isinstance(self.allow_mixed_code, bool):
            raise CampaignError(f"allow_mixed_code: {self.allow_mixed_code!r} is not true/false")
        w = self.worker_wait_s
        if (isinstance(w, bool) or not isinstance(w, (int, float))
                or not 1.0 <= w <= MAX_WORKER_WAIT_S):
            # (distributed reads a timeout of 0 as no timeout: it would wait forever)
            raise CampaignError(f"worker_wait_s: {w!r} out of range [1, {MAX_WORKER_WAIT_S:g}]")

    def manifest(self) -> dict:
        return {"case": self.case, "nodes": self.nodes, "seed": self.seed,
                "dispersions": self.model.describe()}


@dataclass
class CampaignResult:
    """Outcome of :func:`run_campaign` (scipy-style)."""

    success: bool                 # every requested run is recorded
    status: str                   # 'complete' | 'interrupted'
    message: str
    n_runs: int
    n_flown: int                  # runs flown by this invocation
    n_skipped: int                # runs already in runs.jsonl
    n_failed: int                 # failed records among runs 0..n_runs-1
    wall_time_s: float            # submission of the first run to the last result
    startup_time_s: float         # cluster start / connection
    runs_per_s: float
    workers: int
    summary: dict = field(default_factory=dict)
    summary_path: str = ""


def _cluster(cfg: CampaignConfig):
    """(client, cluster or None)."""
    from distributed import Client, LocalCluster
    if cfg.scheduler is not None:
        try:
            return Client(cfg.scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as exc:
            raise CampaignError(f"scheduler: cannot connect to {cfg.scheduler} "
                                f"({type(exc).__name__})") from None
    n = cfg.workers if cfg.workers is not None else (os.cpu_count() or 1)
    with warnings.catch_warnings():
        # the scheduler's HTTP endpoint falls back to a free port if 8787 is taken: no news
        warnings.filterwarnings("ignore", message="Port 8787 is already in use")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, host="127.0.0.1",
                               silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _worker_code() -> str:
    """On a worker: import the flight code (part of the start-up, not of the throughput)
    and return its code fingerprint."""
    import ascent_guidance.core  # noqa: F401
    import ascent_guidance.runner  # noqa: F401
    import vehicle_sim.simulator  # noqa: F401
    return code_fingerprint()


def check_workers(versions: dict, local: str) -> str | None:
    """The error for ``versions`` {worker address: code fingerprint, or the exception the
    check raised there} against this checkout's fingerprint ``local``; None if all match."""
    if not versions:
        return "workers: the cluster has no workers"
    bad = {a: v for a, v in versions.items() if v != local}
    if not bad:
        return None
    addr = sorted(bad)[0]
    v = bad[addr]
    more = f" (and {len(bad) - 1} more of {len(versions)} workers)" if len(bad) > 1 else ""
    if not isinstance(v, BaseException):
        return (f"workers: {addr}{more} flies code {v}, this checkout is {local}: start the "
                "workers from the same commit")
    first = str(v).splitlines()[0] if str(v) else ""
    # dask hands back a worker's error it cannot unpickle as Exception(repr(error))
    detail = first if type(v) is Exception else f"{type(v).__name__}: {first}"
    if isinstance(v, OSError):           # CommClosedError, connect timeouts
        return f"workers: {addr}{more} did not answer the code check ({detail})"
    if isinstance(v, ImportError) or detail.startswith(("ModuleNotFoundError", "ImportError")):
        return f"workers: {addr}{more} cannot import the flight code ({detail})"
    # e.g. AttributeError: Can't get attribute '_worker_code': a checkout without this check
    return (f"workers: {addr}{more} runs other code (the code check failed there: {detail}): "
            "start the workers from the same commit")


def _checked_workers(client, cfg: CampaignConfig) -> int:
    """Number of workers, after :func:`check_workers` (raises CampaignError). A worker that
    did not answer because it left during the check is not counted."""
    if cfg.scheduler is not None:
        try:
            client.wait_for_workers(1, timeout=cfg.worker_wait_s)
        except TimeoutError:
            raise CampaignError(f"workers: none joined {cfg.scheduler} within "
                                f"{cfg.worker_wait_s:g} s (--worker-wait)") from None
    versions = client.run(_worker_code, on_error="return")
    if any(isinstance(v, OSError) for v in versions.values()):
        present = client.scheduler_info(n_workers=-1)["workers"]
        versions = {a: v for a, v in versions.items()
                    if not (isinstance(v, OSError) and a not in present)}
    msg = check_workers(versions, code_fingerprint())
    if msg is not None:
        raise CampaignError(msg)
    return len(versions)


def _late_worker_error(client, rec: dict, local: str, n_recorded: int) -> CampaignError:
    """The error for a record flown by other code than ``local`` (a worker that joined
    after the start): names the worker if the check finds it."""
    try:
        msg = check_workers(client.run(_worker_code, on_error="return"), local)
    except Exception:  # noqa: BLE001 - the message below says enough
        msg = None
    msg = msg or f"workers: run {rec.get('run_id')} was flown by code {rec.get('code')}, " \
                 f"this checkout is {local}"
    return CampaignError(f"{msg} (a worker that joined after the start; its record is not "
                         f"stored, {n_recorded} runs recorded: rerun to resume)")


def _check_recorded_code(done: dict, store: ResultStore) -> None:
    """Refuse (CampaignError, the store closed) to add runs of this checkout's code to
    ``done`` records of other code."""
    local = code_fingerprint()
    other = {c: n for c, n in code_versions(done.values()).items() if c not in (local, "None")}
    if other:
        store.close()
        c, n = max(other.items(), key=lambda kv: kv[1])
        raise CampaignError(
            f"out: {store.runs_path} holds {sum(other.values())} records of other code "
            f"({n} of {c}), this checkout is {local}: use another --out, or "
            "--allow-mixed-code to add to them")


def run_campaign(cfg: CampaignConfig) -> CampaignResult:
    """Run (or resume) the campaign ``cfg`` (see the module docstring); a progress bar on
    stderr unless ``cfg.progress`` is false."""
    store = ResultStore(cfg.out)
    done = store.open(cfg.manifest())
    if cfg.retry_failed:
        finished = {i for i, r in done.items() if r.get("status") == "ok"}
    else:
        finished = set(done)
    todo = [i for i in range(cfg.runs) if i not in finished]
    n_skipped = cfg.runs - len(todo)
    if todo and not cfg.allow_mixed_code:
        _check_recorded_code(done, store)
    flown = 0
    status = "complete"
    t_start = t_sub = time.perf_counter()
    t_end = t_sub
    n_workers = 0
    try:
        if todo:
            from distributed import as_completed
            from tqdm import tqdm
            client, cluster = _cluster(cfg)
            try:
                n_workers = _checked_workers(client, cfg)
                t_sub = time.perf_counter()
                specs = [RunSpec(cfg.seed, i, cfg.case, cfg.nodes, cfg.model) for i in todo]
                token = uuid.uuid4().hex[:12]   # unique keys on a shared scheduler
                futs = client.map(run_one, specs,
                                  key=[f"campaign-{token}-run-{i}" for i in todo], pure=False)
                ids = {f.key: i for f, i in zip(futs, todo)}
                bar = tqdm(total=cfg.runs, initial=n_skipped, unit="run", file=sys.stderr,
                           disable=not cfg.progress, dynamic_ncols=True, desc="campaign")
                local = code_fingerprint()
                try:
                    for fut in as_completed(futs):
                        i = ids[fut.key]
                        try:
                            rec = fut.result()
                        except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker
                            rec = failed_record(cfg.seed, i, exc)
                        if rec.get("code") not in (None, local):
                            raise _late_worker_error(client, rec, local, n_skipped + flown)
                        store.append(rec)
                        flown += 1
                        bar.update(1)
                        if rec.get("status") != "ok":
                            bar.write(f"campaign: run {i} failed: {rec.get('error')}",
                                      file=sys.stderr)
                        fut.release()
                finally:
                    bar.close()
                t_end = time.perf_counter()
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    except KeyboardInterrupt:
        status = "interrupted"
        t_end = time.perf_counter()
    finally:
        store.close()
    records = store.records()
    wall = t_end - t_sub
    summary = summarize(records, cfg.runs)
    rate = flown / wall if flown and wall > 0 else math.nan
    earlier = store.previous_summary().get("invocations")
    this = {"flown": flown, "skipped": n_skipped, "status": status, "wall_time_s": wall,
            "startup_time_s": t_sub - t_start, "runs_per_s": rate, "workers": n_workers,
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    summary.update({
        "format": "ascent_guidance.campaign.summary/1",
        "campaign": {"runs": cfg.runs, "seed": cfg.seed, "case": cfg.case, "nodes": cfg.nodes,
                     "scheduler": cfg.scheduler or "LocalCluster", "workers": n_workers},
        "dispersions": cfg.model.describe(),
        "this_invocation": this,
        "invocations": (earlier if isinstance(earlier, list) else []) + [this]})
    if cfg.plots and status == "complete":
        summary["plots"] = [os.path.relpath(p, cfg.out)
                            for p in write_plots(records, cfg.runs, store.plots_dir)]
    path = store.write_summary(summary)
    ok = status == "complete" and all(i in records for i in range(cfg.runs))
    return CampaignResult(
        success=ok, status=status,
        message=f"{cfg.runs} runs: {flown} flown, {n_skipped} skipped, "
                f"{summary['n_failed']} failed",
        n_runs=cfg.runs, n_flown=flown, n_skipped=n_skipped, n_failed=summary["n_failed"],
        wall_time_s=wall, startup_time_s=t_sub - t_start, runs_per_s=rate, workers=n_workers,
        summary=summary, summary_path=path)
