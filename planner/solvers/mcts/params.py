"""The parameters of :func:`planner.solvers.mcts.solve_mcts` and its two designs."""

from __future__ import annotations

from dataclasses import dataclass

from planner.routing.tree import TreeOptions
from planner.solvers.params import ParamError, at_least, between

#: The two designs: UCT over the ILS's perturbation choices, or UCT over route construction.
DESIGNS = ("perturb", "construct")


@dataclass(frozen=True)
class MctsParams(TreeOptions):
    """Parameters of :func:`solve_mcts`: the tree's knobs (:class:`TreeOptions`) and these.

    Attributes
    ----------
    max_iterations
        Tree iterations; ``None`` runs until the time limit. Given, the run is
        deterministic and skips the MIP warm start.
    warm_iterations
        ILS rounds per intensification phase when ``max_iterations`` is given.
    patience
        ILS rounds without a new best before the search turns to the tree.
    mip_max_parking
        Largest instance (parking points) on which the MIP is tried as a warm start.
    mip_share
        Share of the time limit the MIP warm start gets (at least 0.5 s).
    schedules
        ``False``: keep the default stop schedules (see :class:`~.heuristic.HeuristicParams`).
    design
        ``"perturb"``: UCT chooses each ILS round's perturbation
        (:mod:`planner.routing.perturb_tree`; ``max_iterations`` counts those rounds);
        ``"construct"``: ILS until it stagnates, then UCT over route construction.
    choice_exploration
        UCT's constant in the perturbation tree.
    choice_discount
        Per-visit discount of the perturbation tree's rewards (1: plain means).
    """

    max_iterations: int | None = None
    warm_iterations: int = 50
    patience: int = 150
    mip_max_parking: int = 8
    mip_share: float = 0.2
    schedules: bool = True
    design: str = "perturb"
    choice_exploration: float = 1.0
    choice_discount: float = 0.99

    def __post_init__(self) -> None:
        at_least("candidates", self.candidates, 1)
        at_least("rollout_k", self.rollout_k, 1)
        for key in ("widen", "exploration", "temperature", "deviations"):
            at_least(key, getattr(self, key), 0)
        between("guided_share", self.guided_share, 0, 1)
        at_least("max_iterations", self.max_iterations, 0)
        at_least("warm_iterations", self.warm_iterations, 0)
        at_least("patience", self.patience, 0)
        at_least("mip_max_parking", self.mip_max_parking, 0)
        between("mip_share", self.mip_share, 0, 1)
        if self.design not in DESIGNS:
            raise ParamError("design", f"must be one of {', '.join(DESIGNS)}, got {self.design!r}")
        at_least("choice_exploration", self.choice_exploration, 0)
        between("choice_discount", self.choice_discount, 0, 1)
