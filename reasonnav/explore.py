"""Closest-frontier exploration: the low-level stream on its own (``reasonnav explore``).

The robot maps the floor with its lidar and repeatedly drives to the closest frontier (by path
length on its own map) until no frontier is left or the time limit is reached. Useful to check
mapping, planning and frontier extraction in a new building before running a delivery.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from reasonnav.types import NavState, Pose2D


@dataclass
class ExploreConfig:
    """Settings of an exploration run.

    Attributes:
        world: built-in world name, floor-plan file, or a FloorPlan object.
        seed: seed for the simulator's noise.
        time_limit: seconds of simulated time (the paper's 15 minutes).
        out_dir: where the JSONL log and the map PNG go.
        tick: seconds of simulated time per loop step.
        camera: render the camera stream while exploring (costs wall time; off just maps).
        min_frontier: metres of boundary below which a frontier is ignored.
        frontier_retry_radius: metres; a frontier that failed is not tried again within this radius.
        settle_time: seconds without any reachable frontier before the floor counts as explored.
        sim_config: a :class:`reasonnav.sim.robot.SimConfig` (default: its defaults).
    """

    world: Any = "hospital"
    seed: int = 0
    time_limit: float = 900.0
    out_dir: Path = Path("runs/explore")
    tick: float = 0.1
    camera: bool = True
    min_frontier: float = 0.6
    frontier_retry_radius: float = 1.0
    settle_time: float = 2.0
    sim_config: Any = None


@dataclass
class ExploreResult:
    """What an exploration run achieved."""

    sim_time: float
    wall_time: float
    distance: float
    explored_area: float
    goals: int
    failed_goals: int
    finished: bool
    log_path: str
    map_png: str
    trajectory: list[tuple[float, float]] = field(default_factory=list)

    @property
    def sim_wall_ratio(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / max(self.wall_time, 1e-9)


class JsonlLog:
    """Append-only JSONL log, flushed after every record so nothing is lost on a crash."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._f: TextIO = path.open("a", encoding="utf-8")

    def write(self, kind: str, **data: Any) -> None:
        """Append one record ``{"kind": kind, ...}`` and flush it."""
        self._f.write(json.dumps({"kind": kind, **data}, default=_jsonable) + "\n")
        self._f.flush()

    def close(self) -> None:
        """Close the file."""
        self._f.close()


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "__dataclass_fields__"):
        return asdict(obj)
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return str(obj)


def _explored_area(grid: Any) -> float:
    return float(grid.free_mask().sum()) * grid.resolution**2


