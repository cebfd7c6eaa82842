"""Navigation micro-benchmarks, run side by side in one process.

(b) our planner vs ``pyastar2d`` (C++ A*) on the same random 1000x1000 costmaps: CPU-time ratio
per query (worst) and in aggregate, and path cost / length ratio, both paths scored by
:func:`reasonnav.navigation.planner.path_cost`; (c) frontier extraction time on a large map;
mapping integrate time per 360-ray scan; (e) the map pipeline on scans recorded from exploration
runs (the hospital and a generated building): CPU per simulated second of map update, inflation,
frontier extraction and planning, incremental against whole-map in the same run.
Parts (a) sim/wall time ratio and (d) episode peak memory need the simulator: pass
``episode_fn`` returning a dict of figures and they are printed alongside.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO
from unittest import mock

import cv2
import numpy as np

from reasonnav.navigation.costmap import inflate
from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper, occupancy_values, rasterize_scan
from reasonnav.navigation.planner import path_cost, path_length, plan, plan_path, warmup, weights_from_costs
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
    """Best CPU seconds of this thread over ``repeat`` runs (the machine is shared: not wall time)."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.thread_time()
        out = fn()
        best = min(best, time.thread_time() - t0)
    return best, out


def bench_planner(
    n_grids: int = 3, pairs: int = 3, size: int = 1000, seed: int = 0, repeat: int = 3
) -> dict[str, float]:
    """Our planner vs pyastar2d on identical weights (8-connected), best CPU time of ``repeat`` each.

    Returns:
        Mean times, the aggregate time ratio (sum of ours / sum of theirs), the worst single
        query's ratio, and path cost and length ratios.
    """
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
            ta, pa = _timed(
                lambda st=start, go=goal, wt=weights: pyastar2d.astar_path(wt, st, go, allow_diagonal=True), repeat
            )
            to, po = _timed(lambda st=start, go=goal, wt=weights: plan(wt, st, go), repeat)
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
        "planner_worst_query_ratio": float(np.max(np.asarray(ours_t) / np.asarray(astar_t))),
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
    t, fr = _timed(lambda: extract_frontiers(g, (x, y)), repeat=5)  # a plain grid: the whole-map path
    return {"frontier_ms": 1e3 * t, "frontier_count": float(len(fr))}


def bench_mapping(n_scans: int = 50, seed: int = 2) -> dict[str, float]:
    """Per-scan integrate CPU time for 360-ray scans (mixed returns and no-returns, 12 m range)."""
    rng = np.random.default_rng(seed)
    mapper = OccupancyMapper(MappingConfig())
    scans = []
    for i in range(n_scans):
        r = rng.uniform(0.5, 10.0, 360).astype(np.float32)
        r[rng.random(360) < 0.2] = np.inf
        pose = Pose2D(0.1 * i, 0.05 * i, 0.1 * i)
        scans.append(LaserScan(-math.pi, 2 * math.pi / 360, r, 12.0, pose, 0.1 * i))
    mapper.integrate(scans[0])
    t0 = time.thread_time()
    for s in scans:
        mapper.integrate(s)
    return {"mapping_ms_per_scan": 1e3 * (time.thread_time() - t0) / n_scans}


def record_scans(world: Any, seconds: float, seed: int = 0) -> list[LaserScan]:
    """Scans of an exploration run: every scan the robot's mapper integrated, in order, with poses.

    The world is explored with the closest-frontier explorer (lidar only, seeded).

    Args:
        world: built-in world name, floor-plan file or FloorPlan.
        seconds: simulated seconds to explore.
        seed: simulator seed.
    """
    from reasonnav.explore import ExploreConfig, run_explore

    scans: list[LaserScan] = []
    real = OccupancyMapper.integrate

    def recording(self: OccupancyMapper, scan: LaserScan, pose: Pose2D | None = None) -> Any:
        scans.append(scan)
        return real(self, scan, pose)

    with tempfile.TemporaryDirectory() as out, mock.patch.object(OccupancyMapper, "integrate", recording):
        run_explore(ExploreConfig(world=world, time_limit=seconds, out_dir=out, camera=False, seed=seed))
    return scans


