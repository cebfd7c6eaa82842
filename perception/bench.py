"""Perception benchmark: detection precision/recall and landmark position error in the hospital.

A scripted drive through the hospital floor plan: the robot is placed at points along every
corridor, turns to several headings and pans its camera; each frame runs through the
:class:`~reasonnav.perception.stream.PerceptionStream` with a :class:`SimDetector`. Ground truth
comes from the world's registries (evaluation only): a labelled body is *in view* when at least
``min_pixels`` of it are visible within ``max_range`` metres. We report, per label, recall over
in-view objects and precision over reported detections, with the default error model and the
ideal one, and the median distance from each confirmed landmark to its true element.
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from reasonnav.perception.detector import LABELS
from reasonnav.perception.landmarks import MemoryBank
from reasonnav.perception.sim_detector import POSTER, SimDetector, SimDetectorConfig, decode_segmentation
from reasonnav.perception.stream import PerceptionStream
from reasonnav.types import CameraFrame


def level_camera_pose(x: float, y: float, z: float, yaw: float, tilt: float = 0.0) -> np.ndarray:
    """world_T_cam (optical frame) of a camera at (x, y, z) looking along map yaw, tilted down by ``tilt`` rad."""
    fwd = np.array([math.cos(yaw) * math.cos(tilt), math.sin(yaw) * math.cos(tilt), -math.sin(tilt)])
    right = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    down = np.cross(fwd, right)
    t = np.eye(4)
    t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = right, down, fwd, (x, y, z)
    return t


def world_frame(
    world: Any,
    x: float,
    y: float,
    yaw: float,
    z: float = 1.3,
    tilt: float = 0.0,
    width: int = 320,
    height: int = 240,
    hfov: float = math.radians(70.0),
    stamp: float = 0.0,
    floor: int = 0,
    floor_z: float = 0.0,
) -> CameraFrame:
    """Render a frame from a :class:`reasonnav.sim.world.SimWorld` at a given camera pose (a teleport).

    The intrinsics follow :class:`reasonnav.sim.robot.SimRobot` (principal point at the centre of
    the middle pixel) and the frame's pose has z above the floor, as the robot's frames do.

    Args:
        world: the SimWorld (anything with ``render(world_T_cam, width, height, hfov)``).
        x: camera x, metres (map frame).
        y: camera y, metres.
        yaw: viewing direction, radians CCW from East.
        z: camera height above the floor, metres.
        tilt: downward tilt, radians.
        width: pixels.
        height: pixels.
        hfov: horizontal field of view, radians.
        stamp: frame time, seconds.
        floor: floor level recorded in the frame.
        floor_z: height of that floor's walking surface in the world, metres.
    """
    pose = level_camera_pose(x, y, z, yaw, tilt)
    render_pose = pose.copy()
    render_pose[2, 3] += floor_z
    rgb, depth, seg = world.render(render_pose, width, height, hfov)
    f = width / 2.0 / math.tan(hfov / 2.0)
    return CameraFrame(rgb=rgb, depth=depth, intrinsics=(f, f, (width - 1) / 2.0, (height - 1) / 2.0),
                       world_T_cam=pose, stamp=stamp, segmentation=seg, floor=floor)


def element_position(element: Any, world: Any, level: int) -> tuple[float, float] | None:
    """True (x, y) of the floor-plan element a body shows (evaluation only)."""
    from reasonnav.sim.layout import door_outside

    if isinstance(element, str):  # NPC id
        pose = world.npc_pose(element)
        return None if pose is None else (pose[1], pose[2])
    if hasattr(element, "number") and hasattr(element, "door"):  # Room: its doorway on the corridor side
        x, y, _ = door_outside(element.rect, element.door, world.plan.wall_thickness)
        return (x, y)
    if hasattr(element, "pos"):  # Sign, Poster
        return (float(element.pos[0]), float(element.pos[1]))
    if hasattr(element, "door") and hasattr(element, "floors"):  # Elevator
        x, y, _ = door_outside(element.rect, element.door, world.plan.wall_thickness)
        return (x, y)
    return None


@dataclass
class DetectionCounts:
    """Per-label detection counts over a drive (before the filters).

    Attributes:
        in_view: true objects in view (enough visible pixels within range), per label.
        found: of those, detected with the right label in that frame.
        reported: detections reported, per label.
        correct: reported detections whose body truly has that label.
    """

    in_view: Counter[str] = field(default_factory=Counter)
    found: Counter[str] = field(default_factory=Counter)
    reported: Counter[str] = field(default_factory=Counter)
    correct: Counter[str] = field(default_factory=Counter)
    frames: int = 0
    seen_bodies: dict[str, set[int]] = field(default_factory=dict)
    render_cpu: float = 0.0
    perception_cpu: float = 0.0

    def recall(self, label: str) -> float:
        """Share of in-view objects detected (NaN when none in view)."""
        n = self.in_view[label]
        return self.found[label] / n if n else float("nan")

    def precision(self, label: str) -> float:
        """Share of reported detections that are true objects of that label (NaN when none)."""
        n = self.reported[label]
        return self.correct[label] / n if n else float("nan")

    def add_frame(self, truth: set[int], labels: dict[int, str], detections: list[Any]) -> None:
        """Count one frame: ``truth`` body ids in view, the detector's output."""
        hit = {(d.source_id, d.label) for d in detections if d.source_id is not None}
        for b in truth:
            counts_label = labels[b]
            self.in_view[counts_label] += 1
            self.seen_bodies.setdefault(counts_label, set()).add(b)
            if (b, counts_label) in hit:
                self.found[counts_label] += 1
        for d in detections:
            self.reported[d.label] += 1
            if d.source_id is not None and labels.get(d.source_id) == d.label:
                self.correct[d.label] += 1
        self.frames += 1


