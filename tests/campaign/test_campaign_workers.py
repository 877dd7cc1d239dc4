"""scripts/campaign keeps a campaign to one code version: on an existing scheduler it refuses
unfit workers before any flight (none joined, a worker that flies other code: a copy of
ascent_guidance with one changed file, a worker that cannot import the flight code; real
`dask worker` processes, nothing recorded), and a rerun onto records of other code is
refused unless --allow-mixed-code."""
import json
import logging
import os
import shutil
import subprocess
import sys
import time
import warnings

import pytest

import ascent_guidance
from ascent_guidance.campaign.driver import CampaignConfig, check_workers
from ascent_guidance.campaign.errors import CampaignError
from ascent_guidance.campaign.flight import code_fingerprint

CAMPAIGN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                        "campaign")


def test_check_workers_names_the_unfit_worker():
    assert check_workers({"tcp://a:1": "abc", "tcp://b:2": "abc"}, "abc") is None
    assert check_workers({}, "abc") == "workers: the cluster has no workers"
    msg = check_workers({"tcp://a:1": "abc", "tcp://b:2": "def", "tcp://c:3": "xyz"}, "abc")
    assert msg == ("workers: tcp://b:2 (and 1 more of 3 workers) flies code def, this "
                   "checkout is abc: start the workers from the same commit")
    msg = check_workers({"tcp://a:1": ModuleNotFoundError("No module named 'vehicle_sim'")},
                        "abc")
    assert msg == ("workers: tcp://a:1 cannot import the flight code (ModuleNotFoundError: "
                   "No module named 'vehicle_sim')")
    msg = check_workers({"tcp://a:1": ConnectionResetError("gone")}, "abc")
    assert msg == "workers: tcp://a:1 did not answer the code check (ConnectionResetError: gone)"


@pytest.mark.parametrize("wait", [0, 0.5, -1, 86401, True, "60"])
def test_worker_wait_out_of_range_is_refused(wait, tmp_path):
    # (0 would be no timeout at all for distributed: a campaign waiting forever)
    with pytest.raises(CampaignError, match=r"worker_wait_s: .* out of range \[1, 86400\]"):
        CampaignConfig(runs=1, out=str(tmp_path), scheduler="tcp://127.0.0.1:8786",
                       worker_wait_s=wait)


def test_allow_mixed_code_must_be_a_bool(tmp_path):
    with pytest.raises(CampaignError, match="allow_mixed_code: 'yes' is not true/false"):
        CampaignConfig(runs=1, out=str(tmp_path), allow_mixed_code="yes")


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster
    with warnings.catch_warnings():     # the HTTP endpoint moves off a busy 8787: no news
        warnings.filterwarnings("ignore", message="Port 8787 is already in use")
        c = LocalCluster(n_workers=0, dashboard_address=None, host="127.0.0.1",
                         silence_logs=logging.CRITICAL)
    try:
        yield c.scheduler_address
    finally:
        c.close()


def campaign(addr, out, *extra):
    p = subprocess.run([CAMPAIGN, "--no-progress", "--runs", "2", "--scheduler", addr,
                        "--out", out, *extra], capture_output=True, text=True, timeout=240)
    return p.returncode, p.stdout, p.stderr


def nothing_recorded(out):
    runs = os.path.join(out, "runs.jsonl")
    return not os.path.exists(runs) or os.path.getsize(runs) == 0


@pytest.fixture
def worker(scheduler, tmp_path):
    """start(pythonpath, n=1) -> a `dask worker` process joined to ``scheduler`` (then n
    workers in all); its output in tmp_path/worker-<k>.log."""
    from distributed import Client
    procs = []

    def start(pythonpath, n=1):
        env = dict(os.environ, PYTHONPATH=pythonpath)
        log = open(tmp_path / f"worker-{len(procs)}.log", "w", encoding="utf-8")
        p = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", scheduler,
                              "--nthreads", "1", "--no-nanny", "--no-dashboard"], env=env,
                             cwd=tmp_path, stdout=log, stderr=subprocess.STDOUT)
        log.close()
        procs.append(p)
        with Client(scheduler, timeout="10s") as c:
            c.wait_for_workers(n, timeout=60)
        return p

    yield start
    for p in procs:
        p.terminate()
        try:
            p.wait(timeout=30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=30)
    with Client(scheduler, timeout="10s") as c:     # the next test starts with none
        c.retire_workers(list(c.scheduler_info(n_workers=-1)["workers"]))


def other_code(tmp_path, edit):
    """A copy of ascent_guidance (for a worker's PYTHONPATH, first) with edit(driver source)
    applied to campaign/driver.py."""
    copy = tmp_path / "pkgs"
    shutil.copytree(os.path.dirname(ascent_guidance.__file__), copy / "ascent_guidance",
                    ignore=shutil.ignore_patterns("__pycache__"))
    drv = copy / "ascent_guidance" / "campaign" / "driver.py"
    drv.write_text(edit(drv.read_text(encoding="utf-8")), encoding="utf-8")
    return f"{copy}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"


@pytest.mark.slow
def test_no_worker_joined(scheduler, tmp_path):
    out = str(tmp_path / "c")
    rc, so, se = campaign(scheduler, out, "--worker-wait", "1")
    assert rc == 2 and so == "", se
    assert se.strip() == (f"campaign: error: workers: none joined {scheduler} within 1 s "
                          "(--worker-wait)")
    assert nothing_recorded(out)


