"""The fire: Alexandridis et al. (2008) spread over fuel, wind and slope, and its bookkeeping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners import Grid
from sitl_bridge._fire import (
    BURNING,
    BURNT,
    NO_FUEL,
    UNBURNT,
    Fire,
    FireParams,
    Wind,
    wind_factor,
)
from sitl_bridge._terrain import Density, Terrain, Vegetation
from sitl_bridge._world import CommandError, World


def _terrain(
    width: int,
    height: int,
    *,
    vegetation: Vegetation = Vegetation.THICKETS,
    density: Density = Density.NORMAL,
    elevation_m: np.ndarray | None = None,
) -> Terrain:
    grid = Grid.from_occupancy(np.zeros((height, width), dtype=bool))
    return Terrain.from_grid(grid, vegetation=vegetation, density=density, elevation_m=elevation_m)


def _burn(terrain: Terrain, seed: int, steps: int, wind: Wind | None = None) -> Fire:
    fire = Fire(terrain, rng=np.random.default_rng(seed), wind=wind)
    fire.ignite([(terrain.width // 2, terrain.height // 2)])
    for _ in range(steps):
        fire.step()
    return fire


def _affected(fire: Fire) -> np.ndarray:
    """(n, 2) x, y of every cell the fire has reached."""
    ys, xs = np.nonzero((fire.state == BURNING) | (fire.state == BURNT))
    return np.stack([xs, ys], axis=1).astype(float)


def _ellipse_ratio(cells: np.ndarray) -> float:
    """Major over minor axis of the burnt area's second-moment ellipse."""
    eig = np.linalg.eigvalsh(np.cov(cells.T))
    return math.sqrt(eig[1] / eig[0])


def test_probability_is_the_papers_product() -> None:
    # Pine (+0.4), dense (+0.3), 5 m/s wind from the west, spreading east, flat ground.
    wind = Wind(speed_m_s=5.0, from_deg=270.0)
    expected = 0.58 * 1.4 * 1.3 * math.exp(0.045 * 5) * math.exp(5 * 0.131 * (math.cos(0) - 1))
    assert wind_factor(wind, 1, 0) == pytest.approx(math.exp(0.045 * 5))
    # Crosswind: theta = 90 degrees.
    assert wind_factor(wind, 0, 1) == pytest.approx(math.exp(0.045 * 5) * math.exp(-5 * 0.131))
    assert min(expected, 1.0) == 1.0  # capped: this combination always ignites
    fire = Fire(
        _terrain(3, 1, vegetation=Vegetation.AGRICULTURAL, density=Density.SPARSE),
        rng=np.random.default_rng(0),
        wind=Wind(speed_m_s=0.0),
    )
    assert fire._base[1] == pytest.approx(0.58 * 0.7 * 0.6)


def test_no_spread_into_no_fuel_or_across_a_firebreak() -> None:
    # Dense pine in a 20 m/s wind toward the east: every attempt succeeds (p capped at 1).
    terrain = _terrain(41, 21, vegetation=Vegetation.PINE, density=Density.DENSE)
    for seed in range(5):
        world = World.create(terrain, seed=seed, wind=Wind(speed_m_s=20.0, from_deg=270.0))
        world.block([[30, y] for y in range(21)], firebreak=True)
        world.ignite([(5, 10)])
        for _ in range(60):
            world.step()
        state = world.fire.state
        assert (state[:, 30] == NO_FUEL).all()
        assert (state[:, 31:] == UNBURNT).all(), "the fire jumped the firebreak"
        assert (state[:, 29] == BURNT).any(), "the fire never reached the break"


def test_obstacles_without_fuel_do_not_burn() -> None:
    grid = Grid.from_ascii(
        """
        .........
        ....#....
        ...#.#...
        ....#....
        .........
        """.replace(" ", "")
    )
    terrain = Terrain.from_grid(grid, vegetation=Vegetation.PINE, density=Density.DENSE)
    fire = Fire(terrain, rng=np.random.default_rng(0))  # p = 0.58 x 1.4 x 1.3, capped at 1
    fire.ignite([(0, 0)])
    for _ in range(30):
        fire.step()
    # The rock stays rock; the cell it rings still burns, reached over the diagonals (the
    # automaton's neighbourhood is all eight cells, so a plus of rock is no firebreak).
    assert (fire.state[grid.blocked] == NO_FUEL).all()
    assert fire.state[2, 4] == BURNT
    assert fire.burnt_count() == grid.free_cells()


