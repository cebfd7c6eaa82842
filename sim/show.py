"""Pictures of a floor plan: a map per floor and rendered camera frames (``reasonnav world show``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from reasonnav.sim.floorplan import FloorPlan, arrow_yaw
from reasonnav.sim.layout import door_outside, free_space, plan_bounds

ROLE_COLOURS = {"doctor": "tab:blue", "nurse": "tab:green", "patient": "tab:orange"}


def _camera(x: float, y: float, z: float, yaw: float, pitch: float = 0.0) -> np.ndarray:
    """Optical camera pose (x right, y down, z forward) looking along ``yaw``/``pitch`` radians."""
    f = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])
    r = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = r, np.cross(f, r), f, (x, y, z)
    return T


def _floor_picture(plan: FloorPlan, level: int, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bounds = plan_bounds(plan)
    mask, origin = free_space(plan, level, resolution=0.05, bounds=bounds)
    floor = plan.floor(level)
    w, h = bounds[2] - bounds[0], bounds[3] - bounds[1]
    scale = min(16.0 / w, 12.0 / h, 0.6)
    fig, ax = plt.subplots(figsize=(max(w * scale, 6.0), max(h * scale, 4.0)), dpi=110)
    ax.imshow(np.where(mask, 1.0, 0.35), cmap="gray", vmin=0, vmax=1, origin="lower",
              extent=(bounds[0], bounds[2], bounds[1], bounds[3]))
    for c in floor.corridors:
        x0, y0, x1, y1 = c.rect
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, c.id, color="0.6", fontsize=6, ha="center", va="center")
    for r in floor.rooms:
        x0, y0, x1, y1 = r.rect
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, r.number, fontsize=7, ha="center", va="center", weight="bold")
        dx, dy, _ = door_outside(r.rect, r.door, plan.wall_thickness)
        ax.plot(dx, dy, "s", color="saddlebrown", ms=4)
    for s in floor.signs:
        ax.plot(*s.pos, "s", color="red", ms=6)
        for row in s.rows:
            a = math.radians(arrow_yaw(s.facing, row.arrow))
            ax.annotate("", xy=(s.pos[0] + 1.2 * math.cos(a), s.pos[1] + 1.2 * math.sin(a)), xytext=s.pos,
                        arrowprops={"arrowstyle": "->", "color": "red", "lw": 1})
            ax.text(s.pos[0] + 1.5 * math.cos(a), s.pos[1] + 1.5 * math.sin(a), row.text, color="red", fontsize=5,
                    ha="center", va="center")
    for pst in floor.posters:
        ax.plot(*pst.pos, "D", color="magenta", ms=4)
    for n in floor.npcs:
        ax.plot(*n.pos, "o", color=ROLE_COLOURS.get(n.role, "k"), ms=7)
        ax.text(n.pos[0], n.pos[1] + 0.5, n.name, fontsize=5, ha="center")
    for e in plan.elevators:
        if level in e.floors:
            x0, y0, x1, y1 = e.rect
            ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="purple", lw=1.5))
            ax.text((x0 + x1) / 2, (y0 + y1) / 2, e.id, color="purple", fontsize=6, ha="center", va="center")
    if plan.start.floor == level:
        s = plan.start
        ax.plot(s.x, s.y, "*", color="gold", ms=12, mec="k")
        ax.annotate("", xy=(s.x + math.cos(math.radians(s.yaw)), s.y + math.sin(math.radians(s.yaw))),
                    xytext=(s.x, s.y), arrowprops={"arrowstyle": "->", "color": "k"})
    ax.set_title(f"{plan.name}: floor {level}  (N up; doctors blue, nurses green, patients orange; "
                 f"signs red, posters magenta)", fontsize=8)
    ax.set_xlabel("x (m, East)")
    ax.set_ylabel("y (m, North)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def show_world(plan: FloorPlan, out_dir: Path) -> list[Path]:
    """Draw every floor and render camera frames of the start view, a label plate and a sign.

    Args:
        plan: the floor plan.
        out_dir: folder to write PNGs into (created).

    Returns:
        The paths written: ``floor_<level>.png`` per floor, ``camera_start.png``, and when the plan has
        them ``closeup_label.png`` and ``closeup_sign.png``.
    """
    from PIL import Image

    from reasonnav.sim.world import LABEL_HEIGHT, SimWorld

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_floor_picture(plan, f.level, out_dir / f"floor_{f.level}.png") for f in plan.floors]
    world = SimWorld(plan)
    try:
        hfov = math.radians(69.0)
        s = plan.start
        world.set_active_level(s.floor)
        z0 = world.floor_z(s.floor)
        rgb, _, _ = world.render(_camera(s.x, s.y, z0 + 1.45, math.radians(s.yaw)), 960, 720, hfov)
        paths.append(out_dir / "camera_start.png")
        Image.fromarray(rgb).save(paths[-1])
        for floor in plan.floors:
            room = next((r for r in floor.rooms if r.label_text), None)
            if room is None:
                continue
            world.set_active_level(floor.level)
            plate = next(b for b, el in world.elements.items() if el is room and world.labels[b] == "room label")
            (px, py, pz), _ = world._home[plate]
            _, _, yaw = door_outside(room.rect, room.door, plan.wall_thickness)
            cam = _camera(px + 0.9 * math.cos(yaw), py + 0.9 * math.sin(yaw), world.floor_z(floor.level) + 1.45,
                          yaw + math.pi, math.atan2(LABEL_HEIGHT - 1.45, 0.9))
            rgb, _, _ = world.render(cam, 960, 720, hfov)
            paths.append(out_dir / "closeup_label.png")
            Image.fromarray(rgb).save(paths[-1])
            break
        for floor in plan.floors:
            if not floor.signs:
                continue
            sign = floor.signs[0]
            world.set_active_level(floor.level)
            yaw = math.radians(sign.facing)
            cam = _camera(sign.pos[0] + 1.3 * math.cos(yaw), sign.pos[1] + 1.3 * math.sin(yaw),
                          world.floor_z(floor.level) + 1.45, yaw + math.pi, math.atan2(sign.height - 1.45, 1.3))
            rgb, _, _ = world.render(cam, 960, 720, hfov)
            paths.append(out_dir / "closeup_sign.png")
            Image.fromarray(rgb).save(paths[-1])
            break
    finally:
        world.close()
    return paths