@pytest.mark.slow
def test_worker_with_other_code_is_refused(scheduler, worker, tmp_path):
    # the same package with one changed line, first on the worker's path
    worker(other_code(tmp_path, lambda src: src + "\n# another version\n"))
    out = str(tmp_path / "c")
    rc, so, se = campaign(scheduler, out)
    assert rc == 2 and so == "", se
    err = se.strip().splitlines()
    assert len(err) == 1, se
    local = code_fingerprint()
    assert err[0].startswith("campaign: error: workers: tcp://127.0.0.1:"), se
    assert " flies code " in err[0] and err[0].endswith(
        f", this checkout is {local}: start the workers from the same commit"), se
    theirs = err[0].split(" flies code ")[1].split(",")[0]
    assert len(theirs) == 12 and theirs != local
    assert nothing_recorded(out)


@pytest.mark.slow
def test_worker_of_a_checkout_without_the_check_is_told_other_code(scheduler, worker, tmp_path):
    # an older commit: its driver has no _worker_code for the check to call
    worker(other_code(tmp_path, lambda src: src.replace("def _worker_code(", "def _old(")))
    out = str(tmp_path / "c")
    rc, so, se = campaign(scheduler, out)
    assert rc == 2 and so == "", se
    err = se.strip().splitlines()
    assert len(err) == 1 and " runs other code (the code check failed there: " in err[0], se
    assert "_worker_code" in err[0] and err[0].endswith("start the workers from the same commit")
    assert nothing_recorded(out)


@pytest.mark.slow
def test_worker_of_other_code_joining_later_stops_the_campaign(scheduler, worker, tmp_path):
    """The first record a late worker of other code returns is not stored; the campaign
    stops with exit 2, the records so far kept (a rerun resumes)."""
    worker(os.environ.get("PYTHONPATH", ""))
    out = str(tmp_path / "c")
    runs = os.path.join(out, "runs.jsonl")
    p = subprocess.Popen([CAMPAIGN, "--no-progress", "--no-plots", "--runs", "12",
                          "--scheduler", scheduler, "--out", out],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 200
    while time.monotonic() < deadline and p.poll() is None and nothing_recorded(out):
        time.sleep(0.05)
    assert p.poll() is None, p.communicate()
    worker(other_code(tmp_path, lambda src: src + "\n# another version\n"), n=2)
    so, se = p.communicate(timeout=240)
    assert p.returncode == 2 and so == "", se
    err = se.strip().splitlines()
    assert len(err) == 1, se
    assert " flies code " in err[0] and "a worker that joined after the start; its record " \
        "is not stored" in err[0] and err[0].endswith("runs recorded: rerun to resume)"), se
    local = code_fingerprint()
    with open(runs, encoding="utf-8") as fh:
        recs = [json.loads(x) for x in fh.read().splitlines()]
    assert 1 <= len(recs) < 12 and all(r["code"] == local for r in recs)
    assert f"{len(recs)} runs recorded" in err[0]


@pytest.mark.slow
def test_worker_without_the_flight_code_is_refused(scheduler, worker, tmp_path):
    worker("")                 # neither ascent_guidance nor vehicle_sim importable
    out = str(tmp_path / "c")
    rc, so, se = campaign(scheduler, out)
    assert rc == 2 and so == "", se
    err = se.strip().splitlines()
    assert len(err) == 1, se
    assert "cannot import the flight code" in err[0] and "ascent_guidance" in err[0], se
    assert nothing_recorded(out)


@pytest.mark.slow
def test_rerun_onto_records_of_other_code_is_refused(tmp_path):
    """A directory whose records were flown by other code (here: the record's fingerprint
    rewritten) is not silently extended; --allow-mixed-code extends it and campaign.json
    counts both versions."""
    out = str(tmp_path / "c")
    base = [CAMPAIGN, "--no-progress", "--no-plots", "--workers", "1", "--out", out]
    p = subprocess.run(base + ["--runs", "1"], capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr
    runs = os.path.join(out, "runs.jsonl")
    with open(runs, encoding="utf-8") as fh:
        rec = json.loads(fh.read())
    local = code_fingerprint()
    assert rec["code"] == local
    rec["code"] = "0123456789ab"
    with open(runs, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(rec, sort_keys=True) + "\n")
    p = subprocess.run(base + ["--runs", "2"], capture_output=True, text=True, timeout=240)
    assert p.returncode == 2 and p.stdout == "", p.stderr
    assert p.stderr.strip() == (
        f"campaign: error: out: {runs} holds 1 records of other code (1 of 0123456789ab), "
        f"this checkout is {local}: use another --out, or --allow-mixed-code to add to them")
    with open(runs, encoding="utf-8") as fh:
        assert [json.loads(x) for x in fh.read().splitlines()] == [rec]    # nothing lost
    # the records alone (no new run) are summarised as before
    p = subprocess.run(base + ["--runs", "1"], capture_output=True, text=True, timeout=240)
    assert p.returncode == 0 and "1 runs: 0 flown, 1 skipped" in p.stdout, p.stderr
    p = subprocess.run(base + ["--runs", "2", "--allow-mixed-code"], capture_output=True,
                       text=True, timeout=240)
    assert p.returncode == 0 and "2 runs: 1 flown, 1 skipped, 0 failed" in p.stdout, p.stderr
    assert "mixes records of 2 code versions" in p.stderr
    with open(os.path.join(out, "campaign.json"), encoding="utf-8") as fh:
        assert json.load(fh)["code_versions"] == {"0123456789ab": 1, local: 1}
