"""The drone-stop simulation, vectorised over drones with numpy.

One truck is parked; its drones fly one parcel per sortie. Drone states:

``LOADING``
    at the truck, handling a parcel for ``handling_min`` (also at the start, as in the spec's
    timeline where handling precedes every flight); then the battery is full again.
``READY``
    at the truck with a parcel; the first move launches it (no battery use while parked).
    The truck has one launch pad: at most one drone launches per step (the lowest index
    among those that try), which also breaks the symmetry between identical drones.
``FLYING``
    airborne; delivers when its move passes within ``delivery_km`` of an unserved customer
    it may serve (it then stops on the customer), docks when it passes within ``dock_km`` of
    the truck while empty (or with nothing left to serve).
``DONE`` / ``LOST``
    back at the truck with nothing left to do / battery ran out away from the truck.

Rewards follow :class:`~rl.config.RewardConfig`; the episode terminates when every drone is
DONE or LOST and is truncated after ``max_steps`` steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rl.config import EnvOptions
from rl.geom import Geodesics, Obstacles
from rl.world import Layout

LOADING, READY, FLYING, DONE, LOST = 0, 1, 2, 3, 4
_S = np.sqrt(0.5)
#: Action directions: 0 hover, 1 N (forward), 2 S (backward), 3 W (left), 4 E (right),
#: then 5 NE, 6 NW, 7 SE, 8 SW.
DIRECTIONS = np.array(
    [[0, 0], [0, 1], [0, -1], [-1, 0], [1, 0], [_S, _S], [-_S, _S], [_S, -_S], [-_S, -_S]]
)
#: Airspace around the truck (km) where launching/landing drones are not checked for proximity.
TRUCK_AIRSPACE_KM = 0.1


@dataclass
class Sortie:
    """A flown sortie (out to a customer and back, or an aborted flight)."""

    drone: int
    customer: int
    start_step: int
    end_step: int = -1
    delivered_min: float = float("nan")
    path: list[tuple[float, float]] = field(default_factory=list)
    returned: bool = False


@dataclass
class Stats:
    """Episode counters."""

    delivered: int = 0
    collisions: int = 0
    battery_losses: int = 0
    blocked: int = 0
    redundant: int = 0
    sorties: list[Sortie] = field(default_factory=list)


def _seg_point_dist(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points ``p (C,2)`` to segments ``a->b (N,2)``: ``(N,C)`` and parameter."""
    ab = b - a
    den = np.einsum("nd,nd->n", ab, ab)
    t = np.einsum("ncd,nd->nc", p[None] - a[:, None], ab) / np.where(den > 0, den, 1.0)[:, None]
    t = np.clip(np.where(den[:, None] > 0, t, 0.0), 0.0, 1.0)
    closest = a[:, None] + t[..., None] * ab[:, None]
    return np.hypot(*(closest - p[None]).transpose(2, 0, 1)), t


