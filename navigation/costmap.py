"""Nav2-style inflation layer: occupancy grid -> uint8 costmap.

Costs follow nav2_costmap_2d: 254 lethal on obstacle cells, 253 inscribed within the robot radius
(the robot's centre there means a collision), an exponential decay
``252 * exp(-cost_scaling * (d - robot_radius))`` out to the inflation radius, 0 beyond, and 255
for unknown cells (which, as with Nav2's default ``inflate_unknown: false``, only take the
inscribed or lethal cost, never the decaying one).
"""

from __future__ import annotations

import cv2
import numpy as np

from reasonnav.types import OccupancyGrid

FREE = 0
MAX_NON_OBSTACLE = 252
INSCRIBED = 253
LETHAL = 254
UNKNOWN = 255


class CostmapError(ValueError):
    """Bad input to the inflation layer."""


def obstacle_distance(grid: OccupancyGrid) -> np.ndarray:
    """Euclidean distance from every cell centre to the nearest occupied cell centre.

    Args:
        grid: occupancy grid.

    Returns:
        HxW float32 distances in metres (0 on occupied cells; large where there is no obstacle).
    """
    occ = grid.occupied_mask()
    if not occ.any():
        return np.full(grid.shape, np.float32(1e6), dtype=np.float32)
    src = np.where(occ, 0, 255).astype(np.uint8)
    dist = cv2.distanceTransform(src, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return dist * np.float32(grid.resolution)


def inflate(
    grid: OccupancyGrid,
    robot_radius: float = 0.3,
    inflation_radius: float = 0.8,
    cost_scaling: float = 3.0,
    unknown_cost: int = UNKNOWN,
) -> np.ndarray:
    """Build the inflated costmap of an occupancy grid.

    Args:
        grid: the robot's occupancy grid (occupied where ``data >= OCCUPIED_THRESHOLD``).
        robot_radius: metres (the inscribed radius).
        inflation_radius: metres; beyond it the cost is 0.
        cost_scaling: 1/metres; decay rate of the inflation cost.
        unknown_cost: cost of unknown cells not within the inscribed radius of an obstacle.

    Returns:
        HxW uint8 costs, same indexing as ``grid.data`` (row 0 south).

    Raises:
        CostmapError: on a non-2D grid or negative radii.
    """
    if not isinstance(grid, OccupancyGrid) or grid.data.ndim != 2:
        raise CostmapError("inflate needs an OccupancyGrid with 2D data")
    if robot_radius < 0 or inflation_radius < 0 or cost_scaling < 0:
        raise CostmapError(
            f"radii and cost_scaling must be >= 0, got robot_radius={robot_radius}, "
            f"inflation_radius={inflation_radius}, cost_scaling={cost_scaling}"
        )
    if not 0 <= unknown_cost <= 255:
        raise CostmapError(f"unknown_cost must fit in uint8, got {unknown_cost}")
    dist = obstacle_distance(grid)
    # A little slack so a radius that is a whole number of cells is inclusive, as in Nav2.
    slack = np.float32(1e-4)
    decay = MAX_NON_OBSTACLE * np.exp(-cost_scaling * np.maximum(dist - robot_radius, 0.0))
    costs = np.where(dist <= inflation_radius + slack, decay, 0.0).astype(np.uint8)
    costs[dist <= robot_radius + slack] = INSCRIBED
    costs[grid.occupied_mask()] = LETHAL
    unknown = grid.unknown_mask() & (costs < INSCRIBED)
    costs[unknown] = unknown_cost
    return costs
