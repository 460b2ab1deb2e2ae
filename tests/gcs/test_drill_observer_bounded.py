"""The drill's observer stays bounded however long the drill runs: a vehicle's path and the
fire's growth are thinned to at most ``MAX_SERIES`` points, evenly spaced, while the distance
driven still counts every pose (the soak: a drill of hours must not grow without end)."""

from __future__ import annotations

import itertools
import math

import pytest

from gcs.cli._drill_observer import MAX_SERIES, Observer, Thinned, VehicleTrack
from logs import SimClock


def test_a_thinned_series_keeps_the_first_and_evenly_spaced_samples() -> None:
    s = Thinned[int](cap=100)
    for i in range(100_000):
        s.append(i)
        assert len(s) <= 100
    kept = list(s)
    assert kept[0] == 0
    steps = {b - a for a, b in itertools.pairwise(kept)}
    assert steps == {s.stride}  # evenly spaced
    assert kept[-1] > 100_000 - 2 * s.stride  # and it reaches (nearly) the newest sample
    assert len(kept) > 50  # it halves only when full


def test_a_series_under_its_cap_keeps_everything() -> None:
    s = Thinned[int](cap=10)
    for i in range(10):
        s.append(i)
    assert list(s) == list(range(10)) and s.stride == 1
    assert s[0] == 0 and s[-1] == 9 and s[2:4] == [2, 3]


def test_a_cap_below_two_is_refused() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        Thinned[int](cap=1)


def test_a_long_drive_keeps_a_bounded_path_and_the_exact_distance() -> None:
    track = VehicleTrack(sysid=1)
    n = 5 * MAX_SERIES
    for i in range(n):  # 0.1 m a pose along a circle of 100 m radius
        a = i * 0.001
        track.add(100 * math.cos(a), 100 * math.sin(a))
    assert len(track.points_m) <= MAX_SERIES
    assert track.points_m[0] == (100.0, 0.0)  # home: where it started
    assert track.distance_m == pytest.approx(100 * 0.001 * (n - 1), rel=1e-6)
    # At rest the pose jitters below a centimetre: neither distance nor points.
    a = (n - 1) * 0.001
    rest = (100 * math.cos(a), 100 * math.sin(a))
    before = (len(track.points_m), track.distance_m)
    for i in range(1000):
        track.add(rest[0] + (0.004 if i % 2 else -0.004), rest[1])
    assert (len(track.points_m), track.distance_m) == before


def test_hours_of_worlds_keep_a_bounded_growth_curve() -> None:
    obs = Observer(site="s", clock=SimClock(epoch_ns=0, speedup=1.0))
    for i in range(3 * MAX_SERIES):
        obs._world({"version": 1, "stamp_ns": i, "sim_s": float(i), "width": 10, "height": 10,
                    "burning": [[i % 10, 0]], "blocked_added": [], "burnt_count": i})  # fmt: skip
    assert len(obs.growth) <= MAX_SERIES
    assert obs.growth[0] == (0.0, 1, 0)
    assert obs.ever_burning == {(x, 0) for x in range(10)}  # bounded by the grid
    assert obs.world["sim_s"] == 3 * MAX_SERIES - 1  # the latest world, always
