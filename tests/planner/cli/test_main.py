"""CLI smoke tests through subprocess: exit codes, outputs, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import DATA, ROOT, TSPLIB, WORKED
from tests.helpers import run_planner as run


def test_solve_then_evaluate_json(tmp_path: Path):
    out = tmp_path / "s.json"
    png = tmp_path / "s.png"
    res = run("solve", ROOT / "instances/paper-m.json", "-m", "greedy", "-o", out, "--plot", png)
    assert res.returncode == 0, res.stderr
    assert "FEASIBLE" in res.stdout
    assert png.stat().st_size > 1000
    ev = run("evaluate", ROOT / "instances/paper-m.json", out, "--json")
    assert ev.returncode == 0, ev.stderr
    metrics = json.loads(ev.stdout)
    assert metrics["feasible"] is True
    saved = json.loads(out.read_text())
    assert saved["metrics"]["score"] == metrics["score"]
    for key in (
        "score",
        "total_reward",
        "mean_delivery_min",
        "makespan_min",
        "route_min",
        "balance_ratio",
        "total_flight_min",
        "truck_travel_min",
        "truck_wait_min",
        "served",
        "violations",
    ):
        assert key in metrics


def test_same_seed_same_file(tmp_path: Path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path in (a, b):
        assert (
            run(
                "solve", ROOT / "instances/paper-s.json", "-m", "greedy", "--seed", "4", "-o", path
            ).returncode
            == 0
        )
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize(
    "name", ["unknown_field", "duplicate_id", "point_inside_obstacle", "nan_coordinate"]
)
def test_bad_instance_exits_2_with_one_line(name):
    path = DATA / "invalid" / f"{name}.json"
    res = run("validate", path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0]
    assert "Traceback" not in res.stderr
    assert run("solve", path, "-m", "greedy").returncode == 2


def test_every_invalid_file_exits_2(capsys: pytest.CaptureFixture[str]):
    # In-process through the console entry point (the subprocess path is covered above).
    from planner.cli.main import main

    for path in sorted((DATA / "invalid").glob("*.json")):
        assert main(["validate", str(path)]) == 2, path
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(path) in err, err


def test_bad_arguments_exit_2():
    assert run("solve", ROOT / "instances/tiny.json", "-m", "nope").returncode == 2
    assert run("solve", ROOT / "instances/tiny.json", "--time-limit", "0").returncode == 2
    assert run("solve").returncode == 2
    assert run("evaluate", ROOT / "instances/tiny.json", ROOT / "missing.json").returncode == 2


def test_infeasible_solution_evaluates_with_exit_3():
    res = run(
        "evaluate",
        WORKED / "example.instance.json",
        WORKED / "example.bad-path.solution.json",
        "--json",
    )
    assert res.returncode == 3
    assert json.loads(res.stdout)["violations"] == [["bad_path", "c0"]]


def test_generate_matches_bundled_instance(tmp_path: Path):
    out = tmp_path / "paper-s.json"
    res = run("generate", "--preset", "paper-s", "--seed", "1", "-o", out)
    assert res.returncode == 0, res.stderr
    assert out.read_bytes() == (ROOT / "instances/paper-s.json").read_bytes()
    knobs = run(
        "generate",
        "--preset",
        "paper-s",
        "--seed",
        "2",
        "--trucks",
        "3",
        "--customers-per-stop",
        "1",
        "2",
        "-o",
        out,
    )
    assert knobs.returncode == 0, knobs.stderr
    data = json.loads(out.read_text())
    assert len(data["trucks"]) == 3
    assert run("generate", "--preset", "paper-xl", "-o", out).returncode == 2
    short = run("generate", "--preset", "paper-s", "--horizon-min", "240", "-o", out)
    assert short.returncode == 0, short.stderr
    assert json.loads(out.read_text())["reward_decay"]["horizon_min"] == 240.0
    bad = run("generate", "--preset", "paper-s", "--horizon-min", "-1", "-o", out)
    assert bad.returncode == 2 and "--horizon-min" in bad.stderr


def _write(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data))
    return path


def test_mip_on_balance_infeasible_instance_exits_3(tmp_path: Path):
    # One parking point, two trucks parked at the depot: whichever truck takes the stop,
    # the other's route time is 0, so no plan meets max T <= 1.3 min T.
    inst = _write(
        tmp_path / "unbalanced.json",
        {
            "schema_version": 1,
            "name": "unbalanced",
            "trucks": [
                {"id": "t0", "start": [0, 0], "end": [0, 0], "drones": 1},
                {"id": "t1", "start": [0, 0], "end": [0, 0], "drones": 1},
            ],
            "parking_points": [{"id": "p0", "x": 3.0, "y": 0.0}],
            "customers": [{"id": "c0", "x": 3.0, "y": 1.0, "parking_point": "p0"}],
        },
    )
    out = tmp_path / "best.json"
    res = run("solve", inst, "-m", "mip", "--time-limit", "20", "-o", out)
    assert res.returncode == 3, res.stdout + res.stderr
    assert "INFEASIBLE" in res.stdout
    assert json.loads(out.read_text())["status"] == "INFEASIBLE"


def test_place_on_instance_without_parking_points(tmp_path: Path):
    data = json.loads((ROOT / "instances/paper-s.json").read_text())
    data["parking_points"] = []
    for c in data["customers"]:
        c.pop("parking_point", None)
    bare = _write(tmp_path / "bare.json", data)
    assert run("validate", bare).returncode == 2  # nobody is in range without parking points
    out = tmp_path / "placed.json"
    res = run("place", bare, "-o", out)
    assert res.returncode == 0, res.stderr
    assert "after" in res.stdout
    assert run("validate", out).returncode == 0
    assert json.loads(out.read_text())["parking_points"]


def test_import_tsplib_then_solve(tmp_path: Path):
    tsp = TSPLIB / "eil51.tsp"
    out = tmp_path / "eil51.json"
    res = run("import-tsplib", tsp, "-o", out)
    assert res.returncode == 0, res.stderr
    data = json.loads(out.read_text())
    assert len(data["parking_points"]) == 51 and data["customers"] == []
    assert data["objective"]["makespan"] == 1.0 and data["balance_tolerance"] is None
    solved = run("solve", out, "-m", "greedy", "--json")
    assert solved.returncode == 0, solved.stderr
    assert json.loads(solved.stdout)["makespan_min"] > 400  # eil51's optimum is 426


def test_solve_param_reaches_the_solver():
    res = run(
        "solve", ROOT / "instances/paper-s.json", "-m", "heuristic", "--param", "max_iterations=5"
    )
    assert res.returncode == 0, res.stderr
    rows = [line for line in res.stdout.splitlines() if "iterations" in line]
    assert len(rows) == 1 and rows[0].split()[-2] == "5", rows  # "│ iterations │ 5 │"


def test_solve_unknown_param_exits_2_with_one_line_naming_it():
    res = run("solve", ROOT / "instances/tiny.json", "-m", "heuristic", "--param", "bogus=1")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "params.bogus" in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_solve_param_of_the_wrong_type_exits_2():
    res = run("solve", ROOT / "instances/tiny.json", "-m", "greedy", "--param", "sweep_starts=x")
    assert res.returncode == 2
    assert "params.sweep_starts" in res.stderr and "Traceback" not in res.stderr


def test_solve_param_without_equals_exits_2():
    res = run("solve", ROOT / "instances/tiny.json", "-m", "heuristic", "--param", "nonsense")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "nonsense" in lines[0], res.stderr


def test_solve_help_lists_each_methods_params():
    res = run("solve", "--help")
    assert res.returncode == 0, res.stderr
    assert "--param" in res.stdout
    assert "sweep_starts=12" in res.stdout and "max_iterations=null" in res.stdout


@pytest.mark.parametrize("algo", ["mappo", "matd3"])
def test_train_on_a_gpu_that_is_not_there_exits_2_with_one_line(algo: str, tmp_path: Path):
    import torch

    if torch.cuda.is_available():
        pytest.skip("torch sees a GPU here")
    out = tmp_path / algo
    res = run("train", "--algo", algo, "--device", "cuda", "--timesteps", "64", "--out", out)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "device" in lines[0] and "cuda" in lines[0], res.stderr
    assert "Traceback" not in res.stderr and not out.exists()
