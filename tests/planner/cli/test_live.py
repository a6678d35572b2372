"""``planner solve`` while it works: a live status line on a terminal, silence elsewhere,
and Ctrl-C that writes the best plan so far and exits 130."""

from __future__ import annotations

import json
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

from planner.evaluation.evaluator import evaluate
from planner.io.json_io import load_instance, load_solution
from tests.helpers import ROOT

PAPER_L = ROOT / "instances" / "paper-l.json"
SOLVE = [sys.executable, "-m", "planner.cli.main", "solve"]


def test_no_progress_output_when_stderr_is_not_a_terminal(tmp_path: Path) -> None:
    cmd = [*SOLVE, str(PAPER_L), "-m", "heuristic", "--time-limit", "1", "-o", str(tmp_path / "s")]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stderr == ""


def _read_pty(fd: int, proc: subprocess.Popen[bytes], seconds: float) -> bytes:
    out = b""
    end = time.monotonic() + seconds
    while time.monotonic() < end and proc.poll() is None:
        ready, _, _ = select.select([fd], [], [], 0.1)
        if ready:
            try:
                out += os.read(fd, 65536)
            except OSError:
                break
    return out


def test_status_line_on_a_terminal(tmp_path: Path) -> None:
    leader, follower = pty.openpty()
    cmd = [
        *SOLVE,
        str(PAPER_L),
        "-m",
        "heuristic",
        "--time-limit",
        "3",
        "-o",
        str(tmp_path / "s.json"),
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    try:
        shown = _read_pty(leader, proc, 60).decode("utf-8", "replace")
    finally:
        proc.wait(timeout=60)
        os.close(leader)
    assert proc.returncode == 0
    assert "heuristic" in shown and "best" in shown and "iterations" in shown, shown[-500:]


def test_quiet_keeps_a_terminal_silent(tmp_path: Path) -> None:
    leader, follower = pty.openpty()
    cmd = [*SOLVE, str(PAPER_L), "-m", "heuristic", "--time-limit", "1", "--quiet",
           "-o", str(tmp_path / "s.json")]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    try:
        shown = _read_pty(leader, proc, 60)
    finally:
        proc.wait(timeout=60)
        os.close(leader)
    assert proc.returncode == 0 and shown.strip() == b""


def test_ctrl_c_writes_the_best_plan_so_far_and_exits_130(tmp_path: Path) -> None:
    out = tmp_path / "interrupted.json"
    proc = subprocess.Popen(
        [*SOLVE, str(PAPER_L), "-m", "heuristic", "--time-limit", "120", "-o", str(out)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    time.sleep(4.0)  # start-up, then the search is running
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    data = json.loads(out.read_text())
    assert data["status"] == "FEASIBLE"
    assert "interrupted" in data["note"]
    instance = load_instance(PAPER_L)
    assert evaluate(instance, load_solution(out)).feasible
