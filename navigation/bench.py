"""Navigation micro-benchmarks, run side by side in one process.

(b) our planner vs ``pyastar2d`` (C++ A*) on the same random 1000x1000 costmaps: time ratio, and
path cost / length ratio, both paths scored by :func:`reasonnav.navigation.planner.path_cost`;
(c) frontier extraction time on a large map; mapping integrate time per 360-ray scan.
Parts (a) sim/wall time ratio and (d) episode peak memory need the simulator: pass
``episode_fn`` returning a dict of figures and they are printed alongside.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

import cv2
import numpy as np

from reasonnav.navigation.costmap import inflate
from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper
from reasonnav.navigation.planner import path_cost, path_length, plan, warmup, weights_from_costs
from reasonnav.perception.frontiers import extract_frontiers
from reasonnav.types import LaserScan, OccupancyGrid, Pose2D


def random_building_grid(rng: np.random.Generator, size: int = 1000, resolution: float = 0.05) -> OccupancyGrid:
    """A random cluttered occupancy grid: rectangular obstacles and wall segments on free space."""
    data = np.zeros((size, size), dtype=np.int8)
    n = size * size // 4000
    for _ in range(n):
        r, c = rng.integers(0, size, 2)
        if rng.random() < 0.5:
            h, w = rng.integers(4, 40, 2)
        elif rng.random() < 0.5:
            h, w = 3, int(rng.integers(40, 200))
        else:
            h, w = int(rng.integers(40, 200)), 3
        data[r : r + h, c : c + w] = 100
    data[:2, :] = data[-2:, :] = 100
    data[:, :2] = data[:, -2:] = 100
    return OccupancyGrid(data=data, resolution=resolution, origin=(0.0, 0.0))


def _timed(fn: Callable[[], Any], repeat: int = 1) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_planner(n_grids: int = 3, pairs: int = 3, size: int = 1000, seed: int = 0) -> dict[str, float]:
    """Our planner vs pyastar2d on identical weights (8-connected); returns aggregate ratios."""
    import pyastar2d

    # Load (or compile, the first time ever) the planner's numba kernels outside the timed queries.
    warm_s = warmup()
    rng = np.random.default_rng(seed)
    ours_t, astar_t, cost_ratio, len_ratio = [], [], [], []
    for _ in range(n_grids):
        grid = random_building_grid(rng, size)
        costs = inflate(grid, 0.3, 0.8, 3.0)
        weights = weights_from_costs(costs)
        free = np.argwhere(np.isfinite(weights))
        done = 0
        while done < pairs:
            s, g = free[rng.integers(len(free))], free[rng.integers(len(free))]
            if math.hypot(*(s - g)) < size / 2:
                continue  # long queries only: the hard case
            start, goal = (int(s[0]), int(s[1])), (int(g[0]), int(g[1]))
            ta, pa = _timed(lambda st=start, go=goal, wt=weights: pyastar2d.astar_path(wt, st, go, allow_diagonal=True))
            to, po = _timed(lambda st=start, go=goal, wt=weights: plan(wt, st, go))
            if pa is None or po is None:
                if (pa is None) != (po is None):
                    raise RuntimeError(f"planners disagree on reachability for {start} -> {goal}")
                continue
            astar_t.append(ta)
            ours_t.append(to)
            cost_ratio.append(path_cost(weights, po) / path_cost(weights, [tuple(p) for p in pa]))
            len_ratio.append(path_length(po) / path_length(pa.tolist()))
            done += 1
    return {
        "planner_ms_mean": 1e3 * float(np.mean(ours_t)),
        "pyastar2d_ms_mean": 1e3 * float(np.mean(astar_t)),
        "planner_time_ratio": float(np.sum(ours_t) / np.sum(astar_t)),
        "planner_cost_ratio_mean": float(np.mean(cost_ratio)),
        "planner_cost_ratio_max": float(np.max(cost_ratio)),
        "planner_length_ratio_mean": float(np.mean(len_ratio)),
        "planner_queries": float(len(ours_t)),
        "planner_warmup_s": warm_s,
    }


def bench_frontiers(size: int = 1000, seed: int = 1) -> dict[str, float]:
    """Frontier extraction on a large, partly explored map."""
    rng = np.random.default_rng(seed)
    grid = random_building_grid(rng, size)
    data = grid.data.copy()
    yy, xx = np.mgrid[0:size, 0:size]
    # Explored: a union of discs, the rest unknown, so the boundary is long and ragged.
    explored = np.zeros((size, size), dtype=bool)
    for _ in range(40):
        cy, cx = rng.integers(size // 5, 4 * size // 5, 2)
        explored |= (yy - cy) ** 2 + (xx - cx) ** 2 < int(rng.integers(40, 160)) ** 2
    data[~explored] = -1
    g = OccupancyGrid(data=data, resolution=grid.resolution, origin=grid.origin)
    free = np.argwhere(g.free_mask() & (cv2.distanceTransform((data < 65).astype(np.uint8), cv2.DIST_L2, 5) > 10))
    robot = free[len(free) // 2]
    x, y = g.cell_to_world(int(robot[0]), int(robot[1]))
    t, fr = _timed(lambda: extract_frontiers(g, (x, y)), repeat=5)
    return {"frontier_ms": 1e3 * t, "frontier_count": float(len(fr))}


def bench_mapping(n_scans: int = 50, seed: int = 2) -> dict[str, float]:
    """Per-scan integrate time for 360-ray scans (mixed returns and no-returns, 12 m range)."""
    rng = np.random.default_rng(seed)
    mapper = OccupancyMapper(MappingConfig())
    scans = []
    for i in range(n_scans):
        r = rng.uniform(0.5, 10.0, 360).astype(np.float32)
        r[rng.random(360) < 0.2] = np.inf
        pose = Pose2D(0.1 * i, 0.05 * i, 0.1 * i)
        scans.append(LaserScan(-math.pi, 2 * math.pi / 360, r, 12.0, pose, 0.1 * i))
    mapper.integrate(scans[0])
    t0 = time.perf_counter()
    for s in scans:
        mapper.integrate(s)
    return {"mapping_ms_per_scan": 1e3 * (time.perf_counter() - t0) / n_scans}


def run_nav_bench(
    out: TextIO = sys.stdout,
    episode_fn: Callable[[], dict[str, float]] | None = None,
    n_grids: int = 3,
    pairs: int = 3,
) -> dict[str, float]:
    """Run all navigation benchmarks and print them.

    Args:
        out: where to print.
        episode_fn: optional simulator hook returning e.g. ``{"sim_wall_ratio": ..., "peak_rss_mb": ...}``.
        n_grids: random 1000x1000 grids for the planner comparison.
        pairs: long start/goal queries per grid.

    Returns:
        All figures in one dict.
    """
    results: dict[str, float] = {}
    results.update(bench_planner(n_grids=n_grids, pairs=pairs))
    print(
        f"(b) planner vs pyastar2d on {int(results['planner_queries'])} long queries, 1000x1000 grids: "
        f"ours {results['planner_ms_mean']:.1f} ms, pyastar2d {results['pyastar2d_ms_mean']:.1f} ms, "
        f"time ratio {results['planner_time_ratio']:.2f}x (target <= 1.5x); "
        f"path cost ratio mean {results['planner_cost_ratio_mean']:.3f} / max {results['planner_cost_ratio_max']:.3f}"
        f" (<= 1 is no worse), length ratio {results['planner_length_ratio_mean']:.3f}; "
        f"JIT warm-up (not timed above) {results['planner_warmup_s']:.2f} s",
        file=out,
    )
    results.update(bench_frontiers())
    print(
        f"(c) frontier extraction, 1000x1000 map: {results['frontier_ms']:.1f} ms "
        f"({int(results['frontier_count'])} frontiers; target <= 20 ms)",
        file=out,
    )
    results.update(bench_mapping())
    print(f"    mapping integrate: {results['mapping_ms_per_scan']:.2f} ms per 360-ray scan", file=out)
    if episode_fn is not None:
        ep = episode_fn()
        for k, v in ep.items():
            results[k] = float(v)
            print(f"(a/d) {k}: {v:.3f}" if isinstance(v, float) else f"(a/d) {k}: {v}", file=out)
    return results


if __name__ == "__main__":  # pragma: no cover
    run_nav_bench()
