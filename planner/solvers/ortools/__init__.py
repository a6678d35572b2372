"""``-m ortools``: OR-Tools' routing solver as a peer method (see :mod:`.solver`)."""

from planner.solvers.ortools.solver import OrtoolsParams, solve_ortools

__all__ = ["OrtoolsParams", "solve_ortools"]