class WholeMapMapper:
    """The previous mapper's costs, for a same-run baseline.

    The same scan windows as :class:`OccupancyMapper`, then the probability of every cell of the
    map (``exp`` over the whole grid) for each published grid. It follows the grid geometry
    (origin, shape) of the real mapper it runs beside, so both grow alike.

    Args:
        config: mapping settings.
    """

    def __init__(self, config: MappingConfig) -> None:
        self.config = config
        self.origin = (0.0, 0.0)
        self.logodds = np.zeros((0, 0), dtype=np.float32)
        self.seen = np.zeros((0, 0), dtype=bool)

    def integrate(self, scan: LaserScan, origin: tuple[float, float], shape: tuple[int, int]) -> None:
        """Fuse one scan into a grid of the given geometry (grown, keeping cells, when it changed)."""
        if shape != self.logodds.shape or origin != self.origin:
            res = self.config.resolution
            rows, cols = self.logodds.shape
            dr = int(round((self.origin[1] - origin[1]) / res)) if rows else 0
            dc = int(round((self.origin[0] - origin[0]) / res)) if cols else 0
            lo = np.zeros(shape, dtype=np.float32)
            seen = np.zeros(shape, dtype=bool)
            lo[dr : dr + rows, dc : dc + cols] = self.logodds
            seen[dr : dr + rows, dc : dc + cols] = self.seen
            self.logodds, self.seen, self.origin = lo, seen, origin
        win = rasterize_scan(scan, scan.pose, origin, self.config)
        if win is None:
            return
        rows, cols = shape
        wn = win.free.shape[0]
        r0, c0 = max(0, win.r0), max(0, win.c0)
        r1, c1 = min(rows, win.r0 + wn), min(cols, win.c0 + wn)
        if r1 <= r0 or c1 <= c0:
            return
        sl = (slice(r0, r1), slice(c0, c1))
        local = (slice(r0 - win.r0, r1 - win.r0), slice(c0 - win.c0, c1 - win.c0))
        lo = self.logodds[sl]
        lo[win.free[local]] += np.float32(self.config.l_free)
        lo[win.hit[local]] += np.float32(self.config.l_occ)
        np.clip(lo, self.config.clamp[0], self.config.clamp[1], out=lo)
        self.seen[sl] |= win.free[local] | win.hit[local]

    def grid_data(self) -> np.ndarray:
        """The published values, computed over the whole map (the previous ``grid()``)."""
        data = occupancy_values(self.logodds)
        data[~self.seen] = -1
        return data


@dataclass
class PipelineResult:
    """CPU milliseconds per simulated second of each stage, incremental and whole-map."""

    label: str
    sim_seconds: float
    cells: int
    incremental: dict[str, float]
    whole: dict[str, float]
    identical: bool


