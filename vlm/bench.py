"""Offline backend benchmark: reading accuracy on simulator-rendered plates, and decision latency.

* Labels: every room label of a floor plan, rendered by the simulator's camera model (pybullet tiny
  renderer, :meth:`reasonnav.sim.world.SimWorld.render`) from 0.5-3 m and 0-45 deg off the plate's
  normal; read by :func:`reasonnav.vlm.ocr.read_label` on a crop around the plate (as a detector box
  would give) and on the full frame.
* Signs: every directional sign, rendered from 0.8-2 m and 0-45 deg; a row counts as right when both
  its arrow direction and its text are right.
* Decisions: median and 95th-percentile latency of :class:`reasonnav.vlm.reasoner.SymbolicReasoner`
  on a random 100-landmark memory bank, with and without an occupancy grid for path distances.

Targets (reasonnav's own): labels exact in >= 98 % of crops up to 2 m and 30 deg; sign rows >= 95 %
at 1.2-1.5 m; decision latency <= 20 ms median.
"""

from __future__ import annotations

import math
import random
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np

from reasonnav.perception.landmarks import CARDINALS, DOOR, FRONTIER, PERSON, SIGN, Landmark, Snapshot
from reasonnav.types import OccupancyGrid, Pose2D

#: The simulated D455 colour camera (reasonnav.sim.robot.SimConfig defaults).
FULL_WIDTH, FULL_HEIGHT, HFOV, CAMERA_Z = 960, 720, math.radians(69.0), 1.45


@dataclass
class PlateView:
    """A plate in a simulated world: its body, what it shows, and its pose.

    Attributes:
        body: pybullet body id of the plate quad.
        kind: ``room label`` or ``directions sign``.
        element: the floor-plan element (Room or Sign).
        position: (x, y, z) centre, metres (world frame).
        facing: direction its face points to, radians CCW from East.
    """

    body: int
    kind: str
    element: Any
    position: tuple[float, float, float]
    facing: float


def plates(world: Any, kind: str) -> list[PlateView]:
    """The plates of one detector label (``room label`` / ``directions sign``) in a SimWorld."""
    import pybullet as p

    out = []
    for body, label in sorted(world.labels.items()):
        if label != kind:
            continue
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
        yaw = p.getEulerFromQuaternion(orn)[2]
        out.append(PlateView(body, kind, world.elements.get(body), tuple(float(v) for v in pos), float(yaw)))
    return out


def camera_facing(
    target: tuple[float, float, float], facing: float, distance: float, angle: float, cam_z: float
) -> np.ndarray:
    """Optical camera pose (x right, y down, z forward) looking at ``target`` from in front of it.

    Args:
        target: plate centre, metres.
        facing: the plate's facing, radians.
        distance: metres from the plate centre, measured in the floor plane.
        angle: radians off the plate's normal (positive: counter-clockwise around the plate).
        cam_z: camera height, metres (world z).

    Returns:
        4x4 world_T_cam.
    """
    eye = np.array(
        [target[0] + distance * math.cos(facing + angle), target[1] + distance * math.sin(facing + angle), cam_z]
    )
    fwd = np.asarray(target, dtype=float) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(fwd, right)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, down, fwd, eye
    return T


def view_is_free(world: Any, plate: PlateView, distance: float, angle: float, clearance: float = 0.25) -> bool:
    """Whether a camera ``distance`` m / ``angle`` rad in front of a plate stands in free space."""
    import pybullet as p

    x = plate.position[0] + distance * math.cos(plate.facing + angle)
    y = plate.position[1] + distance * math.sin(plate.facing + angle)
    if not world.is_free(x, y, world.level_at_z(plate.position[2]), clearance=clearance):
        return False
    # Line of sight: the first thing a ray from the camera to the plate centre hits is the plate.
    fh = float(world.plan.floor_height) or 1e9
    eye = (x, y, math.floor(plate.position[2] / fh) * fh + CAMERA_Z)
    hit = p.rayTest(eye, plate.position, physicsClientId=world.client)[0]
    return hit[0] in (-1, plate.body) or hit[2] > 0.97


def render_plate(
    world: Any,
    plate: PlateView,
    distance: float,
    angle: float,
    width: int = FULL_WIDTH,
    height: int = FULL_HEIGHT,
    crop: bool = True,
    pad: float = 0.5,
) -> np.ndarray:
    """Render a plate from ``distance`` metres, ``angle`` radians off its normal.

    Args:
        world: a :class:`reasonnav.sim.world.SimWorld`.
        plate: which plate.
        distance: metres.
        angle: radians.
        width: image width, pixels.
        height: image height, pixels.
        crop: return the plate's box (from the segmentation image) grown by ``pad`` of its size on
            each side, like a detector crop; False returns the full frame.
        pad: crop margin as a fraction of the box size.

    Returns:
        HxWx3 uint8 RGB.
    """
    fh = float(world.plan.floor_height) or 1e9
    floor_z = math.floor(plate.position[2] / fh) * fh  # plates hang below the next floor
    T = camera_facing(plate.position, plate.facing, distance, angle, floor_z + CAMERA_Z)
    rgb, _, seg = world.render(T, width, height, HFOV)
    if not crop:
        return rgb
    ys, xs = np.nonzero(seg == plate.body)
    if len(xs) == 0:
        return rgb
    x0, x1, y0, y1 = xs.min(), xs.max() + 1, ys.min(), ys.max() + 1
    px, py = int((x1 - x0) * pad) + 4, int((y1 - y0) * pad) + 4
    return rgb[max(0, y0 - py) : min(height, y1 + py), max(0, x0 - px) : min(width, x1 + px)].copy()