def ground_truth_in_view(frame: CameraFrame, labels: dict[int, str], min_pixels: float, max_range: float) -> set[int]:
    """Body ids of true objects with >= ``min_pixels`` visible pixels within ``max_range`` metres."""
    ids = decode_segmentation(frame.segmentation)
    out = set()
    for body in np.unique(ids):
        b = int(body)
        if labels.get(b) in (None, POSTER):
            continue
        m = ids == b
        if m.sum() < min_pixels:
            continue
        d = frame.depth[m]
        d = d[np.isfinite(d)]
        if len(d) and float(np.median(d)) <= max_range:
            out.add(b)
    return out


def drive_poses(plan: Any, level: int, step: float = 2.0) -> list[tuple[float, float]]:
    """Camera positions along every corridor's centre line, ``step`` metres apart."""
    pts = []
    for c in plan.floor(level).corridors:
        x0, y0, x1, y1 = c.rect
        if x1 - x0 >= y1 - y0:
            yc = (y0 + y1) / 2
            pts += [(x, yc) for x in np.arange(x0 + 0.6, x1 - 0.5, step)]
        else:
            xc = (x0 + x1) / 2
            pts += [(xc, y) for y in np.arange(y0 + 0.6, y1 - 0.5, step)]
    return [(float(x), float(y)) for x, y in pts]


@dataclass
class LandmarkScore:
    """How the memory bank compares with the world after a drive.

    Attributes:
        errors: category -> distances (metres) from each true landmark to its element.
        duplicates: landmarks beyond the first for one true element.
        false: landmarks whose detections came mostly from posters or clutter, per category.
        normal_errors: door/elevator normal vs the true outward direction, radians (absolute).
    """

    errors: dict[str, list[float]] = field(default_factory=dict)
    confirmed_bodies: set[int] = field(default_factory=set)
    duplicates: int = 0
    false: Counter[str] = field(default_factory=Counter)
    normal_errors: list[float] = field(default_factory=list)

    def median_error(self, categories: tuple[str, ...] = ("door", "sign", "person", "elevator")) -> float:
        """Median position error over the decision categories, metres (NaN when none)."""
        errs = [e for c in categories for e in self.errors.get(c, [])]
        return float(np.median(errs)) if errs else float("nan")


