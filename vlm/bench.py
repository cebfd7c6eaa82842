"""Offline backend benchmark: reading accuracy on simulator-rendered plates, and decision latency.

* Labels: every room label of a floor plan, rendered by the simulator's camera model (pybullet tiny
  renderer, :meth:`reasonnav.sim.world.SimWorld.render`) in a full-resolution frame (the paper's
  1280x720 unless told otherwise) from 0.5-3 m and 0-45 deg off the plate's normal; read by
  :func:`reasonnav.vlm.ocr.read_label` on a crop around the plate (as a detector box would give)
  and on the full frame.
* Signs: every directional sign, rendered from 0.8-2 m and 0-45 deg; a row counts as right when both
  its arrow direction and its text are right.
* Cost: CPU milliseconds per reading (getrusage of the process, so onnxruntime's threads count),
  median over the views, and the CPU cost of rendering one full-resolution frame.
* Decisions: median and 95th-percentile latency of :class:`reasonnav.vlm.reasoner.SymbolicReasoner`
  on a random 100-landmark memory bank, with and without an occupancy grid for path distances.

Targets (issue 13: reading at a person's distance, in 1280x720 frames): labels exact in >= 98 % of
crops up to 3 m (0-45 deg) and up to 2 m / 30 deg; sign rows >= 95 % at 1.2-2.0 m; decision latency
<= 20 ms median with path distances (the figure episodes use).
These are ``reasonnav bench reading``. ``reasonnav bench vlm`` (:func:`vlm_main`) drives the
OpenAI-compatible backend against a server instead (:class:`FaultServer` for a loopback one with
fault injection).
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

#: The simulated colour camera's full-resolution frame in the paper preset (the paper's 1280x720;
#: ``SimConfig``'s easy default is 960x720 at the same field of view) and its height.
FULL_WIDTH, FULL_HEIGHT, HFOV, CAMERA_Z = 1280, 720, math.radians(69.0), 1.45

#: Distances (m) the bench renders labels and signs from.
LABEL_DISTANCES: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
SIGN_DISTANCES: tuple[float, ...] = (0.8, 1.2, 1.5, 1.75, 2.0)


def _cpu_s() -> float:
    """User + system CPU seconds of this process, every thread included (onnxruntime's pool)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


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
    """Reasoner decision time in CPU milliseconds (median / p95) without and with a grid.

    Timed as an episode's decision runs: ``set_context`` (the robot's map and pose: path
    distances) and ``choose``. CPU time of the calling thread (``time.thread_time``), so the figure
    does not depend on how busy the machine is.
    """
    from reasonnav.vlm.reasoner import SymbolicReasoner

    out: dict[str, float] = {}
    for use_grid in (False, True):
        lat = []
        for t in range(trials):
            snap, grid = random_bank(n_landmarks, seed=seed + t)
            reasoner = SymbolicReasoner()
            t0 = time.thread_time()
            reasoner.set_context(grid=grid if use_grid else None, robot=snap.robot)
            decision = reasoner.choose("Room 3027", snap)
            lat.append((time.thread_time() - t0) * 1000.0)
            assert not snap.landmarks[decision.index].visited
        tag = "grid" if use_grid else "euclid"
        out[f"decision_{tag}_median_ms"] = statistics.median(lat)
        out[f"decision_{tag}_p95_ms"] = _pct(lat, 95)
    return out


def bench_reading(
    world_name: str = "hospital",
    max_labels: int = 8,
    max_signs: int = 4,
    out: TextIO = sys.stdout,
    width: int = FULL_WIDTH,
    height: int = FULL_HEIGHT,
) -> dict[str, float]:
    """Label and sign reading accuracy on simulator renders (see the module docstring).

    Args:
        world_name: built-in floor plan whose plates are read.
        max_labels: label plates read (the first ones by body id).
        max_signs: signs read.
        out: where to print.
        width: full-resolution frame width, pixels.
        height: full-resolution frame height, pixels.

    Returns:
        Accuracies (0..1) per figure, CPU milliseconds per reading and per rendered frame.
    """
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.world import SimWorld
    from reasonnav.vlm import ocr

    plan = load_floorplan(world_name)
    world = SimWorld(plan)
    res: dict[str, float] = {}
    render_cpu: list[float] = []

    def render(plate: PlateView, dist: float, angle: float, crop: bool = True) -> np.ndarray:
        t0 = _cpu_s()
        img = render_plate(world, plate, dist, angle, width=width, height=height, crop=crop)
        render_cpu.append((_cpu_s() - t0) * 1000.0)
        return img

    try:
        labels = plates(world, "room label")[:max_labels]
        signs = plates(world, "directions sign")[:max_signs]
        grid_cells: dict[tuple[float, int], list[bool]] = {}
        full_ok: list[bool] = []
        lat: list[float] = []
        misses: list[str] = []
        for k, lab in enumerate(labels):
            truth = lab.element.label_text
            for dist in LABEL_DISTANCES:
                for deg in (0, 15, 30, 45):
                    sign = 1 if (k + deg) % 2 == 0 else -1  # alternate sides of the normal
                    if not view_is_free(world, lab, dist, sign * math.radians(deg)):
                        sign = -sign
                        if not view_is_free(world, lab, dist, sign * math.radians(deg)):
                            continue  # the camera would stand in a wall (narrow corridor)
                    img = render(lab, dist, sign * math.radians(deg))
                    t0 = _cpu_s()
                    r = ocr.read_label(img)
                    lat.append((_cpu_s() - t0) * 1000.0)
                    ok = r.value == truth
                    grid_cells.setdefault((dist, deg), []).append(ok)
                    if not ok:
                        misses.append(f"label {truth} at {dist} m {sign * deg} deg read {r.value!r} ({r.reason})")
                    if dist in (1.0, 2.0) and deg in (0, 30):
                        full = render(lab, dist, sign * math.radians(deg), crop=False)
                        full_ok.append(ocr.read_label(full).value == truth)
        print(
            f"Label reading on {len(labels)} plates of {world_name!r} in {width}x{height} frames "
            "(crops; rows: distance m, cols: angle deg)",
            file=out,
        )
        print("  dist " + " ".join(f"{d:>6d}" for d in (0, 15, 30, 45)), file=out)
        for dist in LABEL_DISTANCES:
            cells = [grid_cells.get((dist, d), []) for d in (0, 15, 30, 45)]
            print(
                f"  {dist:4.1f} " + " ".join(f"{100.0 * sum(c) / len(c):5.0f}%" if c else "     -" for c in cells),
                file=out,
            )
        inside = [ok for (d, a), v in grid_cells.items() if d <= 2.0 and a <= 30 for ok in v]
        to3 = [ok for (d, _a), v in grid_cells.items() if d <= 3.0 for ok in v]
        allv = [ok for v in grid_cells.values() for ok in v]
        res["label_acc_2m_30deg"] = sum(inside) / max(len(inside), 1)
        res["label_acc_3m"] = sum(to3) / max(len(to3), 1)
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
            for dist in SIGN_DISTANCES:
                for deg in (0, 20, 30, 45):
                    side = 1 if (k + deg) % 2 == 0 else -1
                    if not view_is_free(world, sg, dist, side * math.radians(deg)):
                        side = -side
                        if not view_is_free(world, sg, dist, side * math.radians(deg)):
                            continue
                    img = render(sg, dist, side * math.radians(deg))
                    t0 = _cpu_s()
                    r = ocr.read_sign(img)
                    sign_lat.append((_cpu_s() - t0) * 1000.0)
                    for arrow, text in truth_rows:
                        ok = text in r.rows.get(arrow, [])
                        rows_ok.setdefault(dist, []).append(ok)
                        if not ok:
                            sign_miss.append(
                                f"sign {sg.element.id} {dist} m {side * deg} deg: {arrow} {text!r} -> {r.rows}"
                            )
        print(f"Sign rows (arrow and text right) on {len(signs)} signs, 0-45 deg, {width}x{height} frames:", file=out)
        for dist, v in sorted(rows_ok.items()):
            print(f"  {dist:4.2f} m: {100.0 * sum(v) / len(v):5.1f}% of {len(v)} rows", file=out)
            res[f"sign_row_acc_{dist:g}m"] = sum(v) / len(v)
        near = [ok for d, v in rows_ok.items() if 1.2 <= d <= 2.0 for ok in v]
        res["sign_row_acc_1.2_2m"] = sum(near) / max(len(near), 1)
        res["sign_row_acc_all"] = sum(ok for v in rows_ok.values() for ok in v) / max(
            sum(len(v) for v in rows_ok.values()), 1
        )
        res["sign_read_median_ms"] = statistics.median(sign_lat) if sign_lat else float("nan")
        res["render_median_ms"] = statistics.median(render_cpu) if render_cpu else float("nan")
        for m in sign_miss[:8]:
            print("  miss: " + m, file=out)
        print(
            f"Cost (CPU, median): label reading {res['label_read_median_ms']:.0f} ms, sign reading "
            f"{res['sign_read_median_ms']:.0f} ms, rendering one {width}x{height} frame "
            f"{res['render_median_ms']:.0f} ms",
            file=out,
        )
    finally:
        world.close()
    return res


#: The offline figures' targets: (result key, description, target, higher is better).
READING_TARGETS: tuple[tuple[str, str, float, bool], ...] = (
    ("label_acc_2m_30deg", "labels <= 2 m / 30 deg", 0.98, True),
    ("label_acc_3m", "labels <= 3 m, 0-45 deg", 0.98, True),
    ("sign_row_acc_1.2_2m", "sign rows 1.2-2.0 m, 0-45 deg", 0.95, True),
    ("decision_grid_median_ms", "decision median, path distances (what episodes use)", 20.0, False),
)

#: Decision-map legibility targets: share of drawn index numbers the OCR reads back.
MAP_TARGETS: tuple[tuple[str, str, float, bool], ...] = (
    ("map_indices_read_40", "map indices read back, 40 landmarks", 0.95, True),
    ("map_indices_read_100", "map indices read back, 100 landmarks", 0.90, True),
)


def bench_map_legibility(counts: tuple[int, ...] = (20, 40, 100), seeds: int = 3, size: int = 768,
                         out: TextIO = sys.stdout) -> dict[str, float]:
    """Share of drawn index numbers the project's OCR recovers from decision maps of random banks.

    Each map is :func:`random_bank` (``n`` landmarks on a 40 m building-like grid) drawn by
    :func:`reasonnav.perception.map_image.decision_map_labels` at ``size`` pixels and read by
    :func:`reasonnav.perception.map_image.index_legibility`.
    """
    from reasonnav.perception.map_image import decision_map_labels, index_legibility

    res: dict[str, float] = {}
    print(f"Decision-map index labels read back by the OCR ({size} px, {seeds} random banks each):", file=out)
    for n in counts:
        ok = total = leaders = 0
        for seed in range(seeds):
            snap, grid = random_bank(n, seed=seed)
            img, labels = decision_map_labels(grid, snap, size=size)
            a, b = index_legibility(img, labels)
            ok, total, leaders = ok + a, total + b, leaders + sum(lab.leader for lab in labels)
        res[f"map_indices_read_{n}"] = ok / max(total, 1)
        print(f"  {n:4d} landmarks: {ok}/{total} = {100.0 * ok / max(total, 1):.1f}% ({leaders} with leader lines)",
              file=out)
    return res


def check_targets(res: dict[str, float], targets: Any, out: TextIO) -> list[str]:
    """Print each figure against its target (``OK`` / ``BELOW TARGET``); the names below target."""
    below = []
    for key, name, goal, higher in targets:
        value = res[key]
        ok = value >= goal if higher else value <= goal
        if higher and goal <= 1.0:
            text = f"{100 * value:.1f}% (target >= {100 * goal:.0f}%)"
        else:
            text = f"{value:.2f} (target {'>=' if higher else '<='} {goal:g})"
        print(f"  {name}: {text} {'OK' if ok else 'BELOW TARGET'}", file=out)
        if not ok:
            below.append(name)
    return below


def run_vlm_bench(
    out: TextIO = sys.stdout, world_name: str = "hospital", width: int = FULL_WIDTH, height: int = FULL_HEIGHT
) -> dict[str, float]:
    """The offline reader's figures (``reasonnav bench reading``): reading accuracy and decision latency.

    Args:
        out: where to print.
        world_name: built-in floor plan whose plates are read.
        width: full-resolution frame width, pixels.
        height: full-resolution frame height, pixels.

    Returns:
        The figures (accuracies in 0..1, latencies in milliseconds), plus ``below_target`` (a count).
    """
    res = bench_reading(world_name, out=out, width=width, height=height)
    res.update(bench_decisions())
    print(
        "Offline decision time (CPU, set_context + choose) on a 100-landmark bank: "
        f"median {res['decision_grid_median_ms']:.2f} ms (p95 {res['decision_grid_p95_ms']:.2f}) with path "
        "distances on a 40 m grid (as in episodes); "
        f"median {res['decision_euclid_median_ms']:.2f} ms (p95 {res['decision_euclid_p95_ms']:.2f}) straight-line",
        file=out,
    )
    res["below_target"] = float(len(check_targets(res, READING_TARGETS, out)))
    return res


def reading_main(argv: list[str]) -> int:
    """``reasonnav bench reading``: the offline reader's figures; exit 1 with ``--strict`` when below target."""
    import argparse

    p = argparse.ArgumentParser(
        prog="reasonnav bench reading",
        description="The embedded offline backend: label and sign reading accuracy on plates rendered by the "
        "simulator over distance and angle, the offline reasoner's decision latency on a 100-landmark bank "
        "with path distances (the figure episodes use), and the share of the decision map's index numbers the "
        "same OCR reads back at 20, 40 and 100 landmarks. Figures below target are printed as BELOW TARGET.",
    )
    p.add_argument("--world", default="hospital", help="built-in world whose plates are read (default: hospital)")
    p.add_argument("--map-only", action="store_true", help="only the decision-map legibility figures")
    p.add_argument("--frame", default=f"{FULL_WIDTH}x{FULL_HEIGHT}", metavar="WxH",
                   help=f"full-resolution frame size the plates are rendered in (default {FULL_WIDTH}x{FULL_HEIGHT}, "
                   "the paper's camera; the easy preset's is 960x720)")
    p.add_argument("--strict", action="store_true", help="exit 1 when a figure is below its target")
    args = p.parse_args(argv)
    try:
        width, height = (int(v) for v in args.frame.lower().split("x"))
        if not (64 <= width <= 4096 and 64 <= height <= 4096):
            raise ValueError
    except ValueError:
        p.error(f"--frame must be WxH with sides 64-4096 pixels, e.g. 1280x720; got {args.frame!r}")
    below = 0.0
    if not args.map_only:
        below += run_vlm_bench(out=sys.stdout, world_name=args.world, width=width, height=height)["below_target"]
    legible = bench_map_legibility(out=sys.stdout)
    below += len(check_targets(legible, MAP_TARGETS, sys.stdout))
    return 1 if args.strict and below else 0


def episode_stop_check(kind: str, out: TextIO = sys.stdout, time_limit: float = 900.0) -> dict[str, Any]:
    """Run one hospital episode against a server that refuses (``401``) or is not there (``dead``).

    Returns:
        ``wall_s`` (host seconds from start to result), ``failure_reason`` and the stats line.
    """
    import socket
    import tempfile
    from pathlib import Path

    from reasonnav.episode import EpisodeConfig, run_episode

    server = None
    if kind == "401":
        server = FaultServer(always=401)
        url = server.url
    else:  # a port nobody listens on
        sock = socket.socket()
        sock.bind(("127.0.0.1", 0))
        url = f"http://127.0.0.1:{sock.getsockname()[1]}/v1"
        sock.close()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_episode(EpisodeConfig(world="hospital", goal="3027", backend="openai", out_dir=Path(tmp),
                                            time_limit=time_limit, progress=False,
                                            backend_config={"base_url": url, "model": "bench-model",
                                                            "api_key": "sk-bench"}))
            wall = time.perf_counter() - t0
    finally:
        if server is not None:
            server.close()
    line = res.backend_stats.get("stopped", "")
    print(f"  {kind} server: episode ended after {wall:.1f} s wall, {res.duration:.1f} s sim: "
          f"{res.failure_reason[:160]}", file=out)
    return {"wall_s": wall, "failure_reason": res.failure_reason, "stopped": line}


def vlm_main(argv: list[str]) -> int:
    """``reasonnav bench vlm``: the OpenAI-compatible backend against a server, with the targets checked."""
    import argparse
    import logging

    p = argparse.ArgumentParser(
        prog="reasonnav bench vlm",
        description="Drive the OpenAI-compatible backend through the five prompts against a chat-completions "
        "server and print per-call latency, retries, re-asks, fallbacks (failed calls the tree would answer "
        "otherwise) and tokens. --fault-server RATE starts a loopback server injecting that share of faults "
        "(429, 500, stalls, malformed answers, broken bodies) and checks the targets: 0 crashes, 0 hangs, every "
        "call answered or reported, the client's tokens equal to the server's own count. --stop-check also runs "
        "a hospital episode against a 401 server and a dead port (target: ended with one line in < 30 s wall). "
        "The offline reader's figures are 'reasonnav bench reading'.",
    )
    p.add_argument("--base-url", help="an OpenAI-compatible server, e.g. http://localhost:8000/v1 (key from "
                   "$OPENAI_API_KEY / $REASONNAV_API_KEY)")
    p.add_argument("--model", default="bench-model", help="model name to ask for (default: bench-model)")
    p.add_argument("--fault-server", type=float, metavar="RATE", help="start a loopback fault-injecting server "
                   "instead of --base-url (e.g. 0.3)")
    p.add_argument("--calls", type=int, default=1000, help="calls to make (default 1000)")
    p.add_argument("--timeout", type=float, default=0.5, help="seconds per HTTP request (default 0.5)")
    p.add_argument("--retries", type=int, default=4, help="retries per request (default 4)")
    p.add_argument("--seed", type=int, default=0, help="fault sequence seed (default 0)")
    p.add_argument("--stop-check", action="store_true", help="also time episodes against a 401 and a dead server")
    p.add_argument("--strict", action="store_true", help="exit 1 when a target is missed")
    args = p.parse_args(argv)
    if (args.base_url is None) == (args.fault_server is None):
        p.error("give exactly one of --base-url URL or --fault-server RATE")
    if args.calls < 1 or args.timeout <= 0 or args.retries < 0:
        p.error("--calls must be >= 1, --timeout > 0 and --retries >= 0")
    if args.fault_server is not None and not 0.0 <= args.fault_server <= 1.0:
        p.error("--fault-server RATE must be between 0 and 1")
    logging.getLogger("reasonnav.vlm.openai_backend").setLevel(logging.ERROR)  # a retry line per fault is noise
    server = FaultServer(args.fault_server, seed=args.seed, stall_s=args.timeout * 2 + 0.2) if args.fault_server \
        is not None else None
    url = server.url if server is not None else args.base_url
    t0 = time.perf_counter()
    try:
        res = bench_backend(url, model=args.model, calls=args.calls, timeout=args.timeout, retries=args.retries,
                            seed=args.seed, out=sys.stdout)
    finally:
        if server is not None:
            server.close()
    below = []
    print(f"bench vlm took {time.perf_counter() - t0:.1f} s wall", file=sys.stdout)
    resolved = res["ok"] + res["failed"] + res["refused"]
    checks: list[tuple[str, bool, str]] = [
        ("0 crashes", res["crash"] == 0, str(res["crash"])),
        ("0 hangs", res["hang"] == 0, str(res["hang"])),
        ("every call answered or reported", resolved == res["calls"], f"{resolved}/{res['calls']}"),
    ]
    if server is not None:
        print(f"  server: {server.requests} requests, faults {server.faults}, "
              f"tokens {server.tokens_in} in / {server.tokens_out} out", file=sys.stdout)
        same = (res["tokens_in"], res["tokens_out"]) == (server.tokens_in, server.tokens_out)
        checks.append(("tokens equal to the server's own count", same,
                       f"client {res['tokens_in']}/{res['tokens_out']}, server {server.tokens_in}/{server.tokens_out}"))
    if args.stop_check:
        for kind in ("401", "dead"):
            r = episode_stop_check(kind, out=sys.stdout)
            one_line = bool(r["stopped"]) and "\n" not in r["stopped"]
            checks.append((f"{kind} server ends the episode with one line in < 30 s wall",
                           r["wall_s"] < 30.0 and one_line, f"{r['wall_s']:.1f} s"))
    for name, ok, value in checks:
        print(f"  {name}: {value} {'OK' if ok else 'BELOW TARGET'}", file=sys.stdout)
        if not ok:
            below.append(name)
    return 1 if args.strict and below else 0


if __name__ == "__main__":  # pragma: no cover
    run_vlm_bench()


# ----------------------------------------------------------------------------------------------
# The OpenAI-compatible backend against a server (bench vlm)
# ----------------------------------------------------------------------------------------------

#: Faults a :class:`FaultServer` can inject, each with equal share of the fault rate.
FAULTS: tuple[str, ...] = ("429", "500", "stall", "malformed", "badjson")


class FaultServer:
    """A loopback chat-completions server answering the five prompts, injecting faults on request.

    It answers like a cooperative model (an unvisited landmark index, ``3027; 0.90``, a sign dict,
    ``2``, a note) and, with probability ``fault_rate`` per request, one of :data:`FAULTS`: HTTP 429
    (``Retry-After: 0``), HTTP 500, a stall (no answer for ``stall_s`` seconds, then the connection
    closes), a malformed answer (200, text in no prompt's format) or a broken body (200, not JSON).
    ``always`` forces one status for every request (e.g. 401 with an OpenAI-style error body).
    ``GET /models`` lists ``bench-model`` (the client's preflight), or gets ``always``.

    It keeps its own count of the tokens it reported in ``usage`` (``tokens_in`` / ``tokens_out``;
    a prompt token is 4 characters of the request body, a completion token 4 characters of the
    answer), so a client's accounting can be checked against the server's.

    Args:
        fault_rate: share of requests that get a fault, 0..1.
        seed: the fault sequence's seed.
        stall_s: seconds a stalled request waits before closing.
        always: an HTTP status returned to every request (None: answer normally).
    """

    def __init__(self, fault_rate: float = 0.0, seed: int = 0, stall_s: float = 1.5, always: int | None = None) -> None:
        import json
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        if not 0.0 <= fault_rate <= 1.0:
            raise ValueError(f"fault_rate must be in [0, 1], got {fault_rate}")
        self.fault_rate, self.stall_s, self.always = float(fault_rate), float(stall_s), always
        self.rng = random.Random(seed)
        self.lock = threading.Lock()
        self.requests = 0
        self.gets = 0  # GET /models (the client's preflight), never faulted
        self.faults: dict[str, int] = {f: 0 for f in FAULTS}
        self.tokens_in = 0
        self.tokens_out = 0
        outer = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args: Any) -> None:
                pass

            def _send(self, status: int, payload: bytes, extra: dict[str, str] | None = None) -> None:
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(payload)))
                for k, v in (extra or {}).items():
                    self.send_header(k, v)
                self.end_headers()
                self.wfile.write(payload)

            def do_GET(self) -> None:  # noqa: N802 - http.server's name
                with outer.lock:
                    outer.gets += 1
                if outer.always is not None:
                    body = {"error": {"message": "Incorrect API key provided: sk-te***." if outer.always == 401
                                      else f"status {outer.always}"}}
                    self._send(outer.always, json.dumps(body).encode())
                elif self.path.rstrip("/").endswith("/models"):
                    self._send(200, b'{"object": "list", "data": [{"id": "bench-model", "object": "model"}]}')
                else:
                    self._send(404, b'{"error": {"message": "not found"}}')

            def do_POST(self) -> None:  # noqa: N802 - http.server's name
                raw = self.rfile.read(int(self.headers.get("Content-Length") or 0))
                with outer.lock:
                    outer.requests += 1
                    fault = outer._pick()
                if outer.always is not None:
                    msg = {401: "Incorrect API key provided: sk-te***.", 404: "The model does not exist"}.get(
                        outer.always, f"status {outer.always}")
                    body = {"error": {"message": msg, "type": "invalid_request_error", "code": None}}
                    self._send(outer.always, json.dumps(body).encode())
                    return
                if fault == "429":
                    self._send(429, b'{"error": {"message": "Rate limit reached"}}', {"Retry-After": "0"})
                    return
                if fault == "500":
                    self._send(500, b'{"error": {"message": "internal error"}}')
                    return
                if fault == "stall":
                    time.sleep(outer.stall_s)
                    self.close_connection = True
                    return
                if fault == "badjson":
                    self._send(200, b'{"choices": [ this is not json')
                    return
                try:
                    req = json.loads(raw)
                    text = "\n".join(
                        p.get("text", "") if isinstance(p, dict) else str(p)
                        for m in req.get("messages", []) if m.get("role") == "user"
                        for p in (m["content"] if isinstance(m["content"], list) else [m["content"]])
                    )
                except (ValueError, KeyError, TypeError, AttributeError):
                    self._send(400, b'{"error": {"message": "bad request body"}}')
                    return
                answer = "I would rather not say." if fault == "malformed" else _cooperative_answer(text)
                t_in, t_out = max(1, len(raw) // 4), max(1, len(answer) // 4)
                data = {"id": "bench", "object": "chat.completion", "model": req.get("model", ""),
                        "choices": [{"index": 0, "message": {"role": "assistant", "content": answer},
                                     "finish_reason": "stop"}],
                        "usage": {"prompt_tokens": t_in, "completion_tokens": t_out, "total_tokens": t_in + t_out}}
                payload = json.dumps(data).encode()
                # Counted before the answer goes out: a client can read it and return before this
                # thread runs again, and its count must already hold these tokens.
                with outer.lock:
                    outer.tokens_in += t_in
                    outer.tokens_out += t_out
                try:
                    self._send(200, payload)
                except OSError:  # the client gave up: these tokens were never delivered
                    with outer.lock:
                        outer.tokens_in -= t_in
                        outer.tokens_out -= t_out

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True, name="fault-server")
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def _pick(self) -> str:
        if self.fault_rate and self.rng.random() < self.fault_rate:
            fault = self.rng.choice(FAULTS)
            self.faults[fault] += 1
            return fault
        return ""

    def close(self) -> None:
        """Stop serving."""
        self.httpd.shutdown()
        self.httpd.server_close()

    def __enter__(self) -> FaultServer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _cooperative_answer(prompt: str) -> str:
    """What a cooperative model answers to one of the five prompts (for :class:`FaultServer`)."""
    import json
    import re

    if "Choose the next landmark" in prompt:
        body = prompt.rsplit("JSON:", 1)[-1].lstrip()
        try:  # the JSON ends the first user message; a re-ask's text may follow it
            entries = json.JSONDecoder().raw_decode(body)[0]
            free = [k for k, v in entries.items() if not str(v.get("name", "")).startswith("Visited")]
        except (ValueError, AttributeError):
            free = re.findall(r"\[(\d+)\]", prompt)[:1] or ["0"]
        return f"The nearest unvisited landmark is a good next step. Chosen landmark: [{free[0] if free else 0}]"
    if "What is the door number" in prompt:
        return "3027; 0.90"
    if "Break down the directions sign" in prompt:
        return "{'left': ['3001-3012'], 'right': ['3013-3024'], 'forward': [], 'backwards': []}"
    if "what do you want to ask" in prompt:
        return "2"
    if "write a short note" in prompt:
        return "Note: Go North about 10 m, then East; the room is on the South side."
    return "I do not know this prompt."


