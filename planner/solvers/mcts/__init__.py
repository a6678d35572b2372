"""Monte Carlo tree search (``-m mcts``) in two designs, chosen by ``params['design']``.

``perturb`` (the default): the heuristic's iterated local search from the same greedy
start (or the MIP's plan on small instances, when ``planner.solvers.mip.solver`` beats
it), where UCT decides each round's perturbation -- its kind (near / far relocations,
double bridge), strength, source truck and part of that route -- rewarded by the round's
gain per priced move (:mod:`planner.routing.perturb_tree`). Same moves, local search,
acceptance rule and budget as the heuristic; only the perturbation draw is learned.

``construct``: the search alternates two phases until the time limit:

1. *Intensify*: the heuristic's iterated local search (:mod:`planner.solvers.heuristic`)
   from the incumbent, until it has gone ``patience`` rounds without a new best.
2. *Explore*: UCT over route construction (:class:`planner.routing.tree.TreeSearch`),
   seeded with the incumbent's action path as its first rollout; node = partial plan
   with the paper's per-truck state ``(parking point, score so far, clock)``, action =
   next parking point of the truck whose clock is earliest, rollouts by the softmax
   reward-per-minute policy (guided by the incumbent or free), every rollout polished
   by local search, values normalised to ``[0, 1]``. A rollout that beats the incumbent
   sends the search back to phase 1 from it.

So ``construct`` spends its time like the heuristic while that still improves, and on
tree search once it has stagnated (on 150+ parking points it rarely gets there in 10 s).
In both designs each stop of the best plan finally gets the schedule that suits its place
in its route (:func:`planner.routing.schedules.final_schedules`, as in the heuristic). The
result is never worse than the warm start, and a MIP warm start is returned as the MIP
scheduled it when nothing beats it.

Deterministic for a seed when ``params['max_iterations']`` is given (``perturb``: ILS
rounds; ``construct``: tree iterations, the ILS phases then running at most
``params['warm_iterations']`` rounds each; :class:`MctsParams`).

Files: ``params`` (:class:`MctsParams`, the designs' names), ``designs`` (the two searches
from the first incumbent), ``solver`` (:func:`solve_mcts`: the warm start, a design, the
final schedules).

May import: the layers below :mod:`planner.solvers`, and :mod:`planner.solvers.greedy`,
:mod:`planner.solvers.heuristic` and :mod:`planner.solvers.mip` (the warm starts).
"""

from planner.solvers.mcts.params import DESIGNS, MctsParams
from planner.solvers.mcts.solver import solve_mcts

__all__ = ["DESIGNS", "MctsParams", "solve_mcts"]