def score_landmarks(bank: MemoryBank, stream: PerceptionStream, world: Any, level: int) -> LandmarkScore:
    """Compare confirmed landmarks with the world's elements (evaluation only)."""
    from reasonnav.sim.layout import door_outside

    score = LandmarkScore()
    seen: set[tuple[str, int]] = set()
    for lm in bank.objects():
        tr = stream.tracker.track_for(lm.id)
        if tr is None or not tr.source_ids:
            score.false[lm.category] += 1
            continue
        body = max(tr.source_ids, key=lambda b: tr.source_ids[b])
        if sum(tr.source_ids.values()) < tr.hits / 2 or world.labels.get(body) == POSTER:
            score.false[lm.category] += 1
            continue
        element = world.elements.get(body)
        score.confirmed_bodies.update(b for b in tr.source_ids if world.elements.get(b) is element)
        key = (lm.category, id(element))
        if key in seen:
            score.duplicates += 1
        seen.add(key)
        if lm.category in ("room_label", "button_panel"):
            continue  # their element is the room / elevator: no plate pose to compare with
        truth_xy = element_position(element, world, level)
        if truth_xy is None:
            continue
        score.errors.setdefault(lm.category, []).append(
            math.hypot(lm.position[0] - truth_xy[0], lm.position[1] - truth_xy[1]))
        if lm.category in ("door", "elevator") and lm.normal is not None:
            _, _, out_yaw = door_outside(element.rect, element.door, world.plan.wall_thickness)
            score.normal_errors.append(abs(math.remainder(lm.normal - out_yaw, 2 * math.pi)))
    return score


def evaluate_preset(
    world: Any,
    config: SimDetectorConfig,
    poses: list[tuple[float, float]],
    level: int,
    headings: int = 8,
    frames_per_view: int = 3,
    min_pixels: int = 100,
    max_range: float = 5.0,
    seed: int = 0,
    camera: tuple[int, int, float, float] = (320, 240, math.radians(69.0), 1.45),
    depth_noise: bool = False,
    realism: str = "easy",
) -> tuple[DetectionCounts, LandmarkScore, MemoryBank, PerceptionStream]:
    """Teleport the camera along the corridors with one detector preset.

    Args:
        world: the SimWorld.
        config: detector preset.
        poses: (x, y) camera positions.
        level: floor.
        headings: camera headings per position (evenly spaced).
        frames_per_view: frames per heading (the tracker needs 3 hits).
        min_pixels: visible pixels for an object to count as in view.
        max_range: metres for an object to count as in view.
        seed: detector seed.
        camera: (width, height, hfov radians, height above floor metres), the robot's stream.
        depth_noise: apply the RealSense-like depth error model to every frame (``paper`` realism).
        realism: the preset whose tracker settings apply (:func:`reasonnav.realism.tune_tracker`
            at the 5 Hz the frames are stamped at).

    Returns:
        (detection counts, landmark score, the bank, the stream).
    """
    from reasonnav.sim.depth_noise import noisy_depth

    depth_rng = np.random.default_rng([seed, 13])
    width, height, hfov, cam_z = camera
    det = SimDetector(world.labels, config, seed=seed)
    bank = MemoryBank()
    stream = PerceptionStream(det, bank)
    from reasonnav.realism import tune_tracker

    tune_tracker(stream.tracker.config, realism, 5.0)
    counts = DetectionCounts()
    stamp = 0.0
    fz = world.floor_z(level)
    # "In view" is judged at the 320x240 reference scale: the same objects count at any resolution.
    truth_pixels = min_pixels * width * height / (320.0 * 240.0)
    for x, y in poses:
        for k in range(headings):
            yaw = 2 * math.pi * k / headings
            for _ in range(frames_per_view):
                t0 = time.process_time()
                frame = world_frame(world, x, y, yaw, z=cam_z, width=width, height=height, hfov=hfov, stamp=stamp,
                                    floor=level, floor_z=fz)
                t1 = time.process_time()
                stamp += 0.2
                # Ground truth from the exact depth; the detector sees the noisy one.
                truth = ground_truth_in_view(frame, world.labels, truth_pixels, max_range)
                if depth_noise:
                    frame.depth = noisy_depth(frame.depth, depth_rng)
                t2 = time.process_time()
                stream.process(frame)
                counts.perception_cpu += time.process_time() - t2
                counts.render_cpu += t1 - t0
                counts.add_frame(truth, world.labels, stream.last_detections)
    return counts, score_landmarks(bank, stream, world, level), bank, stream


