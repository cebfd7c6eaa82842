"""HOG person detector: on drawn silhouettes and on rendered simulator people.

With OpenCV 5 (no HOG in the main package) the adapter must fail with DetectorUnavailable.

Rendered views use the ``small`` world (a 12 m x 2.4 m corridor, its NPC at (9.0, 1.2)) with the robot's
camera (1.45 m up, 69 deg field of view, :func:`reasonnav.perception.bench.world_frame`), the NPC dressed as
a nurse, a doctor and a patient, facing the camera, away from it and at 45 deg (four facings), 2, 3 and
4 m away; at 2 m the camera tilts down so the whole person is in the frame (level, it sees only from the
knees up). A view counts as found when a detection overlaps the NPC's segmentation box with IoU >= 0.3.

Measured with the default detector on these views: 320x240 stream 33/36 (nurse 12/12, doctor 9/12,
patient 12/12), 960x720 full-resolution frame 32/36 (nurse 12/12, doctor 8/12, patient 12/12); OpenCV's
plain settings (no resize or padding, hitThreshold 0) 8/36 on the stream. Empty corridor views: no
detections in the 16 frames below. Wider sweep (3 roles x 2-5 m x 5 facings incl. side-on x 3 lateral
offsets x level / centred tilt, 360 views per resolution): recall 0.67 (stream) / 0.68 (full); 0.92 /
0.90 over the 252 views showing the whole person not side-on; side-on 0.07 / 0.24; 2 m with a level
camera (legs cut at the knees) 0.11 / 0.07; doctors (white coat on beige walls) 0.55 against nurses 0.76
and patients 0.69; door frames fire in 3 / 6 of 72 empty corridor views (8 orientations, 2 tilts).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import cv2
import numpy as np
import pytest

from reasonnav.perception.bench import world_frame
from reasonnav.perception.detector import DetectorUnavailable
from reasonnav.perception.hog import HogPersonDetector, nms
from reasonnav.sim.floorplan import FloorPlan, Start, load_floorplan
from reasonnav.sim.robot import SimConfig, SimRobot
from reasonnav.sim.world import SimWorld
from reasonnav.types import CameraFrame

HAS_HOG = hasattr(cv2, "HOGDescriptor") or hasattr(getattr(cv2, "xobjdetect", None), "HOGDescriptor")
needs_hog = pytest.mark.skipif(not HAS_HOG, reason="OpenCV 5 has no HOG in the main package")

NPC_XY = (9.0, 1.2)
CAMERA_Z = 1.45
HFOV = math.radians(69.0)
FACINGS_DEG = (180.0, 135.0, 0.0, 225.0)  # towards the camera, oblique, away, oblique
DISTANCES = (2.0, 3.0, 4.0)


def silhouette(cx: int = 320, top: int = 80) -> np.ndarray:
    img = np.full((480, 640, 3), 200, np.uint8)
    c = (60, 40, 30)
    cv2.circle(img, (cx, top + 22), 20, c, -1)
    cv2.rectangle(img, (cx - 32, top + 45), (cx + 32, top + 170), c, -1)
    cv2.rectangle(img, (cx - 46, top + 50), (cx - 34, top + 160), c, -1)
    cv2.rectangle(img, (cx + 34, top + 50), (cx + 46, top + 160), c, -1)
    cv2.rectangle(img, (cx - 28, top + 170), (cx - 6, top + 300), c, -1)
    cv2.rectangle(img, (cx + 6, top + 170), (cx + 28, top + 300), c, -1)
    return cv2.GaussianBlur(img, (5, 5), 0)


def iou(a: tuple[float, ...], b: tuple[float, ...]) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    return inter / ((a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter)


def seg_box(frame: CameraFrame, body: int) -> tuple[float, float, float, float] | None:
    """Pixel box (u0, v0, u1, v1) of a body in the frame's segmentation, None when not visible."""
    vs, us = np.nonzero(frame.segmentation == body)
    if len(us) == 0:
        return None
    return (float(us.min()), float(vs.min()), float(us.max() + 1), float(vs.max() + 1))


def plan_with_role(role: str) -> FloorPlan:
    """The small world with its one NPC dressed as ``role``."""
    base = load_floorplan("small")
    floor = base.floors[0]
    npc = floor.npcs[0].model_copy(update={"role": role})
    return base.model_copy(update={"floors": [floor.model_copy(update={"npcs": [npc]})]})


def person_views(world: SimWorld, width: int, height: int) -> Iterator[tuple[CameraFrame, tuple[float, ...]]]:
    """Frames of the NPC from DISTANCES x FACINGS_DEG, with its segmentation box."""
    nid = next(iter(world.npc_bodies))
    body = world.npc_bodies[nid]
    for d in DISTANCES:
        tilt = math.atan2(0.6, d) if d < 2.8 else 0.0  # nearer than 2.8 m a level camera cuts the legs
        for facing in FACINGS_DEG:
            world.place_npc(nid, *NPC_XY, math.radians(facing))
            f = world_frame(world, NPC_XY[0] - d, NPC_XY[1], 0.0, z=CAMERA_Z, tilt=tilt, width=width, height=height,
                            hfov=HFOV)
            box = seg_box(f, body)
            assert box is not None, f"NPC not in view at {d} m"
            yield f, box


