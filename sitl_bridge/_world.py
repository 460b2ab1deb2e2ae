"""The simulated world: terrain, fire, wind, the obstacles a drill adds, and the vehicles that
put fires out.

Errors of the world and sensor simulator (the tree)::

    WorldError
     +-- CommandError        a drill command (ignite, block, wind, fail) was refused:
                             ``verb``, ``kind`` (bad_request, out_of_grid, no_fuel) and reason

A refused command changes nothing, and the simulator replies with the error instead of
stopping.

A vehicle with its pump on puts out every burning cell whose centre lies within
``reach_m`` of it once the water has played on the cell for ``extinguish_time_s`` of sim time
(accumulated over steps, so a vehicle that drives past does part of the job). An extinguished
cell counts as burnt: the drill's measure of success is the area burnt (thesis ch. 11.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from sitl_bridge._fire import BURNING, NO_FUEL, Fire, FireParams, Wind
from sitl_bridge._terrain import Terrain

CommandCode = str


class WorldError(Exception):
    """Root of every error the world and sensor simulator raise."""


class CommandError(WorldError):
    def __init__(self, *, verb: str, code: CommandCode, reason: str) -> None:
        self.verb, self.code, self.reason = verb, code, reason
        super().__init__(f"{verb} refused ({code}): {reason}")


@dataclass(frozen=True, slots=True, kw_only=True)
class PumpParams:
    """How a vehicle's pump acts on the fire (see the module notes)."""

    reach_m: float = 3.0
    extinguish_time_s: float = 20.0
    # A vehicle not heard from for this long (sim seconds) no longer acts on the fire.
    timeout_s: float = 30.0

    def __post_init__(self) -> None:
        for name in ("reach_m", "extinguish_time_s", "timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} {value} must be positive")


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleTruth:
    """The last true state a vehicle published on ``sim/vehicles/<sysid>``."""

    sysid: int
    x_m: float
    y_m: float
    pump_on: bool
    sim_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Sample:
    """One point of the drill's measure: cells burning and burnt at a sim time."""

    sim_s: float
    burning: int
    burnt: int
    extinguished: int