def robot_drive(plan: Any, config: SimDetectorConfig, seconds: float = 30.0, seed: int = 0, min_pixels: int = 100,
                max_range: float = 5.0) -> tuple[DetectionCounts, LandmarkScore, MemoryBank]:
    """Drive a :class:`SimRobot` forward from the plan's start while panning the camera.

    The robot holds 0.5 m/s ahead (collision checked: it stops at a wall) and sweeps its head
    between -60 and +60 degrees; every stream frame goes through the perception stream.

    Returns:
        (detection counts, landmark score, the bank).
    """
    from reasonnav.sim.robot import SimConfig, SimRobot

    robot = SimRobot(plan, SimConfig(), seed=seed)
    try:
        world = robot.world
        det = SimDetector(world.labels, config, seed=seed)
        bank = MemoryBank()
        stream = PerceptionStream(det, bank, floor_fn=robot.floor)
        counts = DetectionCounts()
        robot.drive(0.5, 0.0, 0.0)
        last = None
        t0 = robot.clock()
        while robot.clock() - t0 < seconds:
            phase = (robot.clock() - t0) / 6.0 * 2 * math.pi
            robot.set_pan_tilt(math.radians(60.0) * math.sin(phase), 0.0)
            robot.spin_once(0.1)
            frame = robot.camera_frame()
            if frame is None or frame.stamp == last:
                continue
            last = frame.stamp
            truth = ground_truth_in_view(frame, world.labels, min_pixels, max_range)
            stream.process(frame)
            counts.add_frame(truth, world.labels, stream.last_detections)
        return counts, score_landmarks(bank, stream, world, robot.floor()), bank
    finally:
        robot.close()


def _summary(counts: DetectionCounts, score: LandmarkScore, bank: MemoryBank) -> dict[str, Any]:
    return {
        "recall": {lab: counts.recall(lab) for lab in LABELS},
        "precision": {lab: counts.precision(lab) for lab in LABELS},
        "in_view": dict(counts.in_view),
        "median_position_error": score.median_error(),
        # Objects seen in at least one frame that became a landmark (the tracker's 3 hits).
        "landmark_recall": {lab: len(b & score.confirmed_bodies) / len(b) for lab, b in counts.seen_bodies.items()
                            if b},
        "position_error_by_category": {c: float(np.median(e)) for c, e in score.errors.items()},
        "max_position_error": max((max(e) for e in score.errors.values()), default=float("nan")),
        "median_normal_error_deg": (math.degrees(float(np.median(score.normal_errors)))
                                    if score.normal_errors else float("nan")),
        "duplicates": score.duplicates,
        "false_landmarks": dict(score.false),
        "landmarks": dict(Counter(lm.category for lm in bank.objects())),
    }


def run_perception_bench(out: TextIO = sys.stdout, world_name: str = "hospital", step: float = 3.0,
                         headings: int = 8, drive_seconds: float = 30.0) -> dict[str, Any]:
    """Run the perception benchmark and print a table.

    Args:
        out: where to print.
        world_name: built-in world or floor-plan path.
        step: metres between teleport positions along the corridors.
        headings: camera headings per position.
        drive_seconds: simulated seconds of the SimRobot drive (0 skips it).

    Returns:
        ``{preset: summary}`` for presets ``ideal``, ``default`` (the easy realism) and ``paper`` (the
        paper realism: box-only detections, confusions, noisy depth) with a teleported camera, and
        ``drive_default`` (the SimRobot drive); each summary has ``recall`` / ``precision`` per
        label, ``median_position_error`` (metres), ``duplicates``, ``false_landmarks``...
    """
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.world import SimWorld

    plan = load_floorplan(world_name)
    level = plan.start.floor
    world = SimWorld(plan)
    result: dict[str, Any] = {}
    try:
        poses = drive_poses(plan, level, step)
        presets = (("ideal", SimDetectorConfig.ideal(), False), ("default", SimDetectorConfig.default(), False),
                   ("paper", SimDetectorConfig.paper(), True))
        for name, cfg, noise in presets:
            counts, score, bank, _ = evaluate_preset(world, cfg, poses, level, headings=headings, depth_noise=noise,
                                                     realism="paper" if noise else "easy")
            result[name] = _summary(counts, score, bank)
    finally:
        world.close()
    if drive_seconds > 0:
        counts, score, bank = robot_drive(plan, SimDetectorConfig.default(), seconds=drive_seconds)
        result["drive_default"] = _summary(counts, score, bank)
    print(f"perception bench: {world_name}, {len(poses)} positions x {headings} headings x 3 frames; "
          f"SimRobot drive {drive_seconds:.0f} s", file=out)
    print(f"{'preset':14s} {'label':16s} {'in view':>8s} {'recall':>7s} {'precision':>9s} {'landmark recall':>15s}",
          file=out)
    for name, r in result.items():
        for lab in LABELS:
            if r["in_view"].get(lab, 0) == 0 and math.isnan(r["precision"][lab]):
                continue
            print(f"{name:14s} {lab:16s} {r['in_view'].get(lab, 0):8d} {r['recall'][lab]:7.3f} "
                  f"{r['precision'][lab]:9.3f} {r['landmark_recall'].get(lab, float('nan')):15.3f}", file=out)
        print(f"{name:14s} landmark position error median {r['median_position_error']:.3f} m "
              f"(max {r['max_position_error']:.3f} m, by category "
              f"{ {c: round(v, 3) for c, v in r['position_error_by_category'].items()} }); "
              f"door normal error median {r['median_normal_error_deg']:.1f} deg; duplicates {r['duplicates']}; "
              f"false landmarks {r['false_landmarks']}; landmarks {r['landmarks']}", file=out)
    return result


