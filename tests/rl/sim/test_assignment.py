"""``EnvOptions(assignment="lpt")``: each drone may serve only its LPT customers."""

from __future__ import annotations

import numpy as np
import pytest

from planner.model.errors import InputError
from planner.model.lpt import lpt_assignment
from rl.agents.scripted import ScriptedController
from rl.evaluation.tables import run_episode
from rl.sim.config import PAPER_SCENARIOS, EnvOptions, StopScenario
from rl.sim.drone_sim import DroneSim
from rl.sim.observations import local_obs
from rl.sim.world import make_layout

LPT = EnvOptions(assignment="lpt")
FREE = EnvOptions(assignment="free")


def test_an_unknown_assignment_is_refused() -> None:
    with pytest.raises(InputError, match="assignment"):
        EnvOptions(assignment="auction")  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["paper-s", "paper-m", "paper-l"])
def test_each_customer_goes_to_the_drone_lpt_gives_it(name: str) -> None:
    layout = make_layout(PAPER_SCENARIOS[name], np.random.default_rng(4), LPT)
    assert layout.allowed.all()  # the layout is the same; the simulation deals them out
    sim = DroneSim(layout, LPT)
    assert (sim.layout.allowed.sum(axis=0) == 1).all()
    queues = lpt_assignment(sim.shortest_min + layout.drone.handling_min, sim.n)
    for i, queue in enumerate(queues):
        assert sorted(np.nonzero(sim.layout.allowed[i])[0]) == sorted(queue)
    assert DroneSim(layout, FREE).layout.allowed.all()


def test_a_stop_with_its_own_assignment_keeps_it() -> None:
    stop = StopScenario("fixed", (0.0, 0.0), 2, ((0.5, 0.0), (0.0, 0.5), (-0.4, 0.0)),
                        (10.0, 10.0, 10.0), assignment=(1, 1, 0))  # fmt: skip
    sim = DroneSim(make_layout(stop, np.random.default_rng(0), LPT), LPT)
    assert sim.layout.allowed.tolist() == [[False, False, True], [True, True, False]]


def test_a_drone_sees_only_its_own_customers() -> None:
    layout = make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(1), LPT)
    lpt, free = DroneSim(layout, LPT), DroneSim(layout, FREE)
    present = local_obs(lpt)[:, 13 : 13 + 9 * LPT.k_customers : 9].sum(axis=1)
    assert (present == np.minimum(lpt.layout.allowed.sum(axis=1), LPT.k_customers)).all()
    assert (local_obs(free)[:, 13 : 13 + 9 * 5 : 9].sum(axis=1) == 5).all()


def test_every_customer_is_served_by_its_lpt_drone() -> None:
    # under "free" a drone flying past another's customer delivers it on the way; not here
    layout = make_layout(PAPER_SCENARIOS["paper-m"], np.random.default_rng(2), LPT)
    _, sim = run_episode(ScriptedController(), DroneSim(layout, LPT), np.random.default_rng(0))
    assert sim.stats.delivered == sim.c
    assert sim.served_by.tolist() == sim.layout.allowed.argmax(axis=0).tolist()
