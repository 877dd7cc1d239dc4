"""scripts/campaign: bad arguments exit 2 with one line on stderr (before any flight)."""
import os
import subprocess

import pytest

from ascent_guidance.campaign import DispersionModel, ResultStore

CAMPAIGN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                        "campaign")


def run(*args):
    return subprocess.run([CAMPAIGN, *args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("args,word", [
    ([], "--runs"),
    (["--runs", "0"], "--runs: 0 out of range [1, 1000000]"),
    (["--runs", "ten"], "--runs: 'ten' is not an integer"),
    (["--runs", "2", "--workers", "0"], "--workers: 0 out of range"),
    (["--runs", "2", "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "not allowed"),
    (["--runs", "2", "--scheduler", "http://127.0.0.1:8786"], "tcp://HOST:PORT"),
    (["--runs", "2", "--scheduler", "tcp://127.0.0.1:99999"], "PORT in [1, 65535]"),
    (["--runs", "2", "--scheduler", "tcp://bad host:8786"], "tcp://HOST:PORT"),
    (["--runs", "2", "--scheduler", "tcp://127.0.0.1:1"], "scheduler: cannot connect"),
    (["--runs", "2", "--workers", "1", "--worker-wait", "5"],
     "--worker-wait: only with --scheduler"),
    (["--runs", "2", "--scheduler", "tcp://127.0.0.1:1", "--worker-wait", "0"],
     "--worker-wait: 0 out of range [1, 86400]"),
    (["--runs", "2", "--case", "7"], "--case: 7 out of range [1, 6]"),
    (["--runs", "2", "--nodes", "2"], "--nodes: 2 out of range [4, 200]"),
    (["--runs", "2", "--seed", "-1"], "--seed"),
    (["--runs", "2", "--disable", "thrust,gravity"], "disable: 'gravity' not one of"),
    (["--runs", "2", "--dispersions", "/nonexistent/d.json"], "cannot read"),
    (["--runs", "2", "--bogus"], "unrecognized arguments"),
])
def test_bad_arguments_exit_2_with_one_line(args, word, tmp_path):
    p = run(*args, "--out", str(tmp_path / "c")) if args else run()
    assert p.returncode == 2
    assert p.stdout == ""
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("campaign: error:"), p.stderr
    assert word in err[0]


def test_out_of_another_campaign_or_a_file_is_refused(tmp_path):
    d = str(tmp_path / "c")
    ResultStore(d).open({"case": 1, "nodes": 12, "seed": 5,
                         "dispersions": DispersionModel().describe()})
    p = run("--runs", "2", "--seed", "6", "--out", d)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert "holds another campaign (seed 5 != 6)" in p.stderr
    f = tmp_path / "file"
    f.write_text("x")
    p = run("--runs", "2", "--out", str(f))
    assert p.returncode == 2 and "is not a directory" in p.stderr


def test_help_exits_0():
    p = run("--help")
    assert p.returncode == 0 and "--scheduler" in p.stdout and "--runs" in p.stdout