def run_stream_comparison(streams: list[tuple[int, int]], out: TextIO = sys.stdout, world_name: str = "hospital",
                          step: float = 3.0, headings: int = 8) -> dict[str, dict[str, Any]]:
    """What each detection-stream resolution sees and costs: the default preset at every resolution.

    The same camera poses, seed and ground truth (objects in view at the 320x240 reference scale)
    for each resolution; the detector's pixel thresholds scale with the frame. Render and
    perception CPU are per frame (``time.process_time``: CPU, not wall).

    Args:
        streams: (width, height) per row; the first is the baseline the ratios are taken against.
        out: where to print.
        world_name: built-in world or floor-plan path.
        step: metres between camera positions.
        headings: camera headings per position.

    Returns:
        ``{"WxH": summary}`` with ``render_ms``, ``perception_ms`` and the fields of a preset summary.
    """
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.world import SimWorld

    plan = load_floorplan(world_name)
    level = plan.start.floor
    world = SimWorld(plan)
    result: dict[str, dict[str, Any]] = {}
    try:
        poses = drive_poses(plan, level, step)
        for w, h in streams:
            counts, score, bank, _ = evaluate_preset(world, SimDetectorConfig.default(), poses, level,
                                                     headings=headings, camera=(w, h, math.radians(69.0), 1.45))
            r = _summary(counts, score, bank)
            r["render_ms"] = 1000.0 * counts.render_cpu / max(counts.frames, 1)
            r["perception_ms"] = 1000.0 * counts.perception_cpu / max(counts.frames, 1)
            result[f"{w}x{h}"] = r
    finally:
        world.close()
    base = next(iter(result.values()))
    print(f"stream comparison: {world_name}, {len(poses)} positions x {headings} headings x 3 frames, default "
          "detector preset; CPU per frame, ratio against the first row", file=out)
    labels = ("door", "directions sign", "room label", "person")
    print(f"{'stream':>9s} {'render ms':>10s} {'ratio':>6s} {'percep ms':>10s} "
          + " ".join(f"{'R ' + lab[:9]:>11s}" for lab in labels)
          + f" {'P sign':>7s} {'pos err m':>9s} {'landmarks':>9s}", file=out)
    for name, r in result.items():
        print(f"{name:>9s} {r['render_ms']:10.1f} {r['render_ms'] / max(base['render_ms'], 1e-9):6.2f} "
              f"{r['perception_ms']:10.1f} "
              + " ".join(f"{r['recall'][lab]:11.3f}" for lab in labels)
              + f" {r['precision']['directions sign']:7.3f} {r['median_position_error']:9.3f} "
              f"{sum(r['landmarks'].values()):9d}", file=out)
    return result


