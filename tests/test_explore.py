"""Closest-frontier exploration of the small pybullet world: the robot's own map against the truth."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy import ndimage

from reasonnav.explore import ExploreConfig, run_explore
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.layout import free_space


def test_exploring_the_small_world_maps_its_free_space(tmp_path: Path) -> None:
    # Lidar only (no camera) keeps this fast; the mapping is what is under test, so odometry is exact
    # here (with drift the map is a few centimetres off the truth, as slam_toolbox's would be).
    from reasonnav.sim.robot import SimConfig

    sim = SimConfig(odom_trans_noise=0.0, odom_rot_noise=0.0, odom_drift_noise=0.0)
    res = run_explore(ExploreConfig(world="small", time_limit=300.0, out_dir=tmp_path, camera=False, sim_config=sim))
    assert res.finished, "exploration should run out of frontiers before the time limit"
    assert Path(res.map_png).exists()
    kinds = [json.loads(line)["kind"] for line in Path(res.log_path).read_text().splitlines()]
    assert kinds[0] == "start" and kinds[-1] == "end" and "goal" in kinds and "pose" in kinds

    plan = load_floorplan("small")
    grid = res_grid(tmp_path)
    truth, origin = free_space(plan, plan.start.floor, resolution=grid["resolution"], doors=True, elevators=False)
    # Resample the truth onto the robot's grid.
    rows, cols = grid["data"].shape
    ys = grid["origin"][1] + (np.arange(rows) + 0.5) * grid["resolution"]
    xs = grid["origin"][0] + (np.arange(cols) + 0.5) * grid["resolution"]
    ti = np.floor((ys - origin[1]) / grid["resolution"]).astype(int)
    tj = np.floor((xs - origin[0]) / grid["resolution"]).astype(int)
    inside = (ti[:, None] >= 0) & (ti[:, None] < truth.shape[0]) & (tj[None, :] >= 0) & (tj[None, :] < truth.shape[1])
    true_free = np.zeros((rows, cols), dtype=bool)
    true_free[inside] = truth[np.clip(ti, 0, truth.shape[0] - 1)[:, None].repeat(cols, 1)[inside],
                              np.clip(tj, 0, truth.shape[1] - 1)[None, :].repeat(rows, 0)[inside]]
    mapped_free = (grid["data"] >= 0) & (grid["data"] < 25)
    # Cells within one cell of a wall are ambiguous at this resolution; score the rest.
    wall = ~true_free
    near_wall = ndimage.binary_dilation(wall, iterations=1) & ~wall
    score = ~near_wall
    inter = (mapped_free & true_free & score).sum()
    union = ((mapped_free | true_free) & score).sum()
    iou = inter / union
    assert iou >= 0.9, f"explored free space IoU {iou:.3f}"
    deep_wall = ndimage.binary_erosion(wall, iterations=1)
    assert not (mapped_free & deep_wall).any(), "a true wall cell is marked free"


def res_grid(folder: Path) -> dict:
    data = np.load(folder / "map.npz")
    return {"data": data["data"], "resolution": float(data["resolution"]), "origin": tuple(data["origin"])}