def bench_backend(
    base_url: str,
    model: str = "bench-model",
    calls: int = 1000,
    timeout: float = 0.5,
    retries: int = 4,
    backoff: float = 0.02,
    seed: int = 0,
    out: TextIO = sys.stdout,
) -> dict[str, Any]:
    """Drive :class:`reasonnav.vlm.openai_backend.OpenAIBackend` through ``calls`` calls of the five prompts.

    Every call ends as ``ok`` (answered), ``failed`` (a BackendError with its message: the tree
    would fall back, and the guard would count it) or ``refused`` (the server refused the request:
    the episode would stop; the bench stops too). Anything else is a crash; a call running longer
    than its bound (``(retries + 1) * timeout`` plus backoff plus 5 s) is a hang.

    Returns:
        Counts, per-kind latency percentiles (ms), retries, re-asks, tokens in / out of the client.
    """
    from reasonnav.vlm.base import BackendError
    from reasonnav.vlm.openai_backend import OpenAIBackend
    from reasonnav.vlm.policy import BackendRefused

    rng = random.Random(seed)
    backend = OpenAIBackend(base_url=base_url, model=model, timeout=timeout, max_retries=retries, backoff=backoff,
                            max_backoff=max(backoff, 0.5), free=True)
    snap, _ = random_bank(40, seed=seed)
    image = np.zeros((96, 128, 3), np.uint8)
    image[30:60, 40:90] = 255
    map_image = np.full((256, 256, 3), 200, np.uint8)
    bound = (retries + 1) * timeout + sum(min(backoff * 2**k, 0.5) for k in range(retries)) + 5.0
    kinds = ("choose_landmark", "read_label", "read_sign", "choose_interaction", "write_note")
    per_kind: dict[str, list[float]] = {k: [] for k in kinds}
    outcome = {"ok": 0, "failed": 0, "refused": 0, "crash": 0, "hang": 0}
    errors: list[str] = []
    per_call: list[dict[str, Any]] = []
    for i in range(calls):
        kind = kinds[i % len(kinds)] if i % 2 else "choose_landmark"  # half the calls are decisions
        t0 = time.perf_counter()
        status, rec = "ok", None
        try:
            if kind == "choose_landmark":
                res: Any = backend.choose_landmark("Room 3027", snap, map_image if rng.random() < 0.5 else None)
            elif kind == "read_label":
                res = backend.read_label(image)
            elif kind == "read_sign":
                res = backend.read_sign(image)
            elif kind == "choose_interaction":
                res = backend.choose_interaction("Room 3027", "None")
            else:
                res = backend.write_note("Room 3027", "North", None, "Robot: Do you know where Room 3027 is?\n"
                                         "Person: Go straight ahead, then turn right.")
            rec = res.record
        except BackendRefused as exc:
            status, rec = "refused", getattr(exc, "record", None)
            errors.append(f"refused: {exc}")
        except BackendError as exc:
            status, rec = "failed", getattr(exc, "record", None)
            errors.append(str(exc))
        except Exception as exc:  # noqa: BLE001 - a crash is what this bench counts
            status = "crash"
            errors.append(f"crash: {type(exc).__name__}: {exc}")
        dt = time.perf_counter() - t0
        if dt > bound:
            outcome["hang"] += 1
        outcome[status] += 1
        per_kind[kind].append(dt * 1000.0)
        answers = len(getattr(rec, "response", []) or [])
        per_call.append({"kind": kind, "status": status, "ms": dt * 1000.0, "attempts": getattr(rec, "attempts", 0),
                         "reasks": max(0, answers - 1), "tokens_in": getattr(rec, "tokens_in", None)})
        if status == "refused":
            break
    totals = backend.usage_totals()
    res_out: dict[str, Any] = {"calls": len(per_call), **outcome, "retries": totals["retries"],
                               "reasks": totals["reasks"], "requests": totals["requests"],
                               "tokens_in": totals["tokens_in"], "tokens_out": totals["tokens_out"],
                               "hang_bound_s": bound, "errors": errors}
    print(f"OpenAI-compatible backend against {base_url} (model {model}): {len(per_call)} calls, "
          f"timeout {timeout:g} s, {retries} retries, backoff {backoff:g} s", file=out)
    print("  kind                calls   p50 ms   p95 ms   max ms  attempts  re-asks  fallbacks", file=out)
    for kind in kinds:
        lat = per_kind[kind]
        mine = [c for c in per_call if c["kind"] == kind]
        if lat:
            print(f"  {kind:18s} {len(lat):6d} {_pct(lat, 50):8.1f} {_pct(lat, 95):8.1f} {max(lat):8.1f} "
                  f"{sum(c['attempts'] or 0 for c in mine):9d} {sum(c['reasks'] for c in mine):8d} "
                  f"{sum(c['status'] == 'failed' for c in mine):10d}", file=out)
        res_out[f"{kind}_p50_ms"] = _pct(lat, 50)
        res_out[f"{kind}_p95_ms"] = _pct(lat, 95)
    print(f"  outcomes: {outcome['ok']} answered, {outcome['failed']} failed and reported (the tree falls back), "
          f"{outcome['refused']} refused, {outcome['crash']} crashes, {outcome['hang']} hangs (> {bound:.1f} s)",
          file=out)
    print(f"  {totals['requests']} HTTP requests, {totals['retries']} retries, {totals['reasks']} re-asks, "
          f"tokens {totals['tokens_in']} in / {totals['tokens_out']} out (client's sum of every response's usage)",
          file=out)
    for e in dict.fromkeys(errors[:5]):
        print(f"  reported: {e[:200]}", file=out)
    return res_out