def _cpu_s() -> float:
    """User + system CPU seconds of this process, every thread included."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def stream_rate_cost(plan: Any, rate: float, realism: str = "paper", seconds: float = 20.0, seed: int = 0,
                     stream_size: tuple[int, int] | None = None) -> dict[str, float]:
    """CPU per simulated second of a :class:`SimRobot` drive with the detection stream at ``rate`` Hz.

    The robot drives ahead at 0.5 m/s (stopping at a wall) and sweeps its head +-60 deg every 6 s,
    as in :func:`robot_drive`, with the preset's simulator settings (paper: noisy depth, 1280x720
    full frames) and detector; the tracker's window is set by
    :func:`reasonnav.realism.tune_tracker` for this rate. CPU is getrusage of the process.

    Args:
        plan: floor plan.
        rate: detection-stream rate, Hz.
        realism: ``easy`` or ``paper``.
        seconds: simulated seconds.
        seed: simulator and detector seed.
        stream_size: (width, height) of the stream; None keeps the simulator's.

    Returns:
        ``sim_cpu_per_s`` (simulator step: physics, lidar, stream rendering and depth noise),
        ``perception_cpu_per_s`` (detector, filters, tracker), ``total_cpu_per_s``, ``frames``,
        ``perception_ms_per_frame``, ``window_frames`` and ``window_s`` (the tracker's hit window),
        ``landmarks`` (confirmed at the end).
    """
    from reasonnav.realism import detector_config, sim_overrides, tune_tracker
    from reasonnav.sim.robot import SimConfig, SimRobot

    over = dict(sim_overrides(realism), camera_rate=float(rate))
    if stream_size is not None:
        over.update(camera_width=stream_size[0], camera_height=stream_size[1])
    robot = SimRobot(plan, SimConfig(**over), seed=seed)
    try:
        det = SimDetector(robot.world.labels, detector_config(realism), seed=seed)
        bank = MemoryBank()
        stream = PerceptionStream(det, bank, floor_fn=robot.floor)
        tune_tracker(stream.tracker.config, realism, rate)
        robot.drive(0.5, 0.0, 0.0)
        last = None
        sim_cpu = perc_cpu = 0.0
        frames = 0
        t0 = robot.clock()
        while robot.clock() - t0 < seconds:
            phase = (robot.clock() - t0) / 6.0 * 2 * math.pi
            robot.set_pan_tilt(math.radians(60.0) * math.sin(phase), 0.0)
            c0 = _cpu_s()
            robot.spin_once(0.02)
            frame = robot.camera_frame()
            c1 = _cpu_s()
            sim_cpu += c1 - c0
            if frame is None or frame.stamp == last:
                continue
            last = frame.stamp
            stream.process(frame)
            perc_cpu += _cpu_s() - c1
            frames += 1
        elapsed = robot.clock() - t0
        window = stream.tracker.config.window
    finally:
        robot.close()
    return {"rate": float(rate), "frames": float(frames), "sim_cpu_per_s": sim_cpu / elapsed,
            "perception_cpu_per_s": perc_cpu / elapsed, "total_cpu_per_s": (sim_cpu + perc_cpu) / elapsed,
            "perception_ms_per_frame": 1000.0 * perc_cpu / max(frames, 1), "window_frames": float(window),
            "window_s": window / rate, "landmarks": float(len(bank.objects()))}


def run_rate_comparison(rates: list[float], out: TextIO = sys.stdout, world_name: str = "hospital",
                        realism: str = "paper", seconds: float = 20.0) -> list[dict[str, float]]:
    """:func:`stream_rate_cost` at each rate; ratios against the first (a same-run baseline)."""
    from reasonnav.sim.floorplan import load_floorplan

    plan = load_floorplan(world_name)
    rows = [stream_rate_cost(plan, r, realism=realism, seconds=seconds) for r in rates]
    base = rows[0]["total_cpu_per_s"]
    print(f"stream rate cost: {world_name}, --realism {realism}, SimRobot drive {seconds:g} s, CPU (getrusage) per "
          "simulated second; ratio against the first row", file=out)
    print(f"{'rate Hz':>7s} {'frames':>6s} {'sim CPU/s':>9s} {'percep CPU/s':>12s} {'total CPU/s':>11s} "
          f"{'ratio':>6s} {'percep ms/frame':>15s} {'window':>12s} {'landmarks':>9s}", file=out)
    for r in rows:
        print(f"{r['rate']:7.1f} {r['frames']:6.0f} {r['sim_cpu_per_s']:9.3f} {r['perception_cpu_per_s']:12.3f} "
              f"{r['total_cpu_per_s']:11.3f} {r['total_cpu_per_s'] / max(base, 1e-9):6.2f} "
              f"{r['perception_ms_per_frame']:15.1f} {r['window_frames']:4.0f} = {r['window_s']:4.2f} s "
              f"{r['landmarks']:9.0f}", file=out)
    return rows


if __name__ == "__main__":
    run_perception_bench()
