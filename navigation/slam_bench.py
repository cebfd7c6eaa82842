"""``reasonnav bench slam``: SLAM against raw odometry on long scripted drives (same run, same noise).

A drive follows paths planned on the true corridor network between random far-apart waypoints,
steered from the true pose (the drive is scripted: what is measured is the estimate, not the
navigation). At every lidar scan the SLAM pose and the raw odometry pose are compared with the truth
(absolute trajectory error); a second mapper integrates the same scans at the raw odometry pose, so
both maps are scored against the true free space at the end (IoU over the cells each map classified
as free or occupied, cells within one cell of a wall excluded, as ``tests/test_explore.py`` scores
exploration), and so is a third map built from the same scans at the true pose (the metric's ceiling). CPU is
``time.process_time`` of the SLAM's own calls against the whole drive's process CPU.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import sys
import time
from typing import Any

import numpy as np
from scipy import ndimage

from reasonnav.types import OccupancyGrid, Pose2D, wrap_angle


def truth_grid(plan: Any, level: int, resolution: float = 0.1, doors: bool = False) -> OccupancyGrid:
    """The true free space of a floor as an occupancy grid (0 free, 100 wall)."""
    from reasonnav.sim.layout import free_space

    free, origin = free_space(plan, level, resolution=resolution, doors=doors, elevators=False)
    data = np.where(free, 0, 100).astype(np.int8)
    return OccupancyGrid(data=data, resolution=resolution, origin=origin)


def map_iou(grid: OccupancyGrid, plan: Any, level: int) -> float:
    """IoU of a map's free cells with the true free space, over the cells the map classified.

    A cell counts when the map calls it free (< FREE_THRESHOLD) or occupied (>= OCCUPIED_THRESHOLD);
    cells it has not decided on (unknown, or seen too few times) are not scored, nor cells within
    one cell of a true wall (ambiguous at the map's resolution).
    """
    from reasonnav.sim.layout import free_space

    truth, origin = free_space(plan, level, resolution=grid.resolution, doors=True, elevators=False)
    rows, cols = grid.data.shape
    res = grid.resolution
    ti = np.floor((grid.origin[1] + (np.arange(rows) + 0.5) * res - origin[1]) / res).astype(int)
    tj = np.floor((grid.origin[0] + (np.arange(cols) + 0.5) * res - origin[0]) / res).astype(int)
    inside = (ti[:, None] >= 0) & (ti[:, None] < truth.shape[0]) & (tj[None, :] >= 0) & (tj[None, :] < truth.shape[1])
    true_free = truth[np.clip(ti, 0, truth.shape[0] - 1)][:, np.clip(tj, 0, truth.shape[1] - 1)] & inside
    mapped_free = (grid.data >= 0) & (grid.data < OccupancyGrid.FREE_THRESHOLD)
    observed = mapped_free | (grid.data >= OccupancyGrid.OCCUPIED_THRESHOLD)
    wall = ~true_free
    near_wall = ndimage.binary_dilation(wall, iterations=1) & ~wall
    score = ~near_wall & observed
    inter = int((mapped_free & true_free & score).sum())
    union = int(((mapped_free | true_free) & score).sum())
    return inter / max(union, 1)


class CorridorDriver:
    """Drives a :class:`SimRobot` along the true corridors to random far-apart waypoints.

    Args:
        robot: the simulated robot (steered with ``drive()`` from its true pose).
        seed: waypoint choice.
        speed: m/s.
        min_leg: metres; waypoints are at least this far from the robot (straight line).
    """

    def __init__(self, robot: Any, seed: int = 0, speed: float = 0.6, min_leg: float = 10.0) -> None:
        from reasonnav.navigation.costmap import inflate

        self.robot = robot
        self.rng = np.random.default_rng(seed)
        self.speed = speed
        self.min_leg = min_leg
        self.grid = truth_grid(robot.plan, robot.floor())
        self.costs = inflate(self.grid, 0.35, 0.8, 3.0)
        t = robot.truth_pose()
        lab, _ = ndimage.label(self.grid.data == 0)
        r, c = self._cell(t.x, t.y)
        mine = lab == lab[r, c]
        # Waypoints: free cells at least 0.6 m from a wall, in the start's connected region.
        deep = ndimage.binary_erosion(mine, iterations=int(math.ceil(0.6 / self.grid.resolution)))
        self.cells = np.argwhere(deep)
        if len(self.cells) == 0:
            raise ValueError("no drivable corridor cells around the start")
        self.path: list[tuple[float, float]] = []
        self.idx = 0
        self.legs = 0

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        res = self.grid.resolution
        return int((y - self.grid.origin[1]) / res), int((x - self.grid.origin[0]) / res)

    def _new_path(self) -> None:
        from reasonnav.navigation.planner import plan_path

        t = self.robot.truth_pose()
        for _ in range(50):
            r, c = self.cells[self.rng.integers(len(self.cells))]
            res = self.grid.resolution
            gx, gy = self.grid.origin[0] + (c + 0.5) * res, self.grid.origin[1] + (r + 0.5) * res
            if math.hypot(gx - t.x, gy - t.y) < self.min_leg:
                continue
            path = plan_path(self.grid, t, (gx, gy), costs=self.costs)
            if path is not None and len(path) > 2:
                self.path, self.idx = path, 0
                self.legs += 1
                return
        raise RuntimeError("no reachable waypoint found")

    def command(self) -> None:
        """Set the drive command for the next step (pure pursuit on the true pose)."""
        t = self.robot.truth_pose()
        if not self.path or self.idx >= len(self.path) - 1 and math.hypot(
                self.path[-1][0] - t.x, self.path[-1][1] - t.y) < 0.3:
            self._new_path()
        while self.idx < len(self.path) - 1 and math.hypot(self.path[self.idx][0] - t.x,
                                                           self.path[self.idx][1] - t.y) < 0.7:
            self.idx += 1
        gx, gy = self.path[self.idx]
        dx, dy = gx - t.x, gy - t.y
        d = math.hypot(dx, dy)
        heading = math.atan2(dy, dx)
        err = wrap_angle(heading - t.yaw)
        v = self.speed * min(1.0, d / 0.5) * max(0.0, math.cos(err))
        # Holonomic base: move along the path, turn to face it.
        c, s = math.cos(t.yaw), math.sin(t.yaw)
        ux, uy = (dx / max(d, 1e-9)) * v, (dy / max(d, 1e-9)) * v
        self.robot.drive(c * ux + s * uy, -s * ux + c * uy, float(np.clip(2.0 * err, -1.0, 1.0)))


def slam_drive(plan: Any, distance: float, noise: str = "default", seed: int = 0, camera: bool = False,
               on_progress: Any = None) -> dict[str, Any]:
    """Drive ``distance`` metres with SLAM on; score SLAM and raw odometry in the same run.

    Args:
        plan: a FloorPlan.
        distance: metres of driving.
        noise: odometry preset name (``SimConfig.odometry_noise``).
        seed: simulator and waypoint seed.
        camera: render the camera stream too (an episode's sensor load; off is faster).
        on_progress: called with a status line every 100 m.

    Returns:
        Figures: ATE RMSE / max (m) for SLAM and odometry, map IoU for both, CPU, SLAM counters.
    """
    from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper
    from reasonnav.sim.robot import SimConfig, SimRobot

    cfg = SimConfig(odometry_noise=noise, slam=True)
    if not camera:
        cfg.camera_rate = 0.0
    robot = SimRobot(plan, cfg, seed=seed)
    odo_map = OccupancyMapper(MappingConfig(max_range=cfg.lidar_range))
    truth_map = OccupancyMapper(MappingConfig(max_range=cfg.lidar_range))  # the metric's ceiling: exact poses
    driver = CorridorDriver(robot, seed=seed)
    err_s: list[float] = []
    err_o: list[float] = []
    last_stamp = -1.0
    cpu0 = time.process_time()
    next_report = 100.0
    try:
        while robot.distance_travelled < distance:
            driver.command()
            robot.spin_once(cfg.step)
            scan = robot.scan()
            if scan is not None and scan.stamp != last_stamp:
                last_stamp = scan.stamp
                t = robot.truth_pose()
                s, o = robot.pose(), robot.odometry_pose()
                err_s.append(math.hypot(s.x - t.x, s.y - t.y))
                err_o.append(math.hypot(o.x - t.x, o.y - t.y))
                odo_map.integrate(scan, o)
                truth_map.integrate(scan, t)
            if on_progress is not None and robot.distance_travelled >= next_report:
                on_progress(f"  {robot.distance_travelled:6.0f} m  SLAM err {err_s[-1]:.3f} m  odometry err "
                            f"{err_o[-1]:.3f} m  loops {robot.slam.stats.loop_closures}")
                next_report += 100.0
        cpu = time.process_time() - cpu0
        st = robot.slam.stats
        es, eo = np.array(err_s), np.array(err_o)
        level = robot.floor()
        return {
            "world": plan.name,
            "noise": noise,
            "distance_m": round(robot.distance_travelled, 1),
            "sim_s": round(robot.clock(), 1),
            "scans": st.scans,
            "slam_ate_rmse_m": round(float(np.sqrt(np.mean(es**2))), 4),
            "slam_ate_max_m": round(float(es.max()), 4),
            "odom_ate_rmse_m": round(float(np.sqrt(np.mean(eo**2))), 4),
            "odom_ate_max_m": round(float(eo.max()), 4),
            "slam_map_iou": round(map_iou(robot.occupancy(), plan, level), 4),
            "odom_map_iou": round(map_iou(odo_map.grid(), plan, level), 4),
            "truth_pose_map_iou": round(map_iou(truth_map.grid(), plan, level), 4),
            "slam_cpu_per_scan_ms": round(1000 * st.cpu_s / max(st.scans, 1), 3),
            "slam_cpu_share": round(st.cpu_s / max(cpu, 1e-9), 4),
            "drive_cpu_s": round(cpu, 1),
            "keyframes": st.keyframes,
            "loop_closures": st.loop_closures,
            "loop_attempts": st.loop_attempts,
            "map_rebuilds": st.map_rebuilds,
            "weak_matches": st.weak_matches,
            "degenerate_loops": st.degenerate_loops,
            "gated_loops": st.gated_loops,
            "coarse_searches": st.coarse_searches,
            "cpu_match_s": round(st.cpu_match_s, 2),
            "cpu_loop_s": round(st.cpu_loop_s, 2),
            "cpu_rebuild_s": round(st.cpu_rebuild_s, 2),
        }
    finally:
        robot.close()


def main(argv: list[str] | None = None) -> int:
    """``reasonnav bench slam``."""
    p = argparse.ArgumentParser(
        prog="reasonnav bench slam",
        description="SLAM against raw odometry in the same drive: ATE (RMSE, max) and map IoU against the true "
        "free space, on the hospital and a generated building, default and harsh odometry noise; SLAM CPU per "
        "scan and its share of the drive's CPU. Targets: ATE max <= 0.15 m (default) / 0.3 m (harsh) over "
        "500 m, map IoU >= 0.9, SLAM CPU <= 20 %% of an episode's.",
    )
    p.add_argument("--distance", type=float, default=500.0, help="metres per drive (default 500)")
    p.add_argument("--worlds", default="hospital,generated", help="comma-separated: built-in world names, floor-plan "
                   "files, or 'generated' (default: hospital,generated)")
    p.add_argument("--rooms", type=int, default=200, help="rooms of the generated building (default 200)")
    p.add_argument("--noise", default="default,harsh", help="odometry presets (default: default,harsh)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--camera", action="store_true", help="render the camera stream during the drives too")
    p.add_argument("--json", help="also write the rows to this JSON file")
    args = p.parse_args(argv)
    from reasonnav.sim.floorplan import FloorPlanError, load_floorplan
    from reasonnav.sim.robot import ODOMETRY_PRESETS

    if args.distance <= 0:
        print("reasonnav bench slam: --distance must be > 0", file=sys.stderr)
        return 2
    noises = [n.strip() for n in args.noise.split(",") if n.strip()]
    bad = [n for n in noises if n not in ODOMETRY_PRESETS]
    if bad or not noises:
        print(f"reasonnav bench slam: unknown noise preset(s) {bad} (presets: {', '.join(ODOMETRY_PRESETS)})",
              file=sys.stderr)
        return 2
    plans = []
    for w in [w.strip() for w in args.worlds.split(",") if w.strip()]:
        if w == "generated":
            from reasonnav.sim.generator import generate

            plans.append(generate(seed=args.seed + 1, rooms=args.rooms, floors=1))
            continue
        try:
            plans.append(load_floorplan(w))
        except (FloorPlanError, OSError, ValueError) as e:
            print(f"reasonnav bench slam: world {w!r}: {e}", file=sys.stderr)
            return 2
    rows = []
    for plan in plans:
        for noise in noises:
            print(f"{plan.name}, {noise} noise, {args.distance:.0f} m ...", flush=True)
            rows.append(slam_drive(plan, args.distance, noise, seed=args.seed, camera=args.camera,
                                   on_progress=lambda line: print(line, flush=True)))
            print("  " + json.dumps(rows[-1]), flush=True)  # each row as soon as it is measured
    cols = ["world", "noise", "distance_m", "slam_ate_rmse_m", "slam_ate_max_m", "odom_ate_rmse_m", "odom_ate_max_m",
            "slam_map_iou", "odom_map_iou", "truth_pose_map_iou", "slam_cpu_per_scan_ms", "slam_cpu_share",
            "loop_closures", "gated_loops", "map_rebuilds",
            "weak_matches"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(str(r[c]) for c in cols) + " |")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"peak RSS {peak:.0f} MB; command: reasonnav bench slam " + " ".join(argv or sys.argv[1:]))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=1)
    return 0


__all__ = ["CorridorDriver", "Pose2D", "main", "map_iou", "slam_drive", "truth_grid"]


if __name__ == "__main__":
    sys.exit(main())