def run_explore(cfg: ExploreConfig, on_progress: Callable[[str], None] | None = None) -> ExploreResult:
    """Explore a simulated floor with closest-frontier selection.

    Args:
        cfg: the run's settings.
        on_progress: called with a one-line status about every 10 s of simulated time.

    Returns:
        The run's figures and the paths of its log and map picture.
    """
    from reasonnav.navigation.planner import path_length, plan_path
    from reasonnav.navigation.render import render_map, save_png
    from reasonnav.perception.frontiers import extract_frontiers
    from reasonnav.sim.floorplan import FloorPlan, load_floorplan
    from reasonnav.sim.robot import SimConfig, SimRobot

    plan = cfg.world if isinstance(cfg.world, FloorPlan) else load_floorplan(cfg.world)
    sim_cfg = cfg.sim_config if cfg.sim_config is not None else SimConfig()
    if not cfg.camera:
        sim_cfg.camera_rate = 0.0
    robot = SimRobot(plan, sim_cfg, seed=cfg.seed)
    out = Path(cfg.out_dir)
    log = JsonlLog(out / "explore.jsonl")
    settings = {k: v for k, v in asdict(cfg).items() if k not in ("world", "sim_config")}
    log.write("start", config=settings, world=plan.name, pose=robot.pose().as_tuple())
    wall0 = time.perf_counter()
    failed: list[tuple[float, float]] = []
    trajectory: list[tuple[float, float]] = []
    goals = failed_goals = 0
    next_report = 0.0
    next_pose_log = 0.0
    active_goal: tuple[float, float] | None = None
    no_frontier_since: float | None = None
    finished = False
    try:
        while robot.clock() < cfg.time_limit:
            robot.spin_once(cfg.tick)
            now = robot.clock()
            pose = robot.pose()
            if not trajectory or math.hypot(pose.x - trajectory[-1][0], pose.y - trajectory[-1][1]) > 0.1:
                trajectory.append((pose.x, pose.y))
            if now >= next_pose_log:
                log.write("pose", t=now, pose=pose.as_tuple())
                next_pose_log = now + 1.0
            status = robot.navigation_status()
            if active_goal is not None and status.state == NavState.ACTIVE:
                pass
            else:
                if active_goal is not None:
                    log.write("goal_end", t=now, goal=active_goal, state=status.state.value, reason=status.reason)
                    if status.state != NavState.SUCCEEDED:
                        failed.append(active_goal)
                        failed_goals += 1
                    active_goal = None
                grid = robot.occupancy()
                frontiers = [
                    f
                    for f in extract_frontiers(grid, (pose.x, pose.y), min_size=cfg.min_frontier)
                    if all(math.dist(f.midpoint, p) > cfg.frontier_retry_radius for p in failed)
                ]
                best, best_len, best_path = None, math.inf, None
                # Closest by path length on the robot's own map; Euclidean order keeps planning cheap.
                for f in sorted(frontiers, key=lambda f: math.dist(f.midpoint, (pose.x, pose.y)))[:6]:
                    path = plan_path(grid, pose, f.midpoint)
                    if path is None:
                        continue
                    length = path_length(path)
                    if length < best_len:
                        best, best_len, best_path = f, length, path
                if best is None:
                    # A new map needs a few scans before cells read as free: wait before giving up.
                    if no_frontier_since is None:
                        no_frontier_since = now
                    if now - no_frontier_since >= cfg.settle_time:
                        finished = True
                        log.write("done", t=now, reason="no reachable frontier left")
                        break
                    continue
                no_frontier_since = None
                yaw = math.atan2(best.midpoint[1] - pose.y, best.midpoint[0] - pose.x)
                robot.navigate_to(Pose2D(best.midpoint[0], best.midpoint[1], yaw), tolerance=0.4)
                active_goal = best.midpoint
                goals += 1
                log.write("goal", t=now, goal=best.midpoint, path_length=best_len, n_frontiers=len(frontiers),
                          path=best_path[:: max(1, len(best_path) // 50)])
            if on_progress and now >= next_report:
                grid = robot.occupancy()
                on_progress(
                    f"t={now:6.1f}s  explored={_explored_area(grid):7.1f} m2  "
                    f"distance={robot.distance_travelled:6.1f} m  goals={goals} failed={failed_goals}"
                )
                next_report = now + 10.0
    finally:
        wall = time.perf_counter() - wall0
        grid = robot.occupancy()
        image = render_map(grid, pose=robot.pose(), trajectory=trajectory, title=f"{plan.name}: exploration")
        map_png = out / "map.png"
        save_png(image, map_png)
        # The grid itself, for scripts and tests (nav_msgs/OccupancyGrid conventions: row 0 is south).
        np.savez_compressed(out / "map.npz", data=grid.data, resolution=grid.resolution, origin=np.array(grid.origin))
        result = ExploreResult(
            sim_time=robot.clock(),
            wall_time=wall,
            distance=robot.distance_travelled,
            explored_area=_explored_area(grid),
            goals=goals,
            failed_goals=failed_goals,
            finished=finished,
            log_path=str(log.path),
            map_png=str(map_png),
            trajectory=trajectory,
        )
        log.write("end", **{k: v for k, v in asdict(result).items() if k != "trajectory"})
        log.close()
    return result
