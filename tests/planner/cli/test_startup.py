"""Every ``planner`` command starts light: the CLI module imports no heavy solver stack.

Solvers, the bound, plotting and the RL stage load their libraries on first use; a
command that does not need them (``validate``, ``schema``, ``evaluate``) never pays.
"""

from __future__ import annotations

import subprocess
import sys

from tests.helpers import ROOT

HEAVY = ("numba", "torch", "stable_baselines3", "ortools", "scipy", "matplotlib", "ray")


def test_importing_the_cli_loads_no_heavy_library() -> None:
    code = (
        f"import sys, planner.cli.main; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ""
