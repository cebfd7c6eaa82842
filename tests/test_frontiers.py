"""Frontier extraction on hand-made maps."""

from __future__ import annotations

import numpy as np
import pytest

from reasonnav.perception.frontiers import FrontierError, extract_frontiers
from reasonnav.types import OccupancyGrid

RES = 0.05


def _grid(data: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(data=data.astype(np.int8), resolution=RES, origin=(0.0, 0.0))


def test_corridor_open_at_both_ends_has_two_frontiers_at_the_ends() -> None:
    data = np.full((60, 200), -1)
    data[20:40, 40:160] = 0  # explored corridor 6 m x 1 m, x in [2, 8], y in [1, 2]
    data[18:20, 40:160] = 100
    data[40:42, 40:160] = 100
    frontiers = extract_frontiers(_grid(data), (5.0, 1.5), robot_radius=0.2, min_size=0.3)
    assert len(frontiers) == 2
    xs = sorted(f.midpoint[0] for f in frontiers)
    assert xs[0] == pytest.approx(2.0, abs=0.1)
    assert xs[1] == pytest.approx(8.0, abs=0.1)
    for f in frontiers:
        assert f.midpoint[1] == pytest.approx(1.5, abs=0.1)
        assert 0.3 <= f.size <= 1.0
        assert f.points.shape[1] == 2


def test_room_with_one_open_doorway_has_one_frontier() -> None:
    data = np.full((120, 120), -1)
    data[20:100, 20:100] = 0  # 4 m x 4 m explored room
    data[18:20, 18:102] = 100
    data[100:102, 18:102] = 100
    data[18:102, 18:20] = 100
    data[18:102, 100:102] = 100
    data[100:102, 50:70] = 0  # 1 m doorway in the north wall, unknown beyond
    frontiers = extract_frontiers(_grid(data), (3.0, 3.0), robot_radius=0.2, min_size=0.2)
    assert len(frontiers) == 1
    x, y = frontiers[0].midpoint
    assert x == pytest.approx(3.0, abs=0.15)
    assert y == pytest.approx(5.05, abs=0.15)


def test_closed_room_and_narrow_gap_have_none() -> None:
    data = np.full((120, 120), -1)
    data[20:100, 20:100] = 0
    data[18:20, 18:102] = 100
    data[100:102, 18:102] = 100
    data[18:102, 18:20] = 100
    data[18:102, 100:102] = 100
    assert extract_frontiers(_grid(data), (3.0, 3.0)) == []
    data[100:102, 58:62] = 0  # 0.2 m crack: narrower than the robot
    assert extract_frontiers(_grid(data), (3.0, 3.0), robot_radius=0.3) == []


def test_only_robots_region_and_tiny_pockets_dropped() -> None:
    data = np.full((100, 200), -1)
    data[10:90, 10:90] = 0  # robot's region, open to the unknown all round
    data[10:90, 90:92] = 100  # wall between the regions
    data[10:90, 110:190] = 0  # another explored region the robot cannot reach
    data[50, 50] = -1  # a one-cell unexplored speck inside the robot's region
    frontiers = extract_frontiers(_grid(data), (2.0, 2.0), robot_radius=0.1, min_size=0.5)
    assert frontiers, "the open boundary of the robot's region is a frontier"
    for f in frontiers:
        assert f.points[:, 0].max() < 4.6  # nothing from the unreachable region east of the wall
        assert not (abs(f.midpoint[0] - 2.5) < 0.2 and abs(f.midpoint[1] - 2.5) < 0.2)


def test_robot_outside_explored_space_and_bad_input() -> None:
    data = np.full((50, 50), -1)
    assert extract_frontiers(_grid(data), (1.0, 1.0)) == []
    with pytest.raises(FrontierError, match=">= 0"):
        extract_frontiers(_grid(data), (1.0, 1.0), robot_radius=-1.0)


@pytest.mark.parametrize("min_size", [0.0, 0.05, 0.12, 0.3, 0.5, 0.707, 1.5])
def test_length_prefilter_keeps_exactly_the_frontiers_of_the_plain_loop(min_size: float) -> None:
    import cv2

    from reasonnav.perception.frontiers import _frontiers_of

    rng = np.random.default_rng(7)
    for _ in range(6):
        data = np.where(rng.random((80, 90)) < 0.55, 0, -1)  # free cells among unknown specks
        data[rng.random(data.shape) < 0.05] = 100
        region = (data == 0).astype(np.uint8)
        region = np.pad(region, 1)
        touches = np.pad((data == -1).astype(np.uint8), 1, constant_values=1)
        touches = cv2.dilate(touches, np.ones((3, 3), np.uint8)).astype(bool)
        contours, _ = cv2.findContours(region, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        grid = _grid(data)
        got = _frontiers_of(grid, contours, touches, (0, 0), min_size)
        # min_size 0 skips no run (the pre-filter's bound is below every run): the plain loop's list,
        # from which the exact size test keeps the same frontiers in the same order.
        want = [f for f in _frontiers_of(grid, contours, touches, (0, 0), 0.0) if f.size >= min_size]
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            assert g.size == w.size and g.midpoint == w.midpoint and np.array_equal(g.points, w.points)