@pytest.fixture(scope="module")
def worlds() -> Iterator[dict[str, SimWorld]]:
    out = {}
    for role in ("nurse", "doctor", "patient"):
        w = SimWorld(plan_with_role(role))
        w.set_active_level(1)
        out[role] = w
    yield out
    for w in out.values():
        w.close()


def recall(hog: HogPersonDetector, worlds: dict[str, SimWorld], width: int, height: int) -> tuple[int, int]:
    """(found, views) over every role's person views."""
    found = n = 0
    for w in worlds.values():
        for f, box in person_views(w, width, height):
            n += 1
            found += any(iou(d.box, box) >= 0.3 for d in hog.detect(f))
    return found, n


@pytest.mark.skipif(HAS_HOG, reason="this OpenCV has HOG")
def test_unavailable_without_hog() -> None:
    with pytest.raises(DetectorUnavailable, match="HOGDescriptor"):
        HogPersonDetector()


@needs_hog
def test_finds_silhouette_and_not_blank() -> None:
    hog = HogPersonDetector()
    img = silhouette()
    frame = CameraFrame(img, np.full(img.shape[:2], 3.0, np.float32), (400, 400, 320, 240), np.eye(4), 0.0)
    dets = hog.detect(frame)
    assert len(dets) == 1
    d = dets[0]
    assert d.label == "person" and 0.5 < d.confidence <= 1.0
    u, v = d.center
    assert abs(u - 320) < 40 and abs(v - 230) < 60  # the figure spans rows 80-380
    assert hog.detect_image(np.full((480, 640, 3), 200, np.uint8)) == []


@needs_hog
def test_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="work_height"):
        HogPersonDetector(work_height=64)
    with pytest.raises(ValueError, match="pad"):
        HogPersonDetector(pad=-0.1)
    with pytest.raises(ValueError, match="HxWx3"):
        HogPersonDetector().detect_image(np.zeros((10, 10), np.uint8))


@needs_hog
def test_finds_rendered_people_in_the_stream(worlds: dict[str, SimWorld]) -> None:
    found, n = recall(HogPersonDetector(), worlds, 320, 240)
    assert n == 36
    assert found / n >= 0.75, f"HOG found the NPC in {found}/{n} stream views"


@needs_hog
def test_finds_rendered_people_in_full_resolution_frames(worlds: dict[str, SimWorld]) -> None:
    nurse = {"nurse": worlds["nurse"]}  # 960x720 HOG costs ~4x a stream frame: one role
    found, n = recall(HogPersonDetector(), nurse, 960, 720)
    assert n == 12
    assert found / n >= 0.75, f"HOG found the NPC in {found}/{n} full-resolution views"


@needs_hog
def test_the_old_untuned_detector_misses_them(worlds: dict[str, SimWorld]) -> None:
    # OpenCV's plain settings (no resize, no padding, hitThreshold 0) on the 320x240 stream: people at
    # 3-4 m are barely 96-130 px tall and at 2 m cut by the frame edge; the tuning is what finds them.
    # Measured: 1/12 for the doctor (the tuned default: 9/12).
    plain = HogPersonDetector(hit_threshold=0.0, work_height=None, pad=0.0, min_score=-math.inf)
    found, n = recall(plain, {"doctor": worlds["doctor"]}, 320, 240)
    assert found <= n // 3


@needs_hog
def test_empty_corridor_gives_no_people(worlds: dict[str, SimWorld]) -> None:
    w = worlds["nurse"]
    nid = next(iter(w.npc_bodies))
    w.place_npc(nid, *NPC_XY, 0.0, present=False)
    hog = HogPersonDetector()
    try:
        n_dets = n = 0
        for x in (0.5, 4.0, 8.0, 11.5):
            for yaw_deg in (0.0, 90.0, 180.0, 270.0):
                f = world_frame(w, x, 1.2, math.radians(yaw_deg), z=CAMERA_Z, tilt=0.1, width=320, height=240,
                                hfov=HFOV)
                assert not (np.isin(f.segmentation, list(w.npc_bodies.values()))).any()
                n += 1
                n_dets += len(hog.detect(f))
        assert n_dets <= 1, f"{n_dets} people detected in {n} empty corridor views"
    finally:
        w.place_npc(nid, *NPC_XY, math.pi, present=True)


def test_nms_keeps_best_of_overlapping() -> None:
    boxes = np.array([[0, 0, 10, 20], [1, 1, 11, 21], [50, 50, 60, 70]], float)
    assert nms(boxes, np.array([0.5, 0.9, 0.3])) == [1, 2]


@needs_hog
def test_robot_camera_frames() -> None:
    # The robot's own camera (stream and on-demand full resolution) 3.4 m from the small world's nurse.
    plan = load_floorplan("small")
    robot = SimRobot(plan, SimConfig(), start=Start(floor=1, x=5.5, y=1.2, yaw=0.0))
    try:
        body = robot.world.npc_bodies["N1"]
        hog = HogPersonDetector()
        for full in (False, True):
            f = robot.camera_frame(full_resolution=full)
            assert f is not None
            box = seg_box(f, body)
            assert box is not None
            dets = hog.detect(f)
            assert len(dets) == 1 and iou(dets[0].box, box) >= 0.3, (full, [d.box for d in dets], box)
    finally:
        robot.close()
