"""The ``planner`` command line: a thin layer over the library API.

Exit status: 0 success, 2 bad input or arguments (one line on stderr, no
traceback), 3 no feasible plan (the best infeasible one is still written).
"""

from __future__ import annotations

import json
import sys
import time
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
import typer.core

from planner.cli.app import EXIT_INFEASIBLE, EXIT_INTERRUPTED, _command, app, console
from planner.cli.live import live_status, stop_on_interrupt
from planner.cli.side_bound import MIN_SECONDS, SideBound
from planner.model.errors import InputError

if TYPE_CHECKING:
    from planner.model.instance import Instance
    from planner.solvers.result import SolveResult


def _method_help() -> str:
    from planner.solvers import SOLVERS

    return "Method: " + ", ".join(sorted(SOLVERS))


def _params_help() -> str:
    """Every method's parameters and defaults (imports the solver modules)."""
    from planner.solvers import SOLVERS, params_class
    from planner.solvers.params import describe

    lines = ["Parameters of each method (--param KEY=VALUE; VALUE is JSON or a plain string):"]
    for method in sorted(SOLVERS):
        try:
            cls = params_class(method)
        except ImportError:
            lines.append(f"{method}: not available")
            continue
        lines.append(f"{method}: {describe(cls) if cls is not None else 'free-form mapping'}")
    return "\n\n".join(lines)


class _SolveCommand(typer.core.TyperCommand):
    """``planner solve``, whose help ends with :func:`_params_help`, made when the help is
    shown: importing every solver at start-up would slow down every command."""

    # Any: typer 0.29 types these with its vendored click, which it does not export.
    def format_help(self, ctx: Any, formatter: Any) -> None:
        self.epilog = _params_help()
        super().format_help(ctx, formatter)


def parse_param_items(items: list[str]) -> dict[str, Any]:
    """``--param KEY=VALUE`` items as a mapping (values by :func:`parse_cli_value`).

    Raises
    ------
    InputError
        For an item without ``=`` or with an empty key.
    """
    from planner.solvers.params import parse_cli_value

    params: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"expected KEY=VALUE, got {item!r}", field="--param")
        params[key.strip()] = parse_cli_value(value)
    return params


#: Seconds kept back from the solver for writing the solution file and printing.
WRITE_RESERVE_S = 0.1
#: ... and for a route picture (importing matplotlib and drawing: ~1.6 s on paper-l).
PLOT_RESERVE_S = 1.6


def _seconds_left(time_limit: float, plotting: bool) -> float:
    """What is left of ``--time-limit`` once the solution is written (and plotted): the
    limit is for the whole process, so start-up (imports, reading the instance) and what
    comes after are taken off. Measured in benchmarks/bench_time_limits.py."""
    import planner

    spent = time.perf_counter() - planner.IMPORTED_AT
    reserve = WRITE_RESERVE_S + (PLOT_RESERVE_S if plotting else 0.0)
    return time_limit - spent - reserve


def _with_side_bound(result: SolveResult, side: SideBound | None) -> SolveResult:
    """``result`` with the bound computed beside it, when there is one and it is tighter.
    A proven optimum needs no other bound: the child is not waited for."""
    if side is None or result.status.value == "OPTIMAL":
        return result
    from planner.solvers.progress import report, report_result

    report(phase="bound")
    found = side.collect()
    if found is None:
        return result
    result = result.with_bound(*found)
    report_result(result.score, result.bound)
    return result


