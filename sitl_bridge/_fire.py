"""Fire spread: the cellular automaton of Alexandridis et al. (2008).

A. Alexandridis, D. Vakalis, C. I. Siettos, G. V. Bafas, "A cellular automata model for forest
fire spread prediction: The case of the wildfire that swept through Spetses Island in 1990",
Applied Mathematics and Computation 204 (2008) 191-201.

Each cell is in one of four states (the paper's 1-4): no fuel, unburnt fuel, burning, burnt. In
every time step each burning cell tries once to ignite each of its eight neighbours that still
holds unburnt fuel, with probability (paper eq. 2)

    p_burn = p_h (1 + p_veg) (1 + p_den) p_w p_s

where ``p_h = 0.58``; ``p_veg`` and ``p_den`` belong to the neighbour's vegetation (Table 1);
``p_w = exp(c1 V) exp(V c2 (cos theta - 1))`` with ``c1 = 0.045``, ``c2 = 0.131`` s/m, V the
wind speed and theta the angle between the wind's direction of travel and the direction of
spread (eq. 4-5); ``p_s = exp(a theta_s)`` with ``a = 0.078`` per degree and theta_s the slope
angle ``atan((E_neighbour - E_burning) / l)``, l one cell side or sqrt 2 sides on a diagonal
(eq. 6-8). The product is capped at 1.

The paper's burning cell burns out in the next step. Here a cell burns for ``burn_time_s``
(one step by default, the paper's rule) and tries its neighbours in every step it burns: a
longer fire gives a vehicle time to put it out, which is what the drill measures. Ignitions
within one step are drawn from one seeded numpy ``Generator`` in cell order, so a drill
replays identically.

The step touches only the burning cells and their neighbours (index arithmetic on the flat
array), so its cost grows with the fire front, not with the forest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sitl_bridge._terrain import P_DEN, P_VEG, Terrain

# Alexandridis et al. (2008), section 3 and Table 1 (the values the paper fitted to Spetses).
P_H = 0.58
C1_S_PER_M = 0.045
C2_S_PER_M = 0.131
A_PER_DEG = 0.078

NO_FUEL, UNBURNT, BURNING, BURNT = np.uint8(0), np.uint8(1), np.uint8(2), np.uint8(3)

# The eight neighbours as (dx, dy), x east and y north.
NEIGHBOURS: tuple[tuple[int, int], ...] = (
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Wind:
    """Wind over the forest: speed and the compass direction it blows *from* (grid north 0,
    east 90), the meteorological convention (a 270 wind blows toward the east)."""

    speed_m_s: float = 0.0
    from_deg: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_m_s) and self.speed_m_s >= 0):
            raise ValueError(f"wind speed {self.speed_m_s} m/s must be a number >= 0")
        if not math.isfinite(self.from_deg):
            raise ValueError(f"wind direction {self.from_deg} is not a number")


def wind_factor(wind: Wind, dx: int, dy: int) -> float:
    """``p_w`` for spread along ``(dx, dy)`` (Alexandridis et al. 2008, eq. 4-5).

    >>> round(wind_factor(Wind(speed_m_s=10, from_deg=270), 1, 0), 4)  # downwind
    1.5683
    >>> round(wind_factor(Wind(speed_m_s=10, from_deg=270), -1, 0), 4)  # upwind
    0.1142
    """
    toward = math.radians(wind.from_deg + 180.0)
    spread = math.atan2(dx, dy)  # compass bearing of the step
    theta = spread - toward
    v = wind.speed_m_s
    return math.exp(C1_S_PER_M * v) * math.exp(v * C2_S_PER_M * (math.cos(theta) - 1.0))


@dataclass(frozen=True, slots=True, kw_only=True)
class FireParams:
    """The automaton's time: sim seconds per step and how long a cell burns."""

    step_s: float = 10.0
    burn_time_s: float = 10.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.step_s) and self.step_s > 0):
            raise ValueError(f"step {self.step_s} s must be positive")
        if not (math.isfinite(self.burn_time_s) and self.burn_time_s >= self.step_s):
            raise ValueError(f"burn time {self.burn_time_s} s must be at least one step")