def bench_map_pipeline(
    scans: list[LaserScan],
    label: str,
    bounds: tuple[float, float, float, float] | None = None,
    whole_samples: int = 4,
) -> PipelineResult:
    """Replay recorded scans through the robot's map pipeline, incremental and whole-map.

    The robot's rates: scans at 10 Hz (every scan is integrated), the grid published at 2 Hz, a
    replan (inflation + planning) and a frontier refresh at 1 Hz. The incremental side runs it all;
    the whole-map side integrates every scan the previous way and times the whole-map publish,
    inflation and frontier extraction at ``whole_samples`` evenly spaced 1 Hz instants (they take
    seconds on a large map), scaled to their rates. At those instants both sides' results are
    compared cell for cell.
    """
    cfg = MappingConfig(max_range=12.0)
    n = len(scans)
    sim_s = max(n / 10.0, 0.1)
    mapper = OccupancyMapper(cfg, bounds)
    ref = WholeMapMapper(cfg)
    inc = dict.fromkeys(("map update", "inflation", "frontiers", "planning"), 0.0)
    whole_calls: dict[str, list[float]] = {"map update": [], "inflation": [], "frontiers": []}
    ref_integrate = 0.0
    instants = [i for i in range(n) if i % 10 == 9]
    sampled = set(instants[:: max(1, len(instants) // max(whole_samples, 1))][:whole_samples])
    identical = True
    grid = None
    for i, scan in enumerate(scans):
        t0 = time.thread_time()
        mapper.integrate(scan)
        if i % 5 == 4:
            grid = mapper.grid(stamp=scan.stamp)
        inc["map update"] += time.thread_time() - t0
        t0 = time.thread_time()
        ref.integrate(scan, mapper.origin, mapper.shape)
        ref_integrate += time.thread_time() - t0
        if i % 10 != 9 or grid is None:
            continue
        pose = scan.pose
        t0 = time.thread_time()
        costs = inflate(grid)
        inc["inflation"] += time.thread_time() - t0
        t0 = time.thread_time()
        fronts = extract_frontiers(grid, (pose.x, pose.y))
        inc["frontiers"] += time.thread_time() - t0
        goal = scans[min(i + 100, n - 1)].pose  # where the robot was 10 s later: a real navigation query
        t0 = time.thread_time()
        plan_path(grid, pose, (goal.x, goal.y), costs=costs)
        inc["planning"] += time.thread_time() - t0
        if i in sampled:
            t0 = time.thread_time()
            data = ref.grid_data()
            whole_calls["map update"].append(time.thread_time() - t0)
            plain = OccupancyGrid(data=data, resolution=grid.resolution, origin=grid.origin)
            t0 = time.thread_time()
            costs_whole = inflate(plain)
            whole_calls["inflation"].append(time.thread_time() - t0)
            t0 = time.thread_time()
            fronts_whole = extract_frontiers(plain, (pose.x, pose.y))
            whole_calls["frontiers"].append(time.thread_time() - t0)
            identical &= bool(np.array_equal(data, grid.data) and np.array_equal(costs, costs_whole))
            identical &= len(fronts) == len(fronts_whole) and all(
                a.midpoint == b.midpoint and np.array_equal(a.points, b.points)
                for a, b in zip(fronts, fronts_whole, strict=True)
            )
    rates = {"map update": 2.0, "inflation": 1.0, "frontiers": 1.0}
    whole = {k: 1e3 * float(np.mean(v)) * rates[k] for k, v in whole_calls.items() if v}
    whole["map update"] = whole.get("map update", 0.0) + 1e3 * ref_integrate / sim_s
    return PipelineResult(
        label=label,
        sim_seconds=sim_s,
        cells=int(mapper.shape[0] * mapper.shape[1]),
        incremental={k: 1e3 * v / sim_s for k, v in inc.items()},
        whole=whole,
        identical=identical,
    )


def building_bounds(
    plan: Any, around: tuple[float, float], half: tuple[float, float]
) -> tuple[float, float, float, float]:
    """A fixed map extent: the building's extent clipped to ``around`` +- ``half`` metres."""
    from reasonnav.sim.layout import free_space

    free, origin = free_space(plan, plan.start.floor, resolution=1.0, doors=True, elevators=False)
    x0, y0 = origin
    x1, y1 = x0 + free.shape[1], y0 + free.shape[0]
    return (
        max(x0, around[0] - half[0]),
        max(y0, around[1] - half[1]),
        min(x1, around[0] + half[0]),
        min(y1, around[1] + half[1]),
    )


def _print_pipeline(r: PipelineResult, out: TextIO) -> None:
    print(
        f"(e) map pipeline, {r.label}: {r.sim_seconds:.0f} s simulated, final grid {r.cells / 1e6:.2f} M cells; "
        f"CPU ms per simulated second, incremental vs whole-map (ratio); results identical: "
        f"{'yes' if r.identical else 'NO'}",
        file=out,
    )
    for k, v in r.incremental.items():
        w = r.whole.get(k)
        tail = f"  vs {w:9.1f}  ({w / max(v, 1e-9):6.1f}x)" if w is not None else "  (incremental only)"
        print(f"      {k:<11} {v:9.2f}{tail}", file=out)
    tot_i = sum(r.incremental[k] for k in r.whole)
    tot_w = sum(r.whole.values())
    print(f"      {'total':<11} {tot_i:9.2f}  vs {tot_w:9.1f}  ({tot_w / max(tot_i, 1e-9):6.1f}x)"
          f"  [+ planning {r.incremental['planning']:.2f}]", file=out)


def run_map_pipeline_bench(
    out: TextIO = sys.stdout, seconds: float = 60.0, rooms: int = 800, extent: tuple[float, float] = (400.0, 200.0)
) -> list[PipelineResult]:
    """(e): record exploration scans in the hospital and a generated building, replay the pipeline.

    Args:
        out: where to print.
        seconds: simulated seconds of exploration recorded per world.
        rooms: rooms of the generated building (seed 1, one floor).
        extent: (width, height) metres of the fixed map extent of the last case (a map the size
            a long exploration of the building grows to), centred on the start.
    """
    from reasonnav.sim.generator import generate

    warmup()
    results = []
    hospital = record_scans("hospital", seconds)
    results.append(bench_map_pipeline(hospital, "hospital, map grows as explored"))
    _print_pipeline(results[-1], out)
    big = generate(seed=1, rooms=rooms, floors=1)
    scans = record_scans(big, seconds)
    results.append(bench_map_pipeline(scans, f"{rooms}-room building, map grows as explored"))
    _print_pipeline(results[-1], out)
    start = (big.start.x, big.start.y)
    bounds = building_bounds(big, start, (extent[0] / 2, extent[1] / 2))
    size = f"{bounds[2] - bounds[0]:.0f} x {bounds[3] - bounds[1]:.0f} m"
    results.append(bench_map_pipeline(scans, f"{rooms}-room building, fixed {size} map", bounds))
    _print_pipeline(results[-1], out)
    return results


def run_nav_bench(
    out: TextIO = sys.stdout,
    episode_fn: Callable[[], dict[str, float]] | None = None,
    n_grids: int = 3,
    pairs: int = 3,
    map_seconds: float = 60.0,
    map_rooms: int = 800,
) -> dict[str, float]:
    """Run all navigation benchmarks and print them.

    Args:
        out: where to print.
        episode_fn: optional simulator hook returning e.g. ``{"sim_wall_ratio": ..., "peak_rss_mb": ...}``.
        n_grids: random 1000x1000 grids for the planner comparison.
        pairs: long start/goal queries per grid.
        map_seconds: simulated seconds of exploration recorded per world for (e); 0 skips (e).
        map_rooms: rooms of the generated building in (e).

    Returns:
        All figures in one dict.
    """
    results: dict[str, float] = {}
    results.update(bench_planner(n_grids=n_grids, pairs=pairs))
    print(
        f"(b) planner vs pyastar2d on {int(results['planner_queries'])} long queries, 1000x1000 grids: "
        f"ours {results['planner_ms_mean']:.1f} ms, pyastar2d {results['pyastar2d_ms_mean']:.1f} ms, "
        f"CPU time ratio aggregate {results['planner_time_ratio']:.2f}x (target <= 1.2x), "
        f"worst query {results['planner_worst_query_ratio']:.2f}x (target <= 2x); "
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
    if map_seconds > 0:
        for r in run_map_pipeline_bench(out, seconds=map_seconds, rooms=map_rooms):
            key = r.label.split(",")[0].replace(" ", "_") + ("_fixed" if "fixed" in r.label else "")
            for stage, v in r.incremental.items():
                results[f"pipeline_{key}_{stage.replace(' ', '_')}_ms_per_s"] = v
            results[f"pipeline_{key}_whole_ms_per_s"] = sum(r.whole.values())
            results[f"pipeline_{key}_identical"] = float(r.identical)
    if episode_fn is not None:
        ep = episode_fn()
        for k, v in ep.items():
            results[k] = float(v)
            print(f"(a/d) {k}: {v:.3f}" if isinstance(v, float) else f"(a/d) {k}: {v}", file=out)
    return results


if __name__ == "__main__":  # pragma: no cover
    run_nav_bench()
