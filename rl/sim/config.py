"""Configuration of the drone-stop environment: scenarios, options and reward weights.

Units are those of the project's spec: kilometres, minutes, km/h. One environment step
lasts :attr:`EnvOptions.dt_s` seconds (6 s by default, so a 60 km/h drone flies 0.1 km per
step and the paper's 100-step small scenario lasts 10 minutes).

Three kinds of scenario exist:

* :class:`ScenarioConfig` -- a random stop, regenerated at every reset from the env's
  ``np_random`` (the paper's S/M/L settings are :data:`PAPER_SCENARIOS`);
* :class:`StopScenario` -- an explicit stop (truck position, customers, obstacles), for
  example one stop of a planner :class:`~planner.model.instance.Instance`
  (built by :func:`rl.bridge.scenarios.stop_scenario`);
* the name of a paper scenario, ``"paper-s" | "paper-m" | "paper-l"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from planner.model.errors import InputError
from planner.model.instance import DroneSpec, Point

ActionSet = Literal["4dir", "8dir", "continuous"]
#: The valid values of :attr:`EnvOptions.actions` and :attr:`EnvOptions.dynamics`.
ACTION_SETS: tuple[str, ...] = ("4dir", "8dir", "continuous")
DYNAMICS: tuple[str, ...] = ("kinematic", "damped")
Dynamics = Literal["kinematic", "damped"]
#: Largest :attr:`EnvOptions.clearance_km`: a tenth of the gap random layouts keep between
#: obstacles (:data:`rl.sim.world.OBSTACLE_GAP_KM`), so pushed-out corners stay in the open.
MAX_CLEARANCE_KM = 0.005
#: The valid values of :attr:`EnvOptions.assignment`.
ASSIGNMENTS: tuple[str, ...] = ("free", "lpt")
Assignment = Literal["free", "lpt"]


@dataclass(frozen=True)
class RewardConfig:
    """Every reward weight of the environment (per drone and step unless noted).

    Attributes
    ----------
    delivery_scale
        Multiplies the decayed customer reward ``reward * max(0, 1 - t / horizon)`` paid to
        the first drone that reaches a customer.
    approach_per_km
        Shaping: paid per km of obstacle-aware (geodesic) progress towards the drone's current
        target (the nearest unserved customer while carrying, else the truck); negative when
        moving away.
    redundant_visit
        Penalty when a drone reaches a customer that is already served.
    proximity, proximity_km
        Penalty per step while two airborne drones are closer than ``proximity_km``.
    collision, collision_km
        Penalty, per drone, each time two airborne drones come closer than ``collision_km``.
    obstacle
        Penalty when a move would enter an obstacle interior (the move is blocked).
    battery_loss
        Penalty when a drone's battery runs out away from the truck (the drone is lost).
    unreturned
        Penalty at truncation for each drone still away from the truck.
    step_cost
        Cost per airborne step (flight time is not free).
    """

    delivery_scale: float = 1.0
    approach_per_km: float = 1.0
    redundant_visit: float = 1.0
    proximity: float = 0.05
    proximity_km: float = 0.05
    collision: float = 1.0
    collision_km: float = 0.02
    obstacle: float = 0.5
    battery_loss: float = 10.0
    unreturned: float = 5.0
    step_cost: float = 0.01


@dataclass(frozen=True)
class EnvOptions:
    """Simulation options shared by every scenario.

    Attributes
    ----------
    dt_s
        Seconds per step.
    actions
        ``"continuous"`` (the default: a velocity command ``a`` in ``Box(-1, 1, (2,))`` per
        drone, ``speed * a`` with its norm clipped to the speed; the zero command hovers, a
        non-finite one is treated as hover), ``"8dir"`` (9 actions: hover + 8 compass
        directions) or ``"4dir"`` (the paper's forward/backward/left/right + hover).
    dynamics
        ``"kinematic"`` (the drone flies the commanded velocity this step, the default) or
        ``"damped"`` (MPE-style: ``v <- (1 - damping) v + damping * speed * command``, then
        clipped to the speed).
    action_mask
        Whether the policy is told to mask moves that would enter an obstacle (discrete
        action sets only: a continuous observation has no mask block).
    delivery_km
        A drone delivers when its move passes within this distance of the customer.
    dock_km
        A drone docks when its move passes within this distance of the truck.
    k_customers, m_drones, n_rays, ray_km
        Size of the agent-centric observation.
    max_drones, max_customers
        Padding of the centralised critic's global state.
    damping
        Velocity blend of the damped dynamics, in ``(0, 1]``.
    assignment
        Who decides which drone serves which customer of a stop that does not fix it
        (a random :class:`ScenarioConfig`, or a :class:`StopScenario` without
        ``assignment``): ``"free"`` (the default and the paper's Table 2 setting: any drone
        may serve any customer, the policy chooses) or ``"lpt"`` (at reset each drone gets
        the customers that LPT on the shortest-path round-trip times gives it -- the
        assignment the scripted controller flies and the planner's OR stage makes -- and may
        serve only those; the policy chooses the order and flies them).
    clearance_km
        The clearance (km) the waypoint directions keep from obstacle walls: the shortest
        paths the observation and the shaping follow turn around the obstacles' corners
        pushed out by it (:func:`rl.sim.geometry.pushed_out`). 0, the default, follows the
        exact shortest paths, which touch the corners; a learned policy's float32 commands
        then graze walls by micrometres, which the move rule counts as hitting them
        (:data:`rl.sim.kernels.geometry.GRAZE_KM`). The shipped continuous policy flies
        with 1 m.
    reward
        The reward weights.
    """

    dt_s: float = 6.0
    actions: ActionSet = "continuous"
    dynamics: Dynamics = "kinematic"
    action_mask: bool = True
    delivery_km: float = 0.06
    dock_km: float = 0.06
    k_customers: int = 5
    m_drones: int = 4
    n_rays: int = 8
    ray_km: float = 0.5
    max_drones: int = 16
    max_customers: int = 48
    damping: float = 0.25
    assignment: Assignment = "free"
    clearance_km: float = 0.0
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        # the sensors look along the compass directions of the 8-direction action set
        if not 0 <= self.n_rays <= 8:
            raise InputError("must be between 0 and 8", field="n_rays", id="EnvOptions")
        if self.actions not in ACTION_SETS:
            raise InputError(
                f"unknown action set (choose {', '.join(ACTION_SETS)})",
                field="actions",
                id="EnvOptions",
            )
        if self.dynamics not in DYNAMICS:
            raise InputError(
                f"unknown dynamics (choose {', '.join(DYNAMICS)})",
                field="dynamics",
                id="EnvOptions",
            )
        if self.assignment not in ASSIGNMENTS:
            raise InputError(
                f"unknown assignment (choose {', '.join(ASSIGNMENTS)})",
                field="assignment",
                id="EnvOptions",
            )
        if not 0.0 <= self.clearance_km <= MAX_CLEARANCE_KM:
            raise InputError(f"must be in [0, {MAX_CLEARANCE_KM}]", field="clearance_km",
                             id="EnvOptions")  # fmt: skip
        if not 0.0 < self.damping <= 1.0:
            raise InputError("must be in (0, 1]", field="damping", id="EnvOptions")
        if not self.dt_s > 0.0:
            raise InputError("must be > 0", field="dt_s", id="EnvOptions")

    @property
    def dt_min(self) -> float:
        """Minutes per step."""
        return self.dt_s / 60.0

    @property
    def continuous(self) -> bool:
        """Whether each drone takes a continuous velocity command (``actions="continuous"``)."""
        return self.actions == "continuous"

    @property
    def n_actions(self) -> int:
        """Number of discrete actions per drone (9 or 5), which is also the length of the
        observation's action-mask block; 0 for continuous actions (no mask block)."""
        return {"8dir": 9, "4dir": 5}.get(self.actions, 0)

    @property
    def action_dim(self) -> int:
        """Length of one drone's continuous command (2); 0 for the discrete action sets."""
        return 2 if self.continuous else 0

    def task_flags(self) -> str:
        """The ``planner train`` options that set this task where it differs from the
        default (``" --assignment lpt --clearance-km 0.001"``, or ``""``); both learners'
        ``command()`` spell their options with it."""
        default = EnvOptions()
        flags = ""
        if self.assignment != default.assignment:
            flags += f" --assignment {self.assignment}"
        if self.clearance_km != default.clearance_km:
            flags += f" --clearance-km {self.clearance_km}"
        return flags


@dataclass(frozen=True)
class ScenarioConfig:
    """A random stop, regenerated from the env's ``np_random`` at every reset.

    Customers are normally distributed around the truck (``customer_sigma_km``, redrawn
    beyond ``customer_max_km``); obstacles are axis-aligned rectangles that contain no
    customer and not the truck, and do not overlap each other.

    ``customers_max`` (when set) draws the number of customers uniformly from
    ``n_customers .. customers_max`` at each reset.
    """

    name: str
    n_drones: int
    n_customers: int
    n_obstacles: int
    max_steps: int
    customer_sigma_km: float = 0.8
    customer_max_km: float = 2.0
    obstacle_km: tuple[float, float] = (0.2, 0.6)
    customer_reward: float = 10.0
    drone: DroneSpec = field(default_factory=lambda: DroneSpec(60.0, 10.0, 1.0))
    horizon_min: float | None = None
    customers_max: int | None = None

    def __post_init__(self) -> None:
        if self.n_drones < 1:
            raise InputError("must be >= 1", field="n_drones", id=self.name)
        if self.n_customers < 1:
            raise InputError("must be >= 1", field="n_customers", id=self.name)
        if self.max_steps < 1:
            raise InputError("must be >= 1", field="max_steps", id=self.name)
        if self.customers_max is not None and self.customers_max < self.n_customers:
            raise InputError("must be >= n_customers", field="customers_max", id=self.name)


#: The paper's Table 2 settings (drones / customers / obstacles / steps per episode).
PAPER_SCENARIOS: dict[str, ScenarioConfig] = {
    "paper-s": ScenarioConfig("paper-s", 4, 6, 3, 100, customer_sigma_km=0.8),
    "paper-m": ScenarioConfig("paper-m", 8, 12, 4, 200, customer_sigma_km=1.0),
    "paper-l": ScenarioConfig(
        "paper-l", 15, 45, 6, 1000, customer_sigma_km=1.5, customer_max_km=3.0
    ),
}


@dataclass(frozen=True)
class StopScenario:
    """An explicit stop: the truck parked at ``truck``, its drones, customers and obstacles.

    Attributes
    ----------
    customers
        Customer positions (km).
    rewards
        Undecayed reward of each customer.
    obstacles
        Obstacle polygons.
    assignment
        Optional drone index per customer: only that drone may serve it (an OR schedule).
    start_min
        Clock time (minutes) when the truck parks; rewards decay with ``start_min + t``.
    """

    name: str
    truck: Point
    n_drones: int
    customers: tuple[Point, ...]
    rewards: tuple[float, ...]
    obstacles: tuple[tuple[Point, ...], ...] = ()
    drone: DroneSpec = field(default_factory=DroneSpec)
    horizon_min: float = 480.0
    max_steps: int = 1000
    customer_ids: tuple[str, ...] = ()
    assignment: tuple[int, ...] | None = None
    start_min: float = 0.0

    def __post_init__(self) -> None:
        if self.n_drones < 1:
            raise InputError("must be >= 1", field="drones", id=self.name)
        if len(self.rewards) != len(self.customers):
            raise InputError("one reward per customer", field="rewards", id=self.name)
        if self.assignment is not None:
            if len(self.assignment) != len(self.customers):
                raise InputError("one drone per customer", field="assignment", id=self.name)
            bad = [d for d in self.assignment if not 0 <= d < self.n_drones]
            if bad:
                raise InputError(
                    f"drone index {bad[0]} outside 0..{self.n_drones - 1}",
                    field="assignment",
                    id=self.name,
                )


Scenario = ScenarioConfig | StopScenario


def resolve_scenario(scenario: str | ScenarioConfig | StopScenario) -> Scenario:
    """A scenario object from a name or an object.

    Raises
    ------
    InputError
        For an unknown scenario name.
    """
    if isinstance(scenario, str):
        if scenario not in PAPER_SCENARIOS:
            raise InputError(
                f"unknown scenario (choose {', '.join(PAPER_SCENARIOS)})",
                field="scenario",
                id=scenario,
            )
        return PAPER_SCENARIOS[scenario]
    if not isinstance(scenario, ScenarioConfig | StopScenario):
        raise InputError("must be a scenario name or config", field="scenario")
    return scenario