class Fire:
    """The automaton's state over a terrain, stepped in place.

    Parameters
    ----------
    terrain : Terrain
        Fuel and elevation (obstacles do not matter to the fire; fuel does).
    rng : numpy.random.Generator
        The only source of randomness: the same seed replays the same fire.
    params : FireParams
        Step length and burn time.
    wind : Wind
        Initial wind; change it with :meth:`set_wind`.

    Examples
    --------
    >>> from planners import Grid
    >>> fire = Fire(Terrain.from_grid(Grid.from_ascii('.....\\n.....\\n.....')),
    ...             rng=np.random.default_rng(1))
    >>> fire.ignite([(2, 1)])
    1
    >>> fire.step(); fire.burning_count() + fire.burnt_count() > 1
    True
    """

    def __init__(
        self,
        terrain: Terrain,
        *,
        rng: np.random.Generator,
        params: FireParams | None = None,
        wind: Wind | None = None,
    ) -> None:
        self.terrain = terrain
        self.rng = rng
        self.params = params or FireParams()
        self.width, self.height = terrain.width, terrain.height
        self.state = np.where(terrain.has_fuel, UNBURNT, NO_FUEL).astype(np.uint8)
        # Sim time at which each burning cell burns out (inf where not burning).
        self.burn_out_s = np.full(self.state.shape, np.inf, dtype=np.float64)
        self.time_s = 0.0
        self.steps = 0
        self.extinguished = 0
        self._burnt = 0
        self._burning: npt.NDArray[np.intp] = np.empty(0, dtype=np.intp)  # flat indices
        veg, den = P_VEG[terrain.vegetation], P_DEN[terrain.density]
        self._base = (P_H * (1.0 + veg) * (1.0 + den)).ravel()
        self._slope = self._slope_factors(terrain)
        self.wind = wind or Wind()
        self._wind_p = np.array([wind_factor(self.wind, dx, dy) for dx, dy in NEIGHBOURS])

    # -- inputs ----------------------------------------------------------------------------

    def set_wind(self, wind: Wind) -> None:
        self.wind = wind
        self._wind_p = np.array([wind_factor(wind, dx, dy) for dx, dy in NEIGHBOURS])

    def remove_fuel(self, cells: npt.NDArray[np.intp]) -> None:
        """Make ``cells`` (``(n, 2)`` x, y) a firebreak; a burning cell there keeps burning."""
        idx = cells[:, 1] * self.width + cells[:, 0]
        flat = self.state.reshape(-1)
        flat[idx[flat[idx] == UNBURNT]] = NO_FUEL

    def ignite(self, cells: list[tuple[int, int]] | npt.NDArray[np.intp]) -> int:
        """Set unburnt cells on fire now; returns how many caught (no fuel or burnt ones don't)."""
        arr = np.asarray(cells, dtype=np.intp).reshape(-1, 2)
        idx = np.unique(arr[:, 1] * self.width + arr[:, 0])
        flat = self.state.reshape(-1)
        idx = idx[flat[idx] == UNBURNT]
        self._set_burning(idx)
        return int(idx.size)

    def extinguish(self, idx: npt.NDArray[np.intp]) -> int:
        """Put out burning cells (flat indices): they count as burnt and never reignite."""
        flat = self.state.reshape(-1)
        idx = idx[flat[idx] == BURNING]
        flat[idx] = BURNT
        self.burn_out_s.reshape(-1)[idx] = np.inf
        self._burning = np.setdiff1d(self._burning, idx, assume_unique=True)
        self._burnt += int(idx.size)
        self.extinguished += int(idx.size)
        return int(idx.size)

    # -- the automaton ---------------------------------------------------------------------

    def step(self) -> None:
        """Advance one time step: spread from every burning cell, then burn out the old ones."""
        flat = self.state.reshape(-1)
        src = self._burning
        new: list[npt.NDArray[np.intp]] = []
        if src.size:
            sx, sy = src % self.width, src // self.width
            for k, (dx, dy) in enumerate(NEIGHBOURS):
                tx, ty = sx + dx, sy + dy
                inside = (tx >= 0) & (tx < self.width) & (ty >= 0) & (ty < self.height)
                s, t = src[inside], (ty * self.width + tx)[inside]
                fuel = flat[t] == UNBURNT
                s, t = s[fuel], t[fuel]
                p = self._base[t] * self._wind_p[k]
                if self._slope is not None:
                    p = p * self._slope[k][s]
                hit = self.rng.random(t.size) < p
                new.append(t[hit])
        self.time_s += self.params.step_s
        self.steps += 1
        out = self._burning[self.burn_out_s.reshape(-1)[self._burning] <= self.time_s + 1e-9]
        if out.size:
            flat[out] = BURNT
            self.burn_out_s.reshape(-1)[out] = np.inf
            self._burning = np.setdiff1d(self._burning, out, assume_unique=True)
            self._burnt += int(out.size)
        if new:
            idx = np.unique(np.concatenate(new))
            self._set_burning(idx[flat[idx] == UNBURNT])

    def _set_burning(self, idx: npt.NDArray[np.intp]) -> None:
        if not idx.size:
            return
        self.state.reshape(-1)[idx] = BURNING
        self.burn_out_s.reshape(-1)[idx] = self.time_s + self.params.burn_time_s
        self._burning = np.union1d(self._burning, idx)

    def _slope_factors(self, terrain: Terrain) -> list[npt.NDArray[np.float64]] | None:
        """``p_s`` per direction, indexed by the *burning* cell's flat index."""
        if terrain.elevation_m is None:
            return None
        elev = terrain.elevation_m
        cell_m = terrain.grid.resolution_m
        out = []
        for dx, dy in NEIGHBOURS:
            target = np.full_like(elev, np.nan)
            ys = slice(max(0, -dy), elev.shape[0] - max(0, dy))
            xs = slice(max(0, -dx), elev.shape[1] - max(0, dx))
            yt = slice(max(0, dy), elev.shape[0] + min(0, dy))
            xt = slice(max(0, dx), elev.shape[1] + min(0, dx))
            target[ys, xs] = elev[yt, xt]
            run_m = cell_m * (math.sqrt(2.0) if dx and dy else 1.0)
            theta_deg = np.degrees(np.arctan((target - elev) / run_m))
            out.append(np.exp(A_PER_DEG * np.nan_to_num(theta_deg)).ravel())
        return out

    # -- what the drill counts -------------------------------------------------------------

    def burning_cells(self) -> npt.NDArray[np.intp]:
        """The burning cells as an ``(n, 2)`` array of x, y, in flat-index order."""
        b = self._burning
        return np.stack([b % self.width, b // self.width], axis=1)

    def burning_flat(self) -> npt.NDArray[np.intp]:
        return self._burning

    def burning_count(self) -> int:
        return int(self._burning.size)

    def burnt_count(self) -> int:
        """Burnt cells, the extinguished ones included (their fuel is spent or soaked)."""
        return self._burnt