def random_bank(n: int, seed: int = 0, extent: float = 40.0) -> tuple[Snapshot, OccupancyGrid]:
    """A random snapshot of ``n`` landmarks (doors with labels, signs, people, frontiers) and a grid.

    The grid is a building-like raster: free corridors every 8 m in both directions inside walls.
    """
    rng = random.Random(seed)
    res = 0.05
    cells = int(extent / res)
    data = np.full((cells, cells), 100, dtype=np.int8)
    for k in range(1, int(extent // 8)):
        c = int(k * 8 / res)
        data[c - 24 : c + 24, 20:-20] = 0
        data[20:-20, c - 24 : c + 24] = 0
    grid = OccupancyGrid(data=data, resolution=res, origin=(0.0, 0.0))
    free_rc = np.argwhere(data == 0)
    lms: list[Landmark] = []
    for i in range(n):
        r, c = free_rc[rng.randrange(len(free_rc))]
        x, y = grid.cell_to_world(int(r), int(c))
        cat = rng.choice([DOOR, DOOR, DOOR, FRONTIER, FRONTIER, SIGN, PERSON])
        lm = Landmark(id=f"{cat}_{i}", category=cat, position=(x, y, 0.0), visited=rng.random() < 0.4)
        if cat == DOOR and lm.visited:
            lm.info["label"] = str(3000 + rng.randrange(60))
        if cat == SIGN and lm.visited:
            lo = 3000 + 10 * rng.randrange(6)
            lm.info["directions"] = {c: [] for c in CARDINALS}
            lm.info["directions"][rng.choice(CARDINALS)] = [f"{lo}-{lo + 9}"]
        if cat == PERSON and lm.visited:
            lm.info["note"] = f"Note: Go {rng.choice(['North', 'South', 'East', 'West'])} about 10 m."
        lms.append(lm)
    lms[0].visited = False
    r, c = free_rc[rng.randrange(len(free_rc))]
    x, y = grid.cell_to_world(int(r), int(c))
    return Snapshot(landmarks=lms, robot=Pose2D(x, y, 0.0), floor=3), grid


def _pct(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q)) if values else float("nan")


def bench_decisions(n_landmarks: int = 100, trials: int = 60, seed: int = 0) -> dict[str, float]:
    """Reasoner latency in milliseconds (median / p95) without and with a grid."""
    from reasonnav.vlm.reasoner import SymbolicReasoner

    out: dict[str, float] = {}
    for use_grid in (False, True):
        lat = []
        for t in range(trials):
            snap, grid = random_bank(n_landmarks, seed=seed + t)
            reasoner = SymbolicReasoner()
            reasoner.set_context(grid=grid if use_grid else None)
            t0 = time.perf_counter()
            decision = reasoner.choose("Room 3027", snap)
            lat.append((time.perf_counter() - t0) * 1000.0)
            assert not snap.landmarks[decision.index].visited
        tag = "grid" if use_grid else "euclid"
        out[f"decision_{tag}_median_ms"] = statistics.median(lat)
        out[f"decision_{tag}_p95_ms"] = _pct(lat, 95)
    return out


def bench_reading(
    world_name: str = "hospital", max_labels: int = 8, max_signs: int = 4, out: TextIO = sys.stdout
) -> dict[str, float]:
    """Label and sign reading accuracy on simulator renders (see the module docstring)."""
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.world import SimWorld
    from reasonnav.vlm import ocr

    plan = load_floorplan(world_name)
    world = SimWorld(plan)
    res: dict[str, float] = {}
    try:
        labels = plates(world, "room label")[:max_labels]
        signs = plates(world, "directions sign")[:max_signs]
        grid_cells: dict[tuple[float, int], list[bool]] = {}
        full_ok: list[bool] = []
        lat: list[float] = []
        misses: list[str] = []
        for k, lab in enumerate(labels):
            truth = lab.element.label_text
            for dist in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
                for deg in (0, 15, 30, 45):
                    sign = 1 if (k + deg) % 2 == 0 else -1  # alternate sides of the normal
                    if not view_is_free(world, lab, dist, sign * math.radians(deg)):
                        sign = -sign
                        if not view_is_free(world, lab, dist, sign * math.radians(deg)):
                            continue  # the camera would stand in a wall (narrow corridor)
                    img = render_plate(world, lab, dist, sign * math.radians(deg))
                    t0 = time.perf_counter()
                    r = ocr.read_label(img)
                    lat.append((time.perf_counter() - t0) * 1000.0)
                    ok = r.value == truth
                    grid_cells.setdefault((dist, deg), []).append(ok)
                    if not ok:
                        misses.append(f"label {truth} at {dist} m {sign * deg} deg read {r.value!r} ({r.reason})")
                    if dist in (1.0, 2.0) and deg in (0, 30):
                        full = render_plate(world, lab, dist, sign * math.radians(deg), crop=False)
                        full_ok.append(ocr.read_label(full).value == truth)
        print(
            f"Label reading on {len(labels)} plates of {world_name!r} (crops; rows: distance m, cols: angle deg)",
            file=out,
        )
        print("  dist " + " ".join(f"{d:>6d}" for d in (0, 15, 30, 45)), file=out)
        for dist in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
            cells = [grid_cells.get((dist, d), []) for d in (0, 15, 30, 45)]
            print(
                f"  {dist:4.1f} " + " ".join(f"{100.0 * sum(c) / len(c):5.0f}%" if c else "     -" for c in cells),
                file=out,
            )
        inside = [ok for (d, a), v in grid_cells.items() if d <= 2.0 and a <= 30 for ok in v]
        allv = [ok for v in grid_cells.values() for ok in v]
        res["label_acc_2m_30deg"] = sum(inside) / max(len(inside), 1)
        res["label_acc_all"] = sum(allv) / max(len(allv), 1)
        res["label_acc_full_frame"] = sum(full_ok) / max(len(full_ok), 1)
        res["label_read_median_ms"] = statistics.median(lat) if lat else float("nan")
        for m in misses[:8]:
            print("  miss: " + m, file=out)
        rows_ok: dict[float, list[bool]] = {}
        sign_lat: list[float] = []
        sign_miss: list[str] = []
        for k, sg in enumerate(signs):
            truth_rows = [(r.arrow, r.text) for r in sg.element.rows]
            for dist in (0.8, 1.2, 1.5, 2.0):
                for deg in (0, 20, 30, 45):
                    side = 1 if (k + deg) % 2 == 0 else -1
                    if not view_is_free(world, sg, dist, side * math.radians(deg)):
                        side = -side
                        if not view_is_free(world, sg, dist, side * math.radians(deg)):
                            continue
                    img = render_plate(world, sg, dist, side * math.radians(deg))
                    t0 = time.perf_counter()
                    r = ocr.read_sign(img)
                    sign_lat.append((time.perf_counter() - t0) * 1000.0)
                    for arrow, text in truth_rows:
                        ok = text in r.rows.get(arrow, [])
                        rows_ok.setdefault(dist, []).append(ok)
                        if not ok:
                            sign_miss.append(
                                f"sign {sg.element.id} {dist} m {side * deg} deg: {arrow} {text!r} -> {r.rows}"
                            )
        print(f"Sign rows (arrow and text right) on {len(signs)} signs, 0-45 deg:", file=out)
        for dist, v in sorted(rows_ok.items()):
            print(f"  {dist:4.1f} m: {100.0 * sum(v) / len(v):5.1f}% of {len(v)} rows", file=out)
        near = [ok for d, v in rows_ok.items() if 1.2 <= d <= 1.5 for ok in v]
        res["sign_row_acc_1.2_1.5m"] = sum(near) / max(len(near), 1)
        res["sign_row_acc_all"] = sum(ok for v in rows_ok.values() for ok in v) / max(
            sum(len(v) for v in rows_ok.values()), 1
        )
        res["sign_read_median_ms"] = statistics.median(sign_lat) if sign_lat else float("nan")
        for m in sign_miss[:8]:
            print("  miss: " + m, file=out)
    finally:
        world.close()
    return res


def run_vlm_bench(out: TextIO = sys.stdout, world_name: str = "hospital") -> dict[str, float]:
    """Run the reading and decision benchmarks and print a summary.

    Args:
        out: where to print.
        world_name: built-in floor plan whose plates are read.

    Returns:
        The figures (accuracies in 0..1, latencies in milliseconds).
    """
    res = bench_reading(world_name, out=out)
    res.update(bench_decisions())
    print(
        "Decision latency on a 100-landmark bank: "
        f"median {res['decision_euclid_median_ms']:.2f} ms (p95 {res['decision_euclid_p95_ms']:.2f}) Euclidean; "
        f"median {res['decision_grid_median_ms']:.2f} ms (p95 {res['decision_grid_p95_ms']:.2f}) with path "
        "distances on a 40 m grid",
        file=out,
    )
    targets = [
        ("labels <= 2 m / 30 deg", res["label_acc_2m_30deg"], 0.98),
        ("sign rows 1.2-1.5 m", res["sign_row_acc_1.2_1.5m"], 0.95),
    ]
    for name, value, goal in targets:
        print(
            f"  {name}: {100 * value:.1f}% (target {100 * goal:.0f}%) {'OK' if value >= goal else 'BELOW TARGET'}",
            file=out,
        )
    ok = res["decision_euclid_median_ms"] <= 20.0
    print(
        f"  decision median: {res['decision_euclid_median_ms']:.2f} ms (target 20 ms) {'OK' if ok else 'SLOW'}",
        file=out,
    )
    return res


if __name__ == "__main__":  # pragma: no cover
    run_vlm_bench()
