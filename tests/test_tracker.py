"""Tracker: greedy 1 m matching, >= 3 hits in 20 frames, stable ids, two doors stay two."""

from __future__ import annotations

import math

from reasonnav.perception.filters import Observation, approach_pose
from reasonnav.perception.landmarks import MemoryBank
from reasonnav.perception.tracker import Tracker, TrackerConfig


def obs(x: float, y: float, category: str = "door", label: str = "door", yaw: float = -math.pi / 2) -> Observation:
    pos = (x, y, 1.0)
    return Observation(label, category, pos, yaw, (1.0, 2.0), 0.5, 0.0, approach=approach_pose(pos, yaw, 1.2))


def run(tracker: Tracker, frames: list[list[Observation]]) -> None:
    for f in frames:
        tracker.update(f)


def test_two_hits_in_twenty_frames_do_not_enter() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    frames = [[] for _ in range(20)]
    frames[0] = [obs(1, 2)]
    frames[10] = [obs(1.1, 2)]
    run(tr, frames)
    assert bank.objects() == []


def test_three_hits_enter_once_with_stable_id() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    frames = [[] for _ in range(20)]
    for i in (0, 9, 19):
        frames[i] = [obs(1 + 0.05 * i / 19, 2)]
    run(tr, frames)
    doors = bank.objects("door")
    assert len(doors) == 1
    lm = doors[0]
    assert lm.id == "door_0" and lm.hits == 3
    # Later hits update the same landmark.
    for _ in range(5):
        tr.update([obs(1.3, 2)])
    assert [d.id for d in bank.objects("door")] == ["door_0"]
    assert bank.get("door_0").position[0] > lm.position[0] - 1e-9 and bank.get("door_0").hits == 8
    assert abs(bank.get("door_0").normal + math.pi / 2) < 1e-6
    ap = bank.get("door_0").approach
    assert ap is not None and abs(ap.y - (2 - 1.2)) < 1e-6


def test_hits_spread_over_more_than_window_do_not_enter() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    frames = [[] for _ in range(30)]
    for i in (0, 12, 24):
        frames[i] = [obs(1, 2)]
    run(tr, frames)
    assert bank.objects() == []


def test_two_doors_one_and_a_half_metres_apart_stay_two() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    run(tr, [[obs(1.0, 2.0), obs(2.5, 2.0)] for _ in range(5)])
    doors = sorted(bank.objects("door"), key=lambda d: d.position[0])
    assert len(doors) == 2
    assert abs(doors[0].position[0] - 1.0) < 1e-6 and abs(doors[1].position[0] - 2.5) < 1e-6


def test_categories_do_not_mix_and_aux_categories_are_stored() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    run(tr, [[obs(1.0, 2.0), obs(1.2, 2.0, "room_label", "room label")] for _ in range(3)])
    assert len(bank.objects("door")) == 1 and len(bank.objects("room_label")) == 1
    # Room labels are stored but are not decision landmarks.
    snap = bank.snapshot(robot=approach_pose((0, 0, 0), 0.0, 0.0))
    assert [lm.category for lm in snap.landmarks] == ["door"]


def test_hidden_category_is_tracked_but_not_offered() -> None:
    bank = MemoryBank()
    bank.hidden_categories = {"sign"}
    tr = Tracker(bank)
    run(tr, [[obs(1.0, 2.0, "sign", "directions sign")] for _ in range(3)])
    assert len(bank.objects("sign")) == 1
    assert bank.snapshot(robot=approach_pose((0, 0, 0), 0.0, 0.0)).landmarks == []


def test_removed_landmark_and_floor_change() -> None:
    bank = MemoryBank()
    tr = Tracker(bank, TrackerConfig())
    run(tr, [[obs(1.0, 2.0, "person", "person")] for _ in range(3)])
    (p,) = bank.objects("person")
    bank.remove(p.id)
    run(tr, [[obs(1.0, 2.0, "person", "person")] for _ in range(3)])
    assert [lm.id for lm in bank.objects("person")] == ["person_1"]
    # A new floor starts from scratch: two hits on the new floor are not enough.
    bank.reset()
    tr.update([obs(5.0, 5.0)], floor=2)
    tr.update([obs(5.0, 5.0)], floor=2)
    assert bank.objects() == []
    tr.update([obs(5.0, 5.0)], floor=2)
    assert bank.objects("door")[0].floor == 2


def test_far_observation_starts_new_track() -> None:
    bank = MemoryBank()
    tr = Tracker(bank)
    run(tr, [[obs(1.0, 2.0)], [obs(2.2, 2.0)], [obs(1.0, 2.0)], [obs(3.4, 2.0)]])
    assert bank.objects() == []  # 2 + 1 + 1 hits in three tracks