@_command(cls=_SolveCommand)
def solve(
    instance: Annotated[Path, typer.Argument(help="Instance JSON file.")],
    method: Annotated[str | None, typer.Option("-m", "--method", help=_method_help())] = None,
    time_limit: Annotated[float, typer.Option("--time-limit", help="Seconds.")] = 10.0,
    seed: Annotated[int, typer.Option("--seed")] = 0,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write the solution JSON.")
    ] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a route map PNG.")] = None,
    policy: Annotated[Path | None, typer.Option("--policy", help="RL policy (hybrid).")] = None,
    rl_assign: Annotated[
        bool, typer.Option("--rl-assign", help="Let the policy pick drones (hybrid).")
    ] = False,
    param: Annotated[
        list[str] | None,
        typer.Option(
            "--param",
            metavar="KEY=VALUE",
            help="A solver parameter (repeatable); the list is at the end of this help.",
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the evaluation as JSON.")] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No live status line on stderr.")
    ] = False,
    bound: Annotated[
        bool,
        typer.Option(
            "--bound/--no-bound",
            help="Compute a proven upper bound (bound, gap) beside the solver, in a second "
            f"process with the same time limit (limits of {MIN_SECONDS:g} s and more).",
        ),
    ] = True,
) -> int:
    """Solve an instance and print the evaluator's summary.

    Without -m it runs the iterated local search (heuristic): best or tied-best on every
    bundled paper instance at 10 s, and never worse than greedy. A live status line
    (elapsed, best score, bound and gap, iterations) shows on stderr when it is a
    terminal. Ctrl-C stops the search: the best plan so far is written and the exit
    status is 130.
    """
    from planner.io.json_io import load_instance
    from planner.solvers import DEFAULT_METHOD
    from planner.solvers import solve as run_solve

    method = method or DEFAULT_METHOD
    params = _solve_params(method, param or [], policy, rl_assign)
    inst = load_instance(instance)
    if not time_limit > 0:
        raise InputError(f"must be > 0, got {time_limit}", field="time_limit")
    solver_s = max(0.05, _seconds_left(time_limit, plot is not None))
    with (
        SideBound(inst, time.time() + solver_s)
        if bound and solver_s >= MIN_SECONDS
        else nullcontext() as side,
        stop_on_interrupt() as interrupt,
        live_status(method, not quiet),
    ):
        result = run_solve(inst, method, time_limit=solver_s, seed=seed, params=params)
        # the file keeps the solver's own bound: the side bound depends on the clock
        _write_outputs(inst, result, output, plot, interrupt.requested)
        if not interrupt.requested:
            result = _with_side_bound(result, side)
    _print_result(result, as_json)
    if interrupt.requested:
        print("interrupted: wrote the best plan found so far", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0 if result.status.value in ("OPTIMAL", "FEASIBLE") else EXIT_INFEASIBLE


def _solve_params(
    method: str, items: list[str], policy: Path | None, rl_assign: bool
) -> dict[str, Any]:
    """``--param`` items plus the hybrid's own options, checked before the instance is read."""
    from planner.solvers import params_class
    from planner.solvers.params import parse_params

    params = parse_param_items(items)
    if policy is not None:
        params["policy"] = str(policy)
    if rl_assign:
        params["rl_assign"] = True
    cls = params_class(method)
    if cls is not None:
        parse_params(cls, params, method)
    return params


def _write_outputs(
    inst: Instance, result: SolveResult, output: Path | None, plot: Path | None, stopped: bool
) -> None:
    """The solution file (no wall-clock time in it: the same seed gives the same bytes)
    and the route picture."""
    from planner.io.json_io import save_solution

    extra: dict[str, Any] = {
        "status": result.status.value,
        "bound": result.bound,
        "metrics": result.evaluation.to_dict(),
    }
    if stopped:
        extra["note"] = "interrupted (Ctrl-C): the best plan found before the stop"
    solution = replace(result.solution, extra={**result.solution.extra, **extra})
    if output is not None:
        save_solution(solution, output)
    if plot is not None:
        from planner.plotting.routes import save_route_plot

        save_route_plot(inst, solution, plot)


def _print_result(result: SolveResult, as_json: bool) -> None:
    """The evaluator's summary: a table (and the violations), or the metrics as JSON."""
    from planner.cli.tables import result_table

    if as_json:
        extra = {"status": result.status.value, "bound": result.bound, "gap": result.gap}
        print(json.dumps(result.evaluation.to_dict() | extra, indent=1))
        return
    console.print(result_table(result))
    for v in result.evaluation.violations:
        console.print(f"[red]violation[/] {v.code} {' '.join(v.ids)}: {v.message}")


@_command()
def evaluate(
    instance: Annotated[Path, typer.Argument(help="Instance JSON file.")],
    solution: Annotated[Path, typer.Argument(help="Solution JSON file.")],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the spec's metrics as JSON.")
    ] = False,
) -> int:
    """Score a solution with the spec's evaluator (exit 3 when it is infeasible)."""
    from planner.cli.tables import evaluation_table
    from planner.evaluation.evaluator import evaluate as run_evaluate
    from planner.io.json_io import load_instance, load_solution

    inst = load_instance(instance)
    sol = load_solution(solution)
    if sol.instance != inst.name:
        print(
            f"warning: {solution}: solution is for instance {sol.instance!r}, not {inst.name!r}",
            file=sys.stderr,
        )
    ev = run_evaluate(inst, sol)
    if as_json:
        print(json.dumps(ev.to_dict(), indent=1))
    else:
        console.print(evaluation_table(ev))
        for v in ev.violations:
            console.print(f"[red]violation[/] {v.code} {' '.join(v.ids)}: {v.message}")
    return 0 if ev.feasible else EXIT_INFEASIBLE


def _register_other_commands() -> None:
    """Commands kept in their own modules: instance files, RL training/evaluation, and
    comparison reports (registered after ``solve`` and ``evaluate``, in this order)."""
    import planner.cli.bound
    import planner.cli.compare
    import planner.cli.instance_commands  # its commands register on import
    import rl.commands

    planner.cli.bound.register(app)
    rl.commands.register(app)
    planner.cli.compare.register(app)


_register_other_commands()


def main(argv: list[str] | None = None) -> int:
    """Console entry point; returns the exit status."""
    try:
        app(args=argv, prog_name="planner")
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)
    except InputError as err:  # commands registered outside planner.cli (rl's train, rl-eval)
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
