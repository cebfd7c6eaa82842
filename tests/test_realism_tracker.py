"""Tracker: a door is one landmark however often it is seen and from whichever side.

The camera drives along the 'small' world's corridor past rooms 101/102, turns into room 101,
drives in, turns around (the door seen from inside), drives out and on down the corridor and
back; every door seen must be one door landmark, in the easy preset (masks) and the paper's
(boxes only, noisy depth, confusions).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pybullet as p
import pytest

from reasonnav.perception.bench import world_frame
from reasonnav.perception.landmarks import MemoryBank
from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig
from reasonnav.perception.stream import PerceptionStream
from reasonnav.realism import tune_tracker
from reasonnav.sim.depth_noise import noisy_depth
from reasonnav.sim.floorplan import load_floorplan
from reasonnav.sim.world import SimWorld


def _path() -> list[tuple[float, float, float]]:
    pts = [(x, 1.2, 0.3 * math.sin(2 * x)) for x in np.arange(1.0, 3.0, 0.3)]
    pts += [(3.0, 1.2, k * math.pi / 2 / 5) for k in range(6)]  # turn to face 101's door
    pts += [(3.0, y, math.pi / 2) for y in np.arange(1.2, 4.6, 0.3)]  # into the room
    pts += [(3.0, 4.6, math.pi / 2 + k * math.pi / 9) for k in range(10)]  # turn around inside
    pts += [(3.0, y, -math.pi / 2) for y in np.arange(4.6, 1.1, -0.3)]  # out again
    pts += [(3.0, 1.2, -math.pi / 2 + k * math.pi / 2 / 5) for k in range(6)]
    pts += [(x, 1.2, 0.4 * math.sin(1.5 * x)) for x in np.arange(3.0, 11.0, 0.4)]  # on down the corridor
    pts += [(x, 1.2, math.pi + 0.4 * math.sin(1.5 * x)) for x in np.arange(11.0, 1.0, -0.4)]  # and back
    return pts


@pytest.fixture(scope="module")
def world():
    w = SimWorld(load_floorplan("small"))
    yield w
    w.close()


@pytest.mark.parametrize("preset", ["easy", "paper"])
def test_one_landmark_per_door(world: SimWorld, preset: str) -> None:
    cfg = SimDetectorConfig.paper() if preset == "paper" else SimDetectorConfig.default()
    cfg.wall_door_rate = cfg.clutter_rate = 0.0  # false doors without a body are another test's business
    bank = MemoryBank()
    stream = PerceptionStream(SimDetector(world.labels, cfg, seed=0), bank)
    # The paper preset's tracker (its 1.3 s window at 5 Hz, the door-plane merge); easy: only the merge.
    tune_tracker(stream.tracker.config, preset, 5.0)
    stream.tracker.config.door_plane_merge = True
    rng = np.random.default_rng(0)
    t = 0.0
    for x, y, yaw in _path():
        for _ in range(2):
            frame = world_frame(world, x, y, yaw, stamp=t, floor=1)
            if preset == "paper":
                frame.depth = noisy_depth(frame.depth, rng)
            t += 0.2
            stream.process(frame)
    doors = [tr for tr in stream.tracker.tracks if tr.landmark_id and tr.category == "door"]
    body = {tr.landmark_id: max(tr.source_ids, key=tr.source_ids.get) for tr in doors if tr.source_ids}
    for tr in doors:
        print(tr.landmark_id, body.get(tr.landmark_id), np.round(tr.position[:2], 2),
              round(math.degrees(tr.normal_yaw)), tr.hits)
    per_door = Counter(body.values())
    assert per_door and max(per_door.values()) == 1, per_door  # no door is two landmarks
    if preset == "easy":
        room_101_door = next(b for b, lab in world.labels.items() if lab == "door"
                             and math.dist(p.getBasePositionAndOrientation(b, physicsClientId=world.client)[0][:2],
                                           (3.0, 2.5)) < 0.8)
        assert per_door[room_101_door] == 1  # seen from the corridor and from inside: one landmark
        assert len(per_door) >= 4  # every door of the corridor
    else:
        # Boxes only: fewer doors pass the filters (a door box seen from inside the room looks through
        # the opening, so its depth is the far wall); still never two landmarks for one door.
        assert len(per_door) >= 2
