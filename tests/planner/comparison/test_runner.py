"""planner.comparison: every output file, resume without recomputation, HTML, workers, Ray, CLI."""

from __future__ import annotations

import base64
import json
import subprocess
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from planner.comparison import compare
from planner.comparison.rows import COLUMNS, read_rows
from planner.instances.generate import generate, preset_config
from planner.io.json_io import load_solution, save_instance
from planner.model.instance import Instance
from planner.solvers import SOLVERS
from planner.solvers.greedy import solve_greedy
from planner.solvers.result import SolveResult

ROOT = Path(__file__).resolve().parents[3]
CHROMIUM = Path("/usr/bin/chromium")


@pytest.fixture(scope="module")
def instances(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    folder = tmp_path_factory.mktemp("instances")
    second = folder / "tiny2.json"
    save_instance(generate(preset_config("tiny"), 2), second)
    return [str(ROOT / "instances" / "tiny.json"), str(second)]


@pytest.fixture
def counted(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Two methods backed by greedy that record each solve (serial runs only)."""
    calls: list[str] = []

    def make(name: str, starts: int) -> Any:
        def fn(
            inst: Instance, *, time_limit: float, seed: int, params: Mapping[str, Any]
        ) -> SolveResult:
            calls.append(f"{inst.name}/{name}/{seed}")
            res = solve_greedy(
                inst, time_limit=time_limit, seed=seed, params={"sweep_starts": starts}
            )
            return replace(res, method=name)

        return fn

    monkeypatch.setitem(SOLVERS, "greedy_a", make("greedy_a", 12))
    monkeypatch.setitem(SOLVERS, "greedy_b", make("greedy_b", 3))
    return calls


def _run(instances: list[str], out: Path, **kw: Any) -> Any:
    args: dict[str, Any] = {"time_limit": 1.0, "seeds": 2, "out_dir": out, "progress": False}
    return compare(instances, ["greedy_a", "greedy_b"], **(args | kw))


def test_every_output_file(instances: list[str], counted: list[str], tmp_path: Path) -> None:
    res = _run(instances, tmp_path)
    assert res.computed == 8 and res.reused == 0 and len(counted) == 8
    for name in ("results.csv", "results.json", "report.md", "report.html"):
        assert (tmp_path / name).stat().st_size > 0, name
    rows = read_rows(tmp_path / "results.csv")
    assert len(rows) == 8 and set(COLUMNS) <= set(rows[0])
    assert {(r["method"], r["seed"]) for r in rows} == {
        (m, s) for m in ("greedy_a", "greedy_b") for s in (0, 1)
    }
    data = json.loads((tmp_path / "results.json").read_text())
    assert len(data["rows"]) == 8 and data["meta"]["time_limit"] == 1.0
    for r in rows:
        sol = load_solution(tmp_path / r["solution"])
        assert sol.extra["metrics"]["score"] == pytest.approx(r["score"])
        assert isinstance(r["route_min"], dict) and r["status"] in ("FEASIBLE", "NOT_FOUND")
    md = (tmp_path / "report.md").read_text()
    assert "## Summary across instances" in md and "| method |" in md and "**" in md
    assert "figures/routes_" in md and "sha256" in md
    assert list((tmp_path / "figures").glob("gantt_*.png"))


def test_resume_computes_nothing_twice(
    instances: list[str], counted: list[str], tmp_path: Path
) -> None:
    _run(instances, tmp_path)
    assert len(counted) == 8
    again = _run(instances, tmp_path)
    assert again.computed == 0 and again.reused == 8 and len(counted) == 8
    # an interrupted batch: two rows kept and a torn third line -> only the rest is computed
    lines = (tmp_path / "results.csv").read_text().splitlines(keepends=True)
    (tmp_path / "results.csv").write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    counted.clear()
    resumed = _run(instances, tmp_path)
    assert resumed.computed == 6 and resumed.reused == 2 and len(counted) == 6
    assert len(read_rows(tmp_path / "results.csv")) == 8


def test_html_is_self_contained(instances: list[str], counted: list[str], tmp_path: Path) -> None:
    _run(instances, tmp_path)
    html = (tmp_path / "report.html").read_text()
    assert "<table>" in html and "<th>score</th>" in html and "<b>" in html
    assert 'src="data:image/png;base64,' in html
    assert "http://" not in html and "https://" not in html
    blob = html.split('src="data:image/png;base64,', 1)[1].split('"', 1)[0]
    assert base64.b64decode(blob)[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is not installed")
def test_html_renders_in_headless_chromium(
    instances: list[str], counted: list[str], tmp_path: Path
) -> None:
    _run(instances, tmp_path)
    shot = tmp_path / "shot.png"
    subprocess.run(
        [
            str(CHROMIUM),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            f"--screenshot={shot}",
            "--window-size=1280,2000",
            (tmp_path / "report.html").as_uri(),
        ],
        check=True,
        timeout=60,
        capture_output=True,
    )
    assert shot.stat().st_size > 0


def test_workers_give_the_serial_rows(instances: list[str], tmp_path: Path) -> None:
    common: dict[str, Any] = {"time_limit": 1.0, "seeds": 2, "progress": False, "report": False}
    serial = compare(instances[:1], ["greedy"], out_dir=tmp_path / "one", **common)
    parallel = compare(instances[:1], ["greedy"], out_dir=tmp_path / "two", workers=2, **common)
    assert parallel.computed == 2
    key = lambda r: (r["method"], r["seed"])  # noqa: E731
    assert sorted((key(r), r["score"]) for r in serial.rows) == sorted(
        (key(r), r["score"]) for r in parallel.rows
    )


def test_failing_job_is_recorded_and_retried(
    instances: list[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    def broken(inst: Instance, **_: Any) -> SolveResult:
        raise RuntimeError("boom")

    monkeypatch.setitem(SOLVERS, "broken", broken)
    res = compare(
        instances[:1], ["broken"], time_limit=1.0, seeds=1, out_dir=tmp_path, progress=False
    )
    assert res.rows[0]["status"] == "ERROR" and "boom" in res.rows[0]["error"]
    again = compare(
        instances[:1], ["broken"], time_limit=1.0, seeds=1, out_dir=tmp_path, progress=False
    )
    assert again.computed == 1  # errors are not kept as finished


def test_cli_compare(instances: list[str], tmp_path: Path) -> None:
    from planner.cli.main import main

    code = main(
        [
            "compare",
            instances[0],
            "--methods",
            "greedy",
            "--seeds",
            "1",
            "--time-limit",
            "1",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0 and (tmp_path / "report.html").exists()
    assert main(["compare", instances[0], "--methods", "nope", "--out", str(tmp_path)]) == 2


def test_public_api_compare_is_the_function(instances: list[str], tmp_path: Path) -> None:
    import planner.comparison.rows  # noqa: F401  (importing submodules must not shadow it)
    from planner import compare as api_compare

    assert api_compare is compare

    res = api_compare(
        instances[:1],
        ["greedy"],
        time_limit=1.0,
        seeds=1,
        out_dir=tmp_path,
        progress=False,
        report=False,
    )
    assert res.computed == 1


def test_other_params_are_other_jobs(instances: list[str], tmp_path: Path) -> None:
    """A row computed with other solver parameters is not reused, and its plan file is not
    overwritten; the same parameters again are reused."""
    kw: dict[str, Any] = {"time_limit": 1.0, "seeds": 1, "out_dir": tmp_path, "progress": False}
    first = compare(instances[:1], ["greedy"], **kw)
    params = {"greedy": {"sweep_starts": 1}}
    other = compare(instances[:1], ["greedy"], params=params, **kw)
    assert first.computed == 1 and other.computed == 1 and other.reused == 0
    (row,) = other.rows
    assert row["params"] == {"sweep_starts": 1} and first.rows[0]["params"] is None
    assert row["solution"] != first.rows[0]["solution"]
    assert (tmp_path / first.rows[0]["solution"]).exists() and (tmp_path / row["solution"]).exists()
    again = compare(instances[:1], ["greedy"], params=params, **kw)
    assert again.computed == 0 and again.reused == 1
    assert len(read_rows(tmp_path / "results.csv")) == 2


def test_a_results_file_of_another_version_is_set_aside_not_overwritten(
    instances: list[str], tmp_path: Path
) -> None:
    """Its rows cannot be reused (other columns), so they are recomputed, and the old file
    is kept as ``results.csv.old`` (then ``.old2``) byte for byte."""
    old = "instance,method,seed,score\ntiny-s1,greedy,0,46.5\n"
    (tmp_path / "results.csv").write_text(old)
    kw: dict[str, Any] = {"time_limit": 1.0, "seeds": 1, "out_dir": tmp_path, "progress": False}
    res = compare(instances[:1], ["greedy"], **kw)
    assert res.computed == 1 and res.reused == 0
    assert (tmp_path / "results.csv.old").read_text() == old
    assert len(read_rows(tmp_path / "results.csv")) == 1
    (tmp_path / "results.csv").write_text(old + "tiny-s1,greedy,1,46.5\n")
    compare(instances[:1], ["greedy"], **kw)
    assert (tmp_path / "results.csv.old").read_text() == old
    assert (tmp_path / "results.csv.old2").read_text().endswith("1,46.5\n")