def test_wind_elongates_the_burnt_area_downwind() -> None:
    terrain = _terrain(161, 161)
    ratios = {}
    for speed in (0.0, 4.0, 8.0):
        per_seed = []
        for seed in range(6):
            fire = _burn(terrain, seed, 40, Wind(speed_m_s=speed, from_deg=270.0))
            cells = _affected(fire)
            per_seed.append(_ellipse_ratio(cells))
            if speed > 0:
                # Toward the east: the centroid moves downwind.
                assert cells[:, 0].mean() > 80 + 2
        ratios[speed] = float(np.mean(per_seed))
    assert ratios[0.0] < 1.15
    assert ratios[0.0] < ratios[4.0] < ratios[8.0]
    assert ratios[8.0] > 1.5


def test_zero_wind_flat_ground_spreads_symmetrically_on_average() -> None:
    terrain = _terrain(121, 121)
    dx, dy, east, north = [], [], [], []
    for seed in range(16):
        cells = _affected(_burn(terrain, seed, 30)) - 60
        dx.append(cells[:, 0].mean())
        dy.append(cells[:, 1].mean())
        east.append((cells[:, 0] > 0).sum() / max(1, (cells[:, 0] < 0).sum()))
        north.append((cells[:, 1] > 0).sum() / max(1, (cells[:, 1] < 0).sum()))
    assert abs(np.mean(dx)) < 1.0
    assert abs(np.mean(dy)) < 1.0
    assert np.mean(east) == pytest.approx(1.0, abs=0.1)
    assert np.mean(north) == pytest.approx(1.0, abs=0.1)


def test_upslope_spreads_faster() -> None:
    # Ground rising toward the north at 10 degrees.
    rise = math.tan(math.radians(10.0))
    elevation = np.repeat(np.arange(101, dtype=float)[:, None] * rise, 101, axis=1)
    sloped, flat = _terrain(101, 101, elevation_m=elevation), _terrain(101, 101)
    up, down, flat_up, centroid = [], [], [], []
    for seed in range(8):
        cells = _affected(_burn(sloped, seed, 25)) - 50
        up.append((cells[:, 1] > 0).sum())
        down.append((cells[:, 1] < 0).sum())
        centroid.append(cells[:, 1].mean())
        flat_up.append(((_affected(_burn(flat, seed, 25)) - 50)[:, 1] > 0).sum())
    # More ground burns uphill than downhill, and more uphill than on the flat.
    assert np.mean(up) > 1.3 * np.mean(down)
    assert np.mean(up) > 1.1 * np.mean(flat_up)
    assert np.mean(centroid) > 2.0


def test_slope_factor_uses_the_diagonal_run() -> None:
    # A single step up of 1 m over one 1 m cell: theta 45 degrees; over the diagonal, atan(1/√2).
    elevation = np.array([[0.0, 1.0], [1.0, 1.0]])
    fire = Fire(_terrain(2, 2, elevation_m=elevation), rng=np.random.default_rng(0))
    assert fire._slope is not None
    east, north_east = fire._slope[0][0], fire._slope[1][0]
    assert east == pytest.approx(math.exp(0.078 * 45.0))
    assert north_east == pytest.approx(math.exp(0.078 * math.degrees(math.atan(1 / math.sqrt(2)))))


def test_same_seed_replays_and_another_seed_differs() -> None:
    terrain = _terrain(60, 60)
    a, b, c = (_burn(terrain, s, 20, Wind(speed_m_s=3.0, from_deg=45.0)) for s in (7, 7, 8))
    assert np.array_equal(a.state, b.state)
    assert not np.array_equal(a.state, c.state)


def test_a_cell_burns_for_its_burn_time_then_is_burnt() -> None:
    terrain = _terrain(1, 1)
    fire = Fire(terrain, rng=np.random.default_rng(0), params=FireParams(step_s=5, burn_time_s=15))
    fire.ignite([(0, 0)])
    states = []
    for _ in range(4):
        fire.step()
        states.append(int(fire.state[0, 0]))
    assert states == [BURNING, BURNING, BURNT, BURNT]
    assert fire.burnt_count() == 1
    assert fire.burning_count() == 0


def test_bad_parameters_and_commands_are_refused() -> None:
    with pytest.raises(ValueError, match="burn time"):
        FireParams(step_s=10, burn_time_s=5)
    with pytest.raises(ValueError, match="wind speed"):
        Wind(speed_m_s=-1.0)
    world = World.create(_terrain(5, 5), seed=0)
    with pytest.raises(CommandError) as err:
        world.ignite([(5, 0)])
    assert err.value.code == "out_of_grid"
    with pytest.raises(CommandError) as err:
        world.ignite([(1.5, 0)])
    assert err.value.code == "bad_request"
    world.block([[2, 2]], firebreak=True)
    with pytest.raises(CommandError) as err:
        world.ignite([(2, 2)])
    assert err.value.code == "no_fuel"
    with pytest.raises(CommandError) as err:
        world.set_wind("fast", 0)
    assert err.value.code == "bad_request"
    with pytest.raises(CommandError) as err:
        world.block([[1, 2, 3]])
    assert err.value.code == "bad_request"
    assert world.fire.burning_count() == 0
