"""NavFn-style planner: exact costs against networkx, no-path reporting, goal snapping, metres API."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest

from reasonnav.navigation.costmap import INSCRIBED, LETHAL, UNKNOWN
from reasonnav.navigation.planner import (
    PlannerConfig,
    PlannerError,
    path_cost,
    path_length,
    plan,
    plan_path,
    warmup,
    weights_from_costs,
)
from reasonnav.types import OccupancyGrid, Pose2D


def _random_costs(rng: np.random.Generator, h: int, w: int, density: float) -> np.ndarray:
    costs = rng.integers(0, 200, size=(h, w)).astype(np.uint8)
    costs[rng.random((h, w)) < density] = LETHAL
    return costs


def _exact_cost(weights: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """Independent exact optimum: networkx Dijkstra on the 8-connected graph, same cost model."""
    h, w = weights.shape
    g = nx.Graph()
    for r in range(h):
        for c in range(w):
            if not np.isfinite(weights[r, c]):
                continue
            for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < h and 0 <= cc < w and np.isfinite(weights[rr, cc]):
                    length = math.sqrt(2.0) if dr and dc else 1.0
                    g.add_edge((r, c), (rr, cc), weight=length * 0.5 * (weights[r, c] + weights[rr, cc]))
    try:
        return nx.dijkstra_path_length(g, start, goal, weight="weight")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        return math.inf


def _free_cell(rng: np.random.Generator, weights: np.ndarray) -> tuple[int, int]:
    while True:
        cell = (int(rng.integers(0, weights.shape[0])), int(rng.integers(0, weights.shape[1])))
        if np.isfinite(weights[cell]):
            return cell


def test_path_cost_matches_exact_shortest_path_on_random_grids() -> None:
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(12):
        costs = _random_costs(rng, 36, 44, density=0.25 if trial % 2 else 0.1)
        weights = weights_from_costs(costs)
        start, goal = _free_cell(rng, weights), _free_cell(rng, weights)
        exact = _exact_cost(weights, start, goal)
        path = plan(costs, start, goal)
        if not math.isfinite(exact):
            assert path is None
            continue
        assert path is not None
        assert path[0] == start and path[-1] == goal
        steps = np.abs(np.diff(np.array(path), axis=0)).max(axis=1)
        assert (steps == 1).all(), "path must move to an 8-neighbour every step"
        assert all(np.isfinite(weights[p]) for p in path)
        ours = path_cost(costs, path)
        assert ours <= exact * 1.02 + 1e-9
        assert ours >= exact * (1 - 1e-6)  # cannot beat the optimum: the cost model is the same
        checked += 1
    assert checked >= 8


def _scipy_graph(weights: np.ndarray):  # noqa: ANN202 - scipy sparse matrix
    """The planner's 8-connected graph with its edge costs, for scipy's exact Dijkstra."""
    from scipy.sparse import coo_matrix

    h, w = weights.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = idx[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
        b = idx[max(0, dr) : h - max(0, -dr), max(0, dc) : w - max(0, -dc)]
        wa, wb = weights.ravel()[a.ravel()], weights.ravel()[b.ravel()]
        ok = np.isfinite(wa) & np.isfinite(wb)
        val = (math.sqrt(2.0) if dr and dc else 1.0) * 0.5 * (wa + wb)
        rows += [a.ravel()[ok], b.ravel()[ok]]
        cols += [b.ravel()[ok], a.ravel()[ok]]
        vals += [val[ok], val[ok]]
    data = (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols)))
    return coo_matrix(data, shape=(h * w, h * w)).tocsr()


def test_large_grid_matches_full_unbounded_search() -> None:
    # The crop/limit speed-ups must not change the optimum: compare with a full scipy Dijkstra.
    from scipy.sparse.csgraph import dijkstra

    rng = np.random.default_rng(3)
    h, w = 120, 150
    costs = _random_costs(rng, h, w, density=0.3)
    weights = weights_from_costs(costs).astype(np.float64)
    graph = _scipy_graph(weights)
    for _ in range(6):
        start, goal = _free_cell(rng, weights), _free_cell(rng, weights)
        exact = float(dijkstra(graph, indices=start[0] * w + start[1])[goal[0] * w + goal[1]])
        path = plan(costs, start, goal)
        if not math.isfinite(exact):
            assert path is None
        else:
            assert path is not None
            assert path_cost(costs, path) == pytest.approx(exact, rel=1e-6)


def test_window_widens_until_its_optimum_is_global() -> None:
    # A costly band between start and goal with a cheap way round far outside the first window:
    # the window search must find the detour (and use more than one search to prove it).
    from scipy.sparse.csgraph import dijkstra

    from reasonnav.navigation.planner import search_stats

    h, w = 400, 400
    weights = np.ones((h, w))
    weights[20:, 180:220] = 60.0  # crossing costs ~2400; around the top end ~2 * 200 cells
    weights[300:320, 100:300] = np.inf  # and a wall, so the window must also route round it
    graph = _scipy_graph(weights)
    start, goal = (200, 150), (200, 250)
    before = search_stats()
    path = plan(weights, start, goal)
    after = search_stats()
    exact = float(dijkstra(graph, indices=start[0] * w + start[1])[goal[0] * w + goal[1]])
    assert path is not None and path[0] == start and path[-1] == goal
    assert path_cost(weights, path) == pytest.approx(exact, rel=1e-9)
    assert min(r for r, _ in path) < 20, "the optimum goes round the band's open end"
    assert after["searches"] - before["searches"] >= 2
    # A short query in open space stays in its window: no search of the whole grid.
    before = search_stats()
    local = plan(weights, (100, 20), (140, 60))
    after = search_stats()
    assert local is not None and after["whole_grid"] == before["whole_grid"]
    assert path_cost(weights, local) == pytest.approx(
        float(dijkstra(graph, indices=100 * w + 20)[140 * w + 60]), rel=1e-9
    )


def test_reports_no_path_when_walled_off() -> None:
    costs = np.zeros((30, 30), dtype=np.uint8)
    costs[:, 15] = LETHAL
    assert plan(costs, (5, 5), (5, 25)) is None
    costs[10, 15] = 0  # open a one-cell gap
    path = plan(costs, (5, 5), (5, 25))
    assert path is not None and (10, 15) in path


def test_unknown_policy() -> None:
    costs = np.zeros((20, 20), dtype=np.uint8)
    costs[:, 10] = UNKNOWN
    assert plan(costs, (5, 2), (5, 18), allow_unknown=False) is None
    path = plan(costs, (5, 2), (5, 18), allow_unknown=True)
    assert path is not None
    # Unknown cells cost more than free ones, so a free detour is preferred when short.
    costs[:, 10] = UNKNOWN
    costs[5, 10] = 0
    path = plan(costs, (2, 2), (2, 18), allow_unknown=True, unknown_cost=2000.0)
    assert path is not None and (5, 10) in path


def test_goal_in_lethal_space_snaps_within_tolerance() -> None:
    costs = np.zeros((40, 40), dtype=np.uint8)
    costs[18:23, 18:23] = LETHAL
    costs[17:24, 17:24][costs[17:24, 17:24] == 0] = INSCRIBED
    path = plan(costs, (2, 2), (20, 20), goal_tolerance=5.0)
    assert path is not None
    end = path[-1]
    assert costs[end] < INSCRIBED
    assert math.hypot(end[0] - 20, end[1] - 20) <= 5.0
    assert plan(costs, (2, 2), (20, 20), goal_tolerance=1.0) is None


def test_snapped_goal_must_be_reachable() -> None:
    costs = np.zeros((30, 30), dtype=np.uint8)
    costs[:, 14:16] = LETHAL  # goal cell sits in this wall; nearest free cell on the far side only
    costs[0:30, 16] = 0
    costs[:, 17] = LETHAL  # ... and that strip (column 16) is sealed off from the start
    path = plan(costs, (5, 5), (10, 15), goal_tolerance=3.0)
    assert path is not None
    assert path[-1][1] == 13  # snapped to the reachable side, not to column 16


def test_start_in_inflated_zone_leaves_it() -> None:
    costs = np.zeros((20, 20), dtype=np.uint8)
    costs[:, 0:3] = INSCRIBED
    path = plan(costs, (10, 1), (10, 15))
    assert path is not None and path[0] == (10, 1) and path[-1] == (10, 15)


def test_plan_path_in_metres() -> None:
    data = np.zeros((60, 80), dtype=np.int8)
    data[:, 40] = 100
    data[45:, 40] = 0  # gap in the north
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(-1.0, -1.0))
    path = plan_path(grid, Pose2D(0.0, 0.0), (2.5, 0.0), PlannerConfig(robot_radius=0.1, inflation_radius=0.3))
    assert path is not None
    assert path[0] == (0.0, 0.0)
    assert math.hypot(path[-1][0] - 2.5, path[-1][1] - 0.0) < 0.05
    # The path must go through the gap (north of y = -1 + 45 * 0.05 = 1.25 m).
    assert max(p[1] for p in path) > 1.25
    assert path_length(path) > 2 * 1.25


def test_bad_input_raises_clear_errors() -> None:
    costs = np.zeros((10, 10), dtype=np.uint8)
    with pytest.raises(PlannerError, match="outside"):
        plan(costs, (0, 0), (10, 3))
    with pytest.raises(PlannerError, match="2D"):
        plan(np.zeros(5, dtype=np.uint8), (0, 0), (1, 1))
    with pytest.raises(PlannerError, match="uint8"):
        plan(np.zeros((5, 5), dtype=np.int32), (0, 0), (1, 1))


def test_path_cost_and_length_helpers() -> None:
    weights = np.ones((5, 5), dtype=np.float32)
    assert path_cost(weights, [(0, 0), (0, 4)]) == pytest.approx(4.0)
    assert path_cost(weights, [(0, 0), (1, 1)]) == pytest.approx(math.sqrt(2))
    weights[0, 2] = np.inf
    assert path_cost(weights, [(0, 0), (0, 4)]) == math.inf
    assert path_length([(0, 0), (3, 4)]) == pytest.approx(5.0)
    assert path_length([(1, 1)]) == 0.0


def test_every_direction_on_free_space_is_exact_and_unflipped() -> None:
    # The search runs on a flipped copy of the grid (tie-breaking towards the start): each of the
    # four quadrant directions must come back in the caller's frame with the octile optimum.
    costs = np.zeros((60, 70), dtype=np.uint8)
    costs[20:40, 30] = LETHAL
    weights = weights_from_costs(costs)
    for start, goal in (((5, 5), (50, 60)), ((50, 60), (5, 5)), ((5, 60), (50, 5)), ((50, 5), (5, 60))):
        path = plan(costs, start, goal)
        assert path is not None and path[0] == start and path[-1] == goal
        steps = np.abs(np.diff(np.array(path), axis=0)).max(axis=1)
        assert (steps == 1).all()
        assert all(np.isfinite(weights[p]) for p in path)
        # rel 1e-6: the networkx reference sums float32 edge weights.
        assert path_cost(costs, path) == pytest.approx(_exact_cost(weights, start, goal), rel=1e-6)


def test_float64_and_non_contiguous_weights() -> None:
    rng = np.random.default_rng(11)
    weights = 1.0 + 3.0 * rng.random((30, 40))
    weights[rng.random((30, 40)) < 0.2] = np.inf
    start, goal = _free_cell(rng, weights), _free_cell(rng, weights)
    exact = _exact_cost(weights, start, goal)
    path = plan(weights, start, goal)
    assert path is not None
    assert path_cost(weights, path) == pytest.approx(exact, rel=1e-9)
    # A transposed (non-contiguous) view plans the transposed problem.
    path_t = plan(weights.T, (start[1], start[0]), (goal[1], goal[0]))
    assert path_t is not None
    assert path_cost(weights.T, path_t) == pytest.approx(exact, rel=1e-9)


def test_bad_float_weights_raise() -> None:
    weights = np.ones((5, 5), dtype=np.float64)
    weights[2, 2] = np.nan
    with pytest.raises(PlannerError, match="NaN"):
        plan(weights, (0, 0), (4, 4))
    weights[2, 2] = 0.0
    with pytest.raises(PlannerError, match="positive"):
        plan(weights, (0, 0), (4, 4))


def test_warmup_is_idempotent() -> None:
    warmup()
    assert warmup() >= 0.0