@dataclass(slots=True, kw_only=True)
class World:
    """Terrain plus fire, stepped on the simulation clock.

    Examples
    --------
    >>> from planners import Grid
    >>> w = World.create(Terrain.from_grid(Grid.from_ascii('.....\\n.....')), seed=3)
    >>> w.ignite([(0, 0)])
    1
    >>> w.step(); w.history[-1].sim_s
    10.0
    """

    terrain: Terrain
    fire: Fire
    pump: PumpParams = field(default_factory=PumpParams)
    blocked_added: list[tuple[int, int]] = field(default_factory=list)
    vehicles: dict[int, VehicleTruth] = field(default_factory=dict)
    history: list[Sample] = field(default_factory=list)
    _water_s: npt.NDArray[np.float32] = field(init=False, repr=False)
    _pumped_s: float = field(init=False, repr=False, default=0.0)

    def __post_init__(self) -> None:
        self._water_s = np.zeros(self.terrain.width * self.terrain.height, dtype=np.float32)

    @classmethod
    def create(
        cls,
        terrain: Terrain,
        *,
        seed: int,
        fire: FireParams | None = None,
        wind: Wind | None = None,
        pump: PumpParams | None = None,
    ) -> World:
        return cls(
            terrain=terrain,
            fire=Fire(terrain, rng=np.random.default_rng(seed), params=fire, wind=wind),
            pump=pump or PumpParams(),
        )

    @property
    def width(self) -> int:
        return self.terrain.width

    @property
    def height(self) -> int:
        return self.terrain.height

    @property
    def time_s(self) -> float:
        return self.fire.time_s

    # -- drill commands --------------------------------------------------------------------

    def check_cells(self, verb: str, cells: Any) -> npt.NDArray[np.intp]:
        """Cells from a request as an ``(n, 2)`` array, or the :class:`CommandError` to reply."""
        try:
            arr = np.asarray(cells, dtype=np.float64)
        except (TypeError, ValueError):
            raise CommandError(
                verb=verb, code="bad_request", reason="cells must be [x, y] pairs"
            ) from None
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
            raise CommandError(verb=verb, code="bad_request", reason="cells must be [x, y] pairs")
        if not np.all(arr == np.round(arr)):
            raise CommandError(verb=verb, code="bad_request", reason="cells must be integers")
        out = arr.astype(np.intp)
        bad = (out[:, 0] < 0) | (out[:, 0] >= self.width) | (out[:, 1] < 0)
        bad |= out[:, 1] >= self.height
        if bad.any():
            x, y = out[bad][0]
            raise CommandError(
                verb=verb,
                code="out_of_grid",
                reason=f"cell {x},{y} is outside the {self.width} x {self.height} grid",
            )
        return out

    def ignite(self, cells: Any) -> int:
        """Set cells on fire; every cell must be on the grid and at least one must hold fuel."""
        arr = self.check_cells("ignite", cells)
        if not (self.fire.state[arr[:, 1], arr[:, 0]] != NO_FUEL).any():
            raise CommandError(verb="ignite", code="no_fuel", reason="no fuel at those cells")
        return self.fire.ignite(arr)

    def block(self, cells: Any, *, firebreak: bool = False) -> int:
        """Add obstacles (a fallen tree, a vehicle-proof barrier); ``firebreak`` also removes
        the fuel. Returns how many cells were newly blocked."""
        arr = self.check_cells("block", cells)
        if firebreak:
            self.fire.remove_fuel(arr)
        known = set(self.blocked_added)
        fresh = []
        for x, y in arr.tolist():
            if (x, y) not in known and not self.terrain.grid.blocked[y, x]:
                known.add((x, y))
                fresh.append((x, y))
        self.blocked_added.extend(fresh)
        return len(fresh)

    def set_wind(self, speed_m_s: Any, from_deg: Any) -> Wind:
        try:
            wind = Wind(speed_m_s=float(speed_m_s), from_deg=float(from_deg) % 360.0)
        except (TypeError, ValueError) as exc:
            raise CommandError(verb="wind", code="bad_request", reason=str(exc)) from None
        self.fire.set_wind(wind)
        return wind

    def update_vehicle(self, vehicle: VehicleTruth) -> None:
        self.vehicles[vehicle.sysid] = vehicle

    # -- time ------------------------------------------------------------------------------

    def pump_for(self, dt_s: float) -> None:
        """Let the pumps act for ``dt_s`` sim seconds between fire steps (a pump that runs for
        less than a step must still wet what it reaches); the next :meth:`step` pumps only
        for the rest of its length."""
        dt_s = min(dt_s, self.fire.params.step_s - self._pumped_s)
        if dt_s > 0:
            self._pump(dt_s)
            self._pumped_s += dt_s

    def step(self) -> None:
        """One fire step, then the pumps act for what is left of the step's length."""
        self.fire.step()
        self._pump(max(0.0, self.fire.params.step_s - self._pumped_s))
        self._pumped_s = 0.0
        self.history.append(
            Sample(
                sim_s=self.time_s,
                burning=self.fire.burning_count(),
                burnt=self.fire.burnt_count(),
                extinguished=self.fire.extinguished,
            )
        )

    def _pump(self, dt_s: float) -> None:
        cell_m = self.terrain.grid.resolution_m
        reach_cells = self.pump.reach_m / cell_m
        r = math.ceil(reach_cells)
        for v in self.vehicles.values():
            if not v.pump_on or self.time_s - v.sim_s > self.pump.timeout_s:
                continue
            # Cell centres are at (i + 0.5) cells; the vehicle is at x_m / cell_m cells.
            vx, vy = v.x_m / cell_m, v.y_m / cell_m
            x0, x1 = max(0, math.floor(vx) - r), min(self.width - 1, math.floor(vx) + r)
            y0, y1 = max(0, math.floor(vy) - r), min(self.height - 1, math.floor(vy) + r)
            if x0 > x1 or y0 > y1:
                continue
            xs, ys = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1))
            near = (xs + 0.5 - vx) ** 2 + (ys + 0.5 - vy) ** 2 <= reach_cells**2
            idx = (ys * self.width + xs)[near]
            idx = idx[self.fire.state.reshape(-1)[idx] == BURNING]
            if not idx.size:
                continue
            self._water_s[idx] += np.float32(dt_s)
            done = idx[self._water_s[idx] >= self.pump.extinguish_time_s - 1e-6]
            if done.size:
                self.fire.extinguish(np.sort(done))

    # -- ground truth ----------------------------------------------------------------------

    def payload(self, *, stamp_ns: int, sim_s: float, max_cells: int = 200_000) -> dict[str, Any]:
        """The ``sim/world`` message (schema ``fireline.sim.World``)."""
        burning = self.fire.burning_cells()
        truncated = burning.shape[0] > max_cells
        wind = self.fire.wind
        return {
            "version": 1,
            "stamp_ns": stamp_ns,
            "sim_s": sim_s,
            "width": self.width,
            "height": self.height,
            "cell_size_m": self.terrain.grid.resolution_m,
            "burning": burning[:max_cells].tolist(),
            "burning_count": int(burning.shape[0]),
            "burning_truncated": truncated,
            "burnt_count": self.fire.burnt_count(),
            "extinguished_count": self.fire.extinguished,
            "blocked_added": [list(c) for c in self.blocked_added],
            "wind": {"speed_m_s": wind.speed_m_s, "from_deg": wind.from_deg},
        }