class DroneSim:
    """State and dynamics of one stop; the envs in :mod:`rl.env` wrap it.

    Parameters
    ----------
    layout
        The episode's geometry.
    options
        Simulation options.
    record
        Keep each sortie's flown polyline (used by :func:`rl.fly.fly_stop`).
    """

    def __init__(self, layout: Layout, options: EnvOptions, record: bool = False) -> None:
        self.layout = layout
        self.opt = options
        self.record = record
        n, c = layout.n_drones, len(layout.customers)
        self.n, self.c = n, c
        self.obstacles = Obstacles(layout.obstacles)  # type: ignore[arg-type]
        self.geo = Geodesics(self.obstacles, np.vstack([layout.customers, layout.truck[None]]))
        spec = layout.drone
        self.step_km = spec.speed_kmh / 60.0 * options.dt_min
        self.battery_steps = max(1, round(spec.max_flight_min / options.dt_min))
        self.load_steps = round(spec.handling_min / options.dt_min)
        self.dirs = DIRECTIONS[: options.n_actions]
        self.shortest_min = 2.0 * self.geo.tt[-1, :c] / spec.speed_kmh * 60.0
        self.t = 0
        self.pos = np.repeat(layout.truck[None], n, axis=0)
        self.vel = np.zeros((n, 2))
        self.battery = np.full(n, self.battery_steps)
        self.carrying = np.zeros(n, dtype=bool)
        self.status = np.full(n, LOADING)
        self.load_left = np.full(n, self.load_steps)
        self.served = np.zeros(c, dtype=bool)
        self.served_by = np.full(c, -1)
        self.served_min = np.full(c, np.nan)
        self.in_contact = np.zeros((n, n), dtype=bool)
        self.stats = Stats()
        self.current: list[Sortie | None] = [None] * n
        self._finish_loading()
        self.refresh()
        self.phi = self._potential()

    # -- derived quantities ---------------------------------------------------------------
    @property
    def time_min(self) -> float:
        """Minutes since the truck parked."""
        return self.t * self.opt.dt_min

    def remaining(self) -> np.ndarray:
        """``(N,)`` whether each drone still has an unserved customer it may serve."""
        return np.asarray((self.layout.allowed & ~self.served[None]).any(axis=1))

    def values(self) -> np.ndarray:
        """Reward each customer would pay if delivered now."""
        clock = self.layout.start_min + self.time_min
        return self.layout.rewards * max(0.0, 1.0 - clock / self.layout.horizon_min)

    def refresh(self) -> None:
        """Recompute geodesics from the drones and the obstacle action mask."""
        cand = self.pos[:, None, :] + self.dirs[None, 1:, :] * self.step_km
        self.G, self.W, blocked = self.geo.query(self.pos, cand)  # (N, C+1), (N, C+1, 2)
        self.move_ok = np.concatenate([np.ones((self.n, 1), dtype=bool), ~blocked], axis=1)

    def _potential(self) -> np.ndarray:
        """Geodesic km from each drone to its current target (nearest customer or truck)."""
        open_ = self.layout.allowed & ~self.served[None]
        gc = np.where(open_, self.G[:, : self.c], np.inf).min(axis=1, initial=np.inf)
        seek = self.carrying & open_.any(axis=1)
        phi = np.where(seek, gc, self.G[:, self.c])
        return np.where(np.isfinite(phi), phi, 0.0)

    def _finish_loading(self) -> None:
        rem = self.remaining()
        done_loading = (self.status == LOADING) & (self.load_left <= 0)
        self.carrying |= done_loading
        self.battery[done_loading] = self.battery_steps
        self.status[done_loading] = READY
        parked = (self.status == LOADING) | (self.status == READY)
        self.status[parked & ~rem] = DONE

    # -- the step ---------------------------------------------------------------------------
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        """Advance one step.

        Parameters
        ----------
        actions
            ``(N,)`` action index per drone (ignored for drones not at READY/FLYING).

        Returns
        -------
        rewards, terminated, truncated
        """
        w = self.opt.reward
        lay = self.layout
        n, c = self.n, self.c
        a = np.asarray(actions, dtype=int).reshape(n)
        a = np.clip(a, 0, len(self.dirs) - 1)
        r = np.zeros(n)
        self.t += 1
        # Handling at the truck.
        loading = self.status == LOADING
        self.load_left[loading] -= 1
        movers = (self.status == READY) | (self.status == FLYING)
        launch = movers & (self.status == READY) & (a != 0)
        if launch.sum() > 1:  # one launch pad: the lowest-index drone goes first
            first = int(np.argmax(launch))
            launch[:] = False
            launch[first] = True
        a = np.where((self.status == READY) & ~launch, 0, a)
        movers = (self.status == FLYING) | launch
        # Motion.
        speed = self.step_km / self.opt.dt_min
        if self.opt.dynamics == "kinematic":
            move = self.dirs[a] * self.step_km
            blocked = movers & ~self.move_ok[np.arange(n), a]
        else:
            k = self.opt.damping
            v = (1.0 - k) * self.vel + k * speed * self.dirs[a]
            move = v * self.opt.dt_min
            blocked = movers & self.obstacles.segments_enter(self.pos, self.pos + move)
            self.vel = np.where(movers[:, None], v, 0.0)
        move = np.where((movers & ~blocked)[:, None], move, 0.0)
        old = self.pos.copy()
        new = old + move
        if self.opt.dynamics == "kinematic":
            self.vel = move / self.opt.dt_min
        else:
            self.vel[blocked] = 0.0
        r[blocked] -= w.obstacle
        self.stats.blocked += int(blocked.sum())
        self.status[launch] = FLYING
        for i in np.nonzero(launch)[0]:
            self.current[i] = Sortie(int(i), -1, self.t - 1, path=[tuple(old[i])])
        flying = self.status == FLYING
        # Deliveries: first arrival only; earliest along the move wins a tie.
        values = self.values()
        served_before = self.served.copy()
        delivered = np.zeros(n, dtype=bool)
        if c:
            d, tpar = _seg_point_dist(old, new, lay.customers)
            near = d <= self.opt.delivery_km
            was_near = np.hypot(*(old[:, None] - lay.customers[None]).transpose(2, 0, 1))
            entering = near & (was_near > self.opt.delivery_km)
            redundant = entering & served_before[None] & flying[:, None]
            r -= w.redundant_visit * redundant.sum(axis=1)
            self.stats.redundant += int(redundant.sum())
            can = near & flying[:, None] & self.carrying[:, None] & lay.allowed & ~served_before
            order = np.argsort(np.where(can, tpar + d, np.inf), axis=None, kind="stable")
            for flat in order[: int(can.sum())]:
                i, k = (int(x) for x in divmod(int(flat), c))  # type: ignore[assignment]
                if delivered[i] or self.served[k]:
                    continue
                closest = old[i] + tpar[i, k] * (new[i] - old[i])
                if self.obstacles.segments_enter(closest, lay.customers[k]):
                    continue
                delivered[i] = True
                self.served[k] = True
                self.served_by[k] = i
                self.served_min[k] = self.time_min
                new[i] = lay.customers[k]
                r[i] += w.delivery_scale * values[k]
                self.carrying[i] = False
                self.stats.delivered += 1
                cur = self.current[i]
                if cur is not None:
                    cur.customer = k
                    cur.delivered_min = self.time_min
                    if self.record:
                        cur.path.append(tuple(closest))
        # Docking.
        rem = self.remaining()
        dt_truck, _ = _seg_point_dist(old, new, lay.truck[None])
        dock = flying & ~delivered & (~self.carrying | ~rem) & (dt_truck[:, 0] <= self.opt.dock_km)
        if dock.any():
            dock &= ~self.obstacles.segments_enter(new, lay.truck[None].repeat(n, axis=0))
        self.pos = new
        if self.record:
            for i in np.nonzero(flying)[0]:
                cur = self.current[i]
                if cur is not None:
                    cur.path.append(tuple(new[i]))
        for i in np.nonzero(dock)[0]:
            self.pos[i] = lay.truck
            self.vel[i] = 0.0
            cur = self.current[i]
            if cur is not None:
                if self.record:
                    cur.path.append(tuple(lay.truck))
                cur.end_step = self.t
                cur.returned = True
                self.stats.sorties.append(cur)
                self.current[i] = None
            if not self.carrying[i] and rem[i]:
                self.status[i] = LOADING
                self.load_left[i] = self.load_steps
            else:
                self.status[i] = DONE
        flying = self.status == FLYING
        # Battery.
        self.battery[flying] -= 1
        lost = flying & (self.battery <= 0)
        self.status[lost] = LOST
        r[lost] -= w.battery_loss
        self.stats.battery_losses += int(lost.sum())
        for i in np.nonzero(lost)[0]:
            cur = self.current[i]
            if cur is not None:
                cur.end_step = self.t
                self.stats.sorties.append(cur)
                self.current[i] = None
        flying = self.status == FLYING
        r[flying] -= w.step_cost
        # Proximity and collisions between airborne drones away from the truck.
        air = flying & (np.hypot(*(self.pos - lay.truck).T) > TRUCK_AIRSPACE_KM)
        if air.sum() > 1:
            dd = np.hypot(*(self.pos[:, None] - self.pos[None]).transpose(2, 0, 1))
            pair = air[:, None] & air[None] & ~np.eye(n, dtype=bool)
            close = pair & (dd < w.proximity_km)
            r[close.any(axis=1)] -= w.proximity
            contact = pair & (dd < w.collision_km)
            new_contact = contact & ~self.in_contact
            r -= w.collision * new_contact.sum(axis=1)
            self.stats.collisions += int(np.triu(new_contact).sum())
            self.in_contact = contact
        else:
            self.in_contact[:] = False
        # Shaping towards the target, measured against the targets before this step's events.
        self.refresh()
        served_after = self.served.copy()
        self.served[:] = served_before
        carrying_after = self.carrying.copy()
        self.carrying |= delivered
        phi_pre = self._potential()
        self.served[:] = served_after
        self.carrying[:] = carrying_after
        r[movers] += w.approach_per_km * (self.phi - phi_pre)[movers]
        self._finish_loading()
        self.phi = self._potential()
        terminated = bool(np.all((self.status == DONE) | (self.status == LOST)))
        truncated = (not terminated) and self.t >= lay.max_steps
        if truncated:
            away = self.status == FLYING
            r[away] -= w.unreturned
        return r, terminated, truncated
