"""SimDetector: synthetic segmentation images, then a real pybullet world (the 'small' floor plan)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.perception.bench import world_frame
from reasonnav.perception.detector import Detection, DetectionError
from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig, merge_contained
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.world import SimWorld
from reasonnav.types import CameraFrame


def synthetic(depth: float = 3.0) -> CameraFrame:
    seg = np.full((120, 160), -1, np.int32)
    seg[20:100, 30:70] = 5  # a door
    seg[40:50, 90:110] = 6  # a plate
    seg[0:30, 140:160] = 7  # touches the border
    seg[60:62, 100:102] = 8  # 4 px: too small
    rgb = np.zeros((120, 160, 3), np.uint8)
    d = np.full((120, 160), depth, np.float32)
    return CameraFrame(rgb, d, (100.0, 100.0, 80.0, 60.0), np.eye(4), 0.0, seg)


def test_boxes_from_segmentation_ideal() -> None:
    det = SimDetector({5: "door", 6: "room label", 7: "person", 8: "door"}, SimDetectorConfig.ideal())
    out = {d.source_id: d for d in det.detect(synthetic())}
    assert set(out) == {5, 6, 7}
    assert out[5].box == (30.0, 20.0, 70.0, 100.0) and out[5].label == "door"
    assert out[6].box == (90.0, 40.0, 110.0, 50.0)
    assert all(d.confidence >= 0.8 for d in out.values())
    assert out[5].mask is not None and out[5].mask.sum() == 40 * 80


def test_confidence_falls_with_distance_and_border() -> None:
    cfg = SimDetectorConfig.default()
    cfg.confidence_noise = cfg.drop_rate = cfg.clutter_rate = cfg.box_jitter_px = 0.0
    det = SimDetector({5: "door", 7: "door"}, cfg)
    near = {d.source_id: d.confidence for d in det.detect(synthetic(2.0))}
    far = {d.source_id: d.confidence for d in det.detect(synthetic(7.0))}
    assert near[5] == pytest.approx(0.6, rel=0.05) and far[5] < 0.5 * near[5]
    assert near[7] < near[5]  # border-touching and smaller


def test_missing_segmentation_is_a_clear_error() -> None:
    f = synthetic()
    f.segmentation = None
    with pytest.raises(DetectionError, match="segmentation"):
        SimDetector({5: "door"}).detect(f)
    with pytest.raises(ValueError, match="unknown world labels"):
        SimDetector({5: "window"})


def test_error_model_is_seeded_and_drops() -> None:
    cfg = SimDetectorConfig(drop_rate=0.5, clutter_rate=1.0)
    a = [len(SimDetector({5: "door"}, cfg, seed=3).detect(synthetic())) for _ in range(1)]
    b = [len(SimDetector({5: "door"}, cfg, seed=3).detect(synthetic())) for _ in range(1)]
    assert a == b
    det = SimDetector({5: "door"}, SimDetectorConfig(drop_rate=0.5, clutter_rate=0.0), seed=1)
    hits = sum(any(d.source_id == 5 for d in det.detect(synthetic())) for _ in range(200))
    assert 70 < hits < 130


def test_merge_contained() -> None:
    from reasonnav.perception.detector import Detection

    big = Detection("elevator", (0, 0, 100, 100), 0.5, 1)
    part = Detection("elevator", (10, 10, 40, 90), 0.7, 2)
    other = Detection("person", (10, 10, 40, 90), 0.7, 3)
    out = merge_contained([part, big, other])
    assert len(out) == 2
    el = next(d for d in out if d.label == "elevator")
    assert el.source_id == 1 and el.confidence == 0.7


@pytest.fixture(scope="module")
def world():
    w = SimWorld(load_floorplan("small"))
    yield w
    w.close()


def _by_label(world: SimWorld, label: str) -> list[int]:
    return [b for b, lab in world.labels.items() if lab == label]


def test_pybullet_door_and_label_only_what_is_seen(world: SimWorld) -> None:
    # In the corridor in front of room 101's door (x = 3.0, wall face y = 2.4), looking North.
    det = SimDetector(world.labels, SimDetectorConfig.ideal())
    dets = det.detect(world_frame(world, 3.0, 0.6, math.pi / 2))
    labels = sorted(d.label for d in dets)
    assert labels == ["door", "room label"]
    door = next(d for d in dets if d.label == "door")
    assert getattr(world.elements[door.source_id], "number", None) == "101"
    # Looking South from the same spot: room 102's door and label, not 101's.
    dets = det.detect(world_frame(world, 3.0, 1.8, -math.pi / 2))
    numbers = {getattr(world.elements[d.source_id], "number", None) for d in dets if d.source_id is not None}
    assert numbers == {"102"}


def test_pybullet_person_occludes_door(world: SimWorld) -> None:
    # The nurse stands at (9, 1.2); seen from the West along the corridor she is detected.
    det = SimDetector(world.labels, SimDetectorConfig.ideal())
    dets = det.detect(world_frame(world, 5.5, 1.2, 0.0))
    assert "person" in {d.label for d in dets}


def test_pybullet_poster_false_positive_rate(world: SimWorld) -> None:
    # Poster P1 at (5.75, 0.15) faces North; view it from 2 m away.
    poster = _by_label(world, "poster")[0]
    frame = world_frame(world, 5.75, 2.1, -math.pi / 2, z=1.4)
    cfg = SimDetectorConfig.default()
    cfg.clutter_rate = 0.0
    det = SimDetector(world.labels, cfg, seed=7)
    n = 100
    fp_sign = fp_label = 0
    for _ in range(n):
        for d in det.detect(frame):
            if d.source_id == poster:
                fp_sign += d.label == "directions sign"
                fp_label += d.label == "room label"
    rate = (fp_sign + fp_label) / n
    assert 0.15 < rate < 0.45  # configured 0.3: neither always nor never
    assert fp_sign > fp_label > 0
    ideal = SimDetector(world.labels, SimDetectorConfig.ideal())
    assert not any(d.source_id == poster for _ in range(20) for d in ideal.detect(frame))


def _reference_detect(det: SimDetector, frame: CameraFrame) -> list:
    """The whole-frame detector as it was before vectorising: np.unique, one full mask per body."""
    from reasonnav.perception.sim_detector import POSTER, decode_segmentation

    cfg = det.config
    ids = decode_segmentation(frame.segmentation)
    out = []
    for body in [int(b) for b in np.unique(ids) if int(b) in det.world_labels]:
        mask = ids == body
        if int(mask.sum()) < cfg.min_pixels:
            continue
        if det.world_labels[body] == POSTER:
            if det.rng.random() >= cfg.poster_false_positive_rate:
                continue
            label = "directions sign" if det.rng.random() < cfg.poster_as_sign_fraction else "room label"
            factor = cfg.poster_confidence_factor
        else:
            if cfg.drop_rate > 0 and det.rng.random() < cfg.drop_rate:
                continue
            label, factor = det.world_labels[body], 1.0
        f_d, f_o, f_v, ok = det.visibility(frame, mask, label)
        if not ok:
            continue
        conf = cfg.peak_confidence.get(label, 0.5) * factor * f_d * f_o * f_v
        if cfg.confidence_noise > 0:
            conf *= max(0.0, 1.0 + det.rng.normal(0.0, cfg.confidence_noise))
        conf = float(np.clip(conf, 0.0, 1.0))
        if conf <= 0.0:
            continue
        rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
        box = (slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1))
        out.append((label, det._box(box, mask.shape), conf, body, mask))
    return out


def test_vectorised_detector_matches_whole_frame_reference(world: SimWorld) -> None:
    # The same seeded error model on real rendered frames: identical labels, boxes, scores and masks.
    cfg = SimDetectorConfig.default()
    cfg.clutter_rate = 0.0  # clutter is drawn after detection in both; leave it out of the comparison
    fast, ref = SimDetector(world.labels, cfg, seed=11), SimDetector(world.labels, cfg, seed=11)
    views = [(3.0, 0.6, math.pi / 2), (3.0, 1.8, -math.pi / 2), (5.5, 1.2, 0.0), (5.75, 2.1, -math.pi / 2),
             (1.0, 1.2, 0.0), (10.0, 1.2, math.pi)]
    seen = 0
    for _ in range(5):
        for x, y, yaw in views:
            frame = world_frame(world, x, y, yaw)
            got = fast.detect(frame)
            want = _reference_detect(ref, frame)
            want = merge_contained([Detection(label=a, box=b, confidence=c, source_id=s, mask=m)
                                    for a, b, c, s, m in want])
            assert [(d.label, d.box, d.confidence, d.source_id) for d in got] == \
                [(d.label, d.box, d.confidence, d.source_id) for d in want]
            assert all(np.array_equal(a.mask, b.mask) for a, b in zip(got, want, strict=True))
            seen += len(got)
    assert seen > 20


def test_pixel_thresholds_scale_with_resolution(world: SimWorld) -> None:
    # A half-size stream sees a quarter of the pixels: thresholds given at 320x240 scale with it, so
    # the room label found at 320x240 is still found at 160x120, although its pixel count there is
    # below the (unscaled) threshold.
    big_frame = world_frame(world, 3.0, 0.6, math.pi / 2)
    small_frame = world_frame(world, 3.0, 0.6, math.pi / 2, width=160, height=120)
    plate = next(b for b, lab in world.labels.items() if lab == "room label" and (big_frame.segmentation == b).any())
    px_big = int((big_frame.segmentation == plate).sum())
    px_small = int((small_frame.segmentation == plate).sum())
    cfg = SimDetectorConfig.ideal()
    cfg.min_pixels = int(0.9 * px_big)
    assert px_small < cfg.min_pixels  # unscaled, the plate would be too small at 160x120
    det = SimDetector(world.labels, cfg)
    assert plate in {d.source_id for d in det.detect(big_frame)}
    assert plate in {d.source_id for d in det.detect(small_frame)}
