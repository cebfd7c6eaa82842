"""The ``paper`` realism preset: noisy depth, box-only detections with confusions, the paper's people."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reasonnav.episode import EpisodeConfig, EpisodeConfigError
from reasonnav.perception.bench import world_frame
from reasonnav.perception.sim_detector import POSTER, SimDetector, SimDetectorConfig
from reasonnav.realism import RealismError, check_realism, detector_config, sim_overrides
from reasonnav.sim.depth_noise import DepthNoiseConfig, depth_edges, noisy_depth
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.npc import DONT_KNOW, People
from reasonnav.sim.world import SimWorld
from reasonnav.types import CameraFrame, Pose2D
from reasonnav.vlm.dialogue import compose_note
from tests.test_npc import WHERE, _plan

EAST, NORTH, WEST = 0.0, math.pi / 2, math.pi


# -- presets ----------------------------------------------------------------------------------


def test_presets_and_bad_names() -> None:
    assert check_realism("easy") == "easy" and sim_overrides("easy") == {}
    paper = sim_overrides("paper")
    assert paper["depth_noise"] and (paper["full_width"], paper["full_height"]) == (1280, 720)
    assert detector_config("paper").box_only and not detector_config("easy").box_only
    assert detector_config("paper", "ideal").box_only is False  # --detector ideal stays ideal
    with pytest.raises(RealismError, match="easy, paper"):
        check_realism("hard")
    with pytest.raises(EpisodeConfigError, match="unknown realism"):
        EpisodeConfig(realism="hard")
    assert EpisodeConfig().realism == "easy"


def test_suite_realism_field(tmp_path) -> None:
    from reasonnav.evaluation import SuiteError, episode_fingerprint, load_suite

    f = tmp_path / "s.yaml"
    f.write_text("name: s\nrealism: paper\ntasks:\n  - {id: a, world: hospital, goal: '3027'}\n"
                 "  - {id: b, world: hospital, goal: '3027', realism: easy}\n")
    a, b = load_suite(f).tasks
    assert (a.realism, b.realism) == ("paper", "easy")
    # An easy task's fingerprint is what it was before the field existed; a paper task's differs.
    assert episode_fingerprint(a, "full", "offline", "hospital")["task"] != \
        episode_fingerprint(b, "full", "offline", "hospital")["task"]
    f.write_text("name: s\ntasks:\n  - {id: a, world: hospital, goal: '3027', realism: hard}\n")
    with pytest.raises(SuiteError, match="realism must be one of easy, paper"):
        load_suite(f)


# -- depth ------------------------------------------------------------------------------------


def test_depth_noise_grows_with_z_squared_and_has_edge_holes() -> None:
    depth = np.full((200, 200), 2.0, np.float32)
    depth[:, 100:] = 6.0
    depth[:20] = np.inf
    out = noisy_depth(depth, np.random.default_rng(0), DepthNoiseConfig(hole_rate=0.0))
    near = out[40:, 10:90]
    far = out[40:, 110:190]
    near, far = near[near > 0], far[far > 0]
    ratio = float(np.std(far) / np.std(near))
    assert 7.0 < ratio < 11.0  # (6 / 2)^2 = 9
    assert np.std(near) == pytest.approx(0.005 * 4, rel=0.15)
    assert np.mean(far) == pytest.approx(6.0 * 1.01, abs=0.02)  # the bias
    edge = depth_edges(depth, 0.1)
    assert edge[50, 99] and edge[50, 100] and not edge[50, 50]
    assert (out[edge] == 0).mean() > 0.4 and (out[~edge & np.isfinite(depth)] == 0).mean() == 0.0
    assert np.isinf(out[:19]).all()  # nothing hit stays nothing hit
    assert not out.flags.writeable and depth[50, 50] == 2.0  # a new image, the input untouched


def test_sim_robot_noise_only_in_paper_and_fresh_on_reused_frames() -> None:
    from reasonnav.sim.robot import SimConfig, SimRobot

    plan = load_floorplan("small")
    easy = SimRobot(plan, SimConfig(), seed=0)
    try:
        a, b = easy.camera_frame(full_resolution=False), None
        easy.spin_once(0.25)
        b = easy.camera_frame()
        assert np.array_equal(a.depth, b.depth)  # exact z-buffer, re-used
    finally:
        easy.close()
    robot = SimRobot(plan, SimConfig(**sim_overrides("paper")), seed=0)
    try:
        a = robot.camera_frame()
        robot.spin_once(0.25)
        b = robot.camera_frame()
        assert robot.render_stats["reused"] >= 1  # the same pixels were re-used...
        assert np.array_equal(a.rgb, b.rgb)
        assert not np.array_equal(a.depth, b.depth)  # ...with fresh depth noise
        assert (a.depth == 0).any()
        full = robot.camera_frame(full_resolution=True)
        assert full.rgb.shape[:2] == (720, 1280)
    finally:
        robot.close()


# -- detector ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def world():
    w = SimWorld(load_floorplan("small"))
    yield w
    w.close()


def _ids(world: SimWorld, label: str) -> list[int]:
    return [b for b, lab in world.labels.items() if lab == label]


def test_paper_detections_are_boxes_only(world: SimWorld) -> None:
    cfg = SimDetectorConfig.paper()
    cfg.drop_rate = cfg.clutter_rate = cfg.wall_door_rate = 0.0
    dets = SimDetector(world.labels, cfg, seed=1).detect(world_frame(world, 3.0, 0.6, math.pi / 2))
    assert dets and all(d.mask is None for d in dets)
    easy = SimDetector(world.labels, SimDetectorConfig.default(), seed=1).detect(
        world_frame(world, 3.0, 0.6, math.pi / 2))
    assert any(d.mask is not None for d in easy)


def test_confusions_misses_and_wall_doors(world: SimWorld) -> None:
    frame = world_frame(world, 3.0, 0.6, math.pi / 2)
    base = SimDetectorConfig.ideal()
    seen = {d.source_id: d.label for d in SimDetector(world.labels, base).detect(frame)}
    labels = {b: world.labels[b] for b in seen}
    assert "door" in labels.values() and "room label" in labels.values()
    # A room label always taken for a poster is never reported; a door always reported as a sign is.
    cfg = SimDetectorConfig.ideal()
    cfg.confusion = {"room label": {POSTER: 1.0}, "door": {"directions sign": 1.0}}
    out = SimDetector(world.labels, cfg).detect(frame)
    assert not [d for d in out if d.label == "room label"]
    doors = [b for b, lab in labels.items() if lab == "door"]
    assert {d.source_id: d.label for d in out if d.source_id in doors} == dict.fromkeys(doors, "directions sign")
    # Wall panels reported as doors carry no body id; the easy preset never makes them.
    cfg = SimDetectorConfig.ideal()
    cfg.wall_door_rate = 20.0
    walls = [d for d in SimDetector(world.labels, cfg, seed=2).detect(frame) if d.source_id is None]
    assert walls and all(d.label == "door" for d in walls)
    with pytest.raises(ValueError, match="confusion"):
        SimDetectorConfig(confusion={"door": {"window": 0.5}})


def test_grazing_views_are_missed() -> None:
    # A plate seen at cos 0.2 (between min_view_cos 0.1 and grazing_cos 1.0): mostly missed.
    h, w = 120, 160
    seg = np.full((h, w), -1, np.int32)
    seg[40:80, 40:120] = 5
    us = np.arange(w, dtype=np.float32)
    depth = np.tile(2.0 + 0.05 * (us - 40), (h, 1)).astype(np.float32)  # a surface turned away
    frame = CameraFrame(np.zeros((h, w, 3), np.uint8), depth, (100.0, 100.0, 80.0, 60.0), np.eye(4), 0.0, seg)
    kept = []
    for grazing in (0.0, 1.0):
        cfg = SimDetectorConfig.ideal()
        cfg.min_view_cos, cfg.grazing_cos = 0.05, grazing
        det = SimDetector({5: "room label"}, cfg, seed=0)
        kept.append(sum(len(det.detect(frame)) for _ in range(40)))
    assert kept[0] == 40 and kept[1] < 30


def test_box_only_open_door_seen_from_its_approach_pose_is_kept_on_its_wall(world: SimWorld) -> None:
    # Face on from 1.6 m, the box's central half looks through the doorway into the room; the
    # wall beside the box gives the door's depth and plane (before: sized at the room's depth
    # and dropped as too wide).
    from reasonnav.perception.filters import FilterConfig, filter_detection
    from reasonnav.sim.layout import door_outside

    plan = world.plan
    cfg = SimDetectorConfig.paper()
    cfg.drop_rate = cfg.clutter_rate = cfg.wall_door_rate = cfg.box_jitter_px = 0.0
    cfg.confusion = {}
    kept = 0
    rooms = plan.floor(plan.start.floor).rooms
    for room in rooms:
        x, y, yaw = door_outside(room.rect, room.door, plan.wall_thickness)
        frame = world_frame(world, x + 1.6 * math.cos(yaw), y + 1.6 * math.sin(yaw), yaw + math.pi, z=1.45,
                            floor=plan.start.floor, floor_z=world.floor_z(plan.start.floor))
        for d in SimDetector(world.labels, cfg, seed=0).detect(frame):
            if d.label != "door" or world.elements.get(d.source_id) is not room:
                continue
            obs, why = filter_detection(d, frame, FilterConfig())
            print(room.number, why or "kept", None if obs is None else obs.position, obs and obs.size)
            if obs is not None and math.dist(obs.position[:2], (x, y)) < 0.4 and 0.5 < obs.size[0] < 2.0:
                kept += 1
    assert kept >= 0.75 * len(rooms)


def _door_frame(person_covers: float = 0.0, wall_slope: float = 0.0) -> CameraFrame:
    """A 160x120 frame of a door frame (body 5: jambs and lintel at 2 m, the room 5 m behind its
    opening) in a wall (body 9, unlabelled), optionally with a person (body 7) 1 m from the camera
    in front of it, ``person_covers`` of the box's width wide (centred, from the lintel down, so
    the lintel's ends and the jambs' feet still span the box); ``wall_slope``: metres of depth
    per pixel column of the wall and door (a surface turned away)."""
    h, w = 120, 160
    seg = np.full((h, w), 9, np.int32)
    us = np.arange(w, dtype=np.float32)
    depth = np.tile(2.0 + wall_slope * (us - 80), (h, 1)).astype(np.float32)
    seg[20:110, 50:110] = 5
    seg[30:110, 58:102] = 9  # the opening shows the room behind
    depth[30:110, 58:102] = 5.0
    if person_covers > 0:
        half = int(30 * person_covers)
        seg[24:105, 80 - half:80 + half] = 7
        depth[24:105, 80 - half:80 + half] = 1.0
    return CameraFrame(np.zeros((h, w, 3), np.uint8), depth, (100.0, 100.0, 80.0, 60.0), np.eye(4), 0.0, seg)


def test_occlusion_misses_count_what_stands_in_front_not_the_open_doorway() -> None:
    cfg = SimDetectorConfig.ideal()
    cfg.occlusion_visible = 0.5
    labels = {5: "door", 7: "person"}
    open_door = _door_frame()
    det = SimDetector(labels, cfg, seed=0)
    ids = open_door.segmentation == 5
    assert ids[20:110, 50:110].mean() < 0.5  # a sparse box: the old fill test called this occluded
    assert det.visible_share(open_door, ids[20:110, 50:110], (slice(20, 110), slice(50, 110))) == 1.0
    assert sum(any(d.label == "door" for d in det.detect(open_door)) for _ in range(40)) == 40
    hidden = _door_frame(person_covers=1.0)
    kept = sum(any(d.label == "door" for d in det.detect(hidden)) for _ in range(40))
    assert kept < 12  # hidden behind a person but for the lintel's ends and the jambs' feet: mostly missed


def test_door_angle_comes_from_the_wall_beside_it() -> None:
    det = SimDetector({5: "door"}, SimDetectorConfig.paper(), seed=0)
    box = (slice(20, 110), slice(50, 110))
    frontal = _door_frame()
    turned = _door_frame(wall_slope=0.04)  # about 76 deg off the normal
    c_front = det.wall_view_cos(frontal, frontal.segmentation, box)
    c_turned = det.wall_view_cos(turned, turned.segmentation, box)
    assert c_front is not None and c_front > 0.95
    assert c_turned is not None and c_turned < 0.3


# -- people -----------------------------------------------------------------------------------


def test_paper_people_answer_relative_partial_without_distances() -> None:
    plan = _plan(wrong_rate=0.0)
    people = People(plan, seed=0, style="paper")
    people.paper.wrong_rate = 0.0
    text = people.answer("N1", WHERE.format(goal="Room 105"), Pose2D(2.0, 1.2, WEST), 1, 1.0)
    print(text)
    assert "metre" not in text and "behind you" in text and "door" in text
    note = compose_note("Room 105", "West", text)
    print(note)
    assert note.startswith("Note: Go East")  # the hallway behind a robot facing West runs East
    # Another floor: the elevator and the floor, spoken.
    text = people.answer("N1", WHERE.format(goal="room 201"), Pose2D(2.0, 1.2, EAST), 1, 2.0)
    print(text)
    assert "elevator" in text and "second floor" in text and "metre" not in text
    assert "floor 2" in compose_note("room 201", "East", text)
    # The exact style is unchanged.
    exact = People(plan, seed=0).answer("N1", WHERE.format(goal="Room 105"), Pose2D(2.0, 1.2, EAST), 1, 1.0)
    assert "third door on your left" in exact and "metres" in exact


def test_paper_people_passers_by_wanderers_and_leavers() -> None:
    plan = _plan(wrong_rate=0.0)
    people = People(plan, seed=0, style="paper")
    for p in people._people.values():  # noqa: SLF001 - fix the draws for the test
        p.passer_by = p.spec.id == "P1"
        p.wanders = p.spec.id == "P1"
        p.leaves_mid_conversation = p.spec.id == "N1"
    # A passer-by knows nothing, not even the rooms in its own list.
    text = people.answer("P1", WHERE.format(goal="Room 102"), Pose2D(11.0, 1.2, EAST), 1, 1.0)
    assert text in DONT_KNOW
    # A wanderer walks about (and stands still for a while once spoken to).
    people.update(40.0)
    start = people.state("P1").pos
    people.update(55.0)
    assert math.dist(start, people.state("P1").pos) > 0.3
    # Someone who walks away mid-conversation answers once, then is gone.
    first = people.answer("N1", WHERE.format(goal="Room 105"), Pose2D(2.0, 1.2, EAST), 1, 60.0)
    assert first and people.log[-1].get("walks_away")
    assert people.answer("N1", WHERE.format(goal="Room 111"), Pose2D(2.0, 1.2, EAST), 1, 75.0) == ""
    assert people.log[-1]["reason_silent"] in ("walking away", "gone")


def test_paper_wanderers_keep_to_the_corridor_not_a_doorway() -> None:
    """A wanderer in front of a door walks along the corridor whichever direction is drawn first.

    From x=3 on the main corridor (y 0-2.4) the freest ray north runs through room 101's door into
    the room; before the corridor rule a wanderer could turn round in that doorway every period.
    """
    plan = _plan(wrong_rate=0.0)
    corridors = [c.rect for f in plan.floors if f.level == 1 for c in f.corridors]
    people = People(plan, seed=0, style="paper")
    p = people._people["P1"]  # noqa: SLF001 - place the wanderer for the test
    seen_north = 0
    for k in range(24):
        p.state.pos = p.home = (3.0, 1.0)
        p.wanders, p.wander_to, p.still_until = True, None, 0.0
        p.rng.seed(k)
        tx, ty = people._walk_target(p)  # noqa: SLF001
        assert any(r[0] <= tx <= r[2] and r[1] <= ty <= r[3] for r in corridors), (k, tx, ty)
        assert abs(ty - 1.0) < 1e-6 and abs(tx - 3.0) > 1.0  # along the corridor, not into 101 or 102
        seen_north += ty > 1.0
    assert seen_north == 0
    # Walking about never takes the wanderer out of the corridor.
    p.state.pos = p.home = (3.0, 1.0)
    p.wander_to = None
    for t in range(0, 120, 5):
        people.update(float(t))
        x, y = people.state("P1").pos
        assert any(r[0] <= x <= r[2] and r[1] <= y <= r[3] for r in corridors)


def test_paper_people_wrong_share_is_honoured() -> None:
    plan = _plan(wrong_rate=0.0)
    people = People(plan, seed=5, style="paper")
    people.paper.wrong_rate = 0.5
    for p in people._people.values():  # noqa: SLF001
        p.leaves_mid_conversation = p.passer_by = p.wanders = False
    for i in range(200):
        people.answer("N1", WHERE.format(goal="Room 105"), Pose2D(2.0, 1.2, EAST), 1, float(i))
    wrong = sum(1 for e in people.log if not e["true"])
    assert 70 < wrong < 130


def _door_seen_at(stamps: list[float], rate: float, tune_rate: float) -> bool:
    """Whether a door seen in the frames at ``stamps`` (of a ``rate`` Hz stream) enters the bank."""
    from reasonnav.perception.filters import Observation, approach_pose
    from reasonnav.perception.landmarks import MemoryBank
    from reasonnav.perception.tracker import Tracker, TrackerConfig
    from reasonnav.realism import tune_tracker

    bank = MemoryBank()
    tracker = Tracker(bank, tune_tracker(TrackerConfig(), "paper", tune_rate))
    hits = {round(s * rate) for s in stamps}
    for k in range(round(rate * (max(stamps) + 0.5)) + 1):
        t = k / rate
        pos = (1.0, 2.0, 1.0)
        seen = [Observation("door", "door", pos, -math.pi / 2, (1.0, 2.0), 0.5, t,
                            approach=approach_pose(pos, -math.pi / 2, 1.2))] if k in hits else []
        tracker.update(seen, stamp=t)
    return bool(bank.objects("door"))


@pytest.mark.parametrize("rate", [5.0, 10.0, 15.0, 30.0])
def test_paper_hit_window_is_1_3_s_at_any_rate(rate: float) -> None:
    # Three sightings within 1.2 s enter; the same three spread over 1.6 s do not, at every rate.
    assert _door_seen_at([0.0, 0.6, 1.2], rate, rate)
    assert not _door_seen_at([0.0, 0.8, 1.6], rate, rate)


def test_paper_hit_window_follows_the_frames_the_tree_reads() -> None:
    # A 15 Hz camera read by the tree's 10 Hz tick: the tracker gets 10 frames a second. A
    # window of 20 frames would then span 2 s and let hits 1.5 s apart in; 1.33 s does not.
    assert not _door_seen_at([0.0, 0.7, 1.5], rate=10.0, tune_rate=15.0)
    assert _door_seen_at([0.0, 0.6, 1.2], rate=10.0, tune_rate=15.0)


def test_paper_tracker_window_spans_the_papers_1_3_s() -> None:
    from reasonnav.perception.tracker import TrackerConfig
    from reasonnav.realism import tune_tracker

    easy = tune_tracker(TrackerConfig(), "easy", 5.0)
    assert (easy.window, easy.door_plane_merge) == (20, False)
    assert (tune_tracker(TrackerConfig(), "paper", 5.0).window, tune_tracker(TrackerConfig(), "paper", 15.0).window) \
        == (7, 20)
    assert tune_tracker(TrackerConfig(), "paper", 1.0).window == 3  # never fewer frames than the hits needed
    assert tune_tracker(TrackerConfig(), "paper", 5.0).door_plane_merge
