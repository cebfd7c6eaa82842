"""Inflation layer: lethal, inscribed, exponential decay, unknown handling."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.navigation.costmap import INSCRIBED, LETHAL, UNKNOWN, CostmapError, inflate
from reasonnav.types import OccupancyGrid


def _grid(data: np.ndarray) -> OccupancyGrid:
    return OccupancyGrid(data=data.astype(np.int8), resolution=0.05, origin=(0.0, 0.0))


def test_costs_follow_nav2_inflation() -> None:
    data = np.zeros((41, 41))
    data[20, 20] = 100
    costs = inflate(_grid(data), robot_radius=0.3, inflation_radius=0.8, cost_scaling=3.0)
    assert costs.dtype == np.uint8 and costs.shape == (41, 41)
    assert costs[20, 20] == LETHAL
    assert costs[20, 26] == INSCRIBED  # 0.30 m: inside the inscribed radius
    assert costs[20, 27] < INSCRIBED  # 0.35 m
    expected = 252 * math.exp(-3.0 * (0.5 - 0.3))
    assert abs(int(costs[20, 30]) - expected) <= 1  # 0.50 m
    assert costs[20, 37] == 0  # 0.85 m: beyond the inflation radius
    # Monotone decay away from the obstacle.
    row = costs[20, 20:38].astype(int)
    assert (np.diff(row) <= 0).all()


def test_unknown_cells_keep_unknown_cost_unless_inscribed() -> None:
    data = np.full((30, 30), -1)
    data[:, :15] = 0
    data[10, 14] = 100
    costs = inflate(_grid(data))
    assert costs[0, 29] == UNKNOWN
    assert costs[10, 16] == INSCRIBED  # unknown but within the robot radius of an obstacle
    assert costs[10, 25] == UNKNOWN  # unknown, in the decay zone: stays unknown
    assert costs[0, 0] == 0


def test_no_obstacles_is_all_free() -> None:
    costs = inflate(_grid(np.zeros((10, 10))))
    assert (costs == 0).all()


def test_bad_input() -> None:
    with pytest.raises(CostmapError, match=">= 0"):
        inflate(_grid(np.zeros((5, 5))), robot_radius=-1.0)
