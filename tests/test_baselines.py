"""Baselines, the offline backend as a whole, the factory and the fallback wrapper."""

import numpy as np
import pytest

from reasonnav.perception.landmarks import DOOR, FRONTIER, PERSON, Landmark, Snapshot
from reasonnav.sim.textures import label_texture
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.base import Backend, BackendError
from reasonnav.vlm.baselines import ClosestBackend, RandomBackend
from reasonnav.vlm.factory import FallbackBackend, make_backend
from reasonnav.vlm.offline import OfflineBackend


def snap():
    lms = [
        Landmark("door_0", DOOR, (1.0, 0.0, 0.0), visited=True, info={"label": "3010"}),
        Landmark("door_1", DOOR, (6.0, 0.0, 0.0)),
        Landmark("person_0", PERSON, (3.0, 0.0, 0.0)),
        Landmark("frontier_a", FRONTIER, (-4.0, 0.0, 0.0)),
    ]
    return Snapshot(landmarks=lms, robot=Pose2D(0.5, 0.0), floor=3)


def test_closest_euclid_and_path():
    b = ClosestBackend()
    assert b.choose_landmark("Room 3027", snap(), None).index == 2
    # A wall between the robot and the person: by path the frontier is closer.
    data = np.zeros((40, 200), np.int8)
    data[:, 115] = 100  # wall at x = 1.5 m (origin -10), full height
    b.set_context(grid=OccupancyGrid(data=data, resolution=0.1, origin=(-10.0, -2.0)))
    c = b.choose_landmark("Room 3027", snap(), None)
    assert c.index == 3 and c.record.backend == "closest"


def test_random_is_seeded_and_unvisited():
    picks = [RandomBackend(seed=3).choose_landmark("R", snap(), None).index for _ in range(3)]
    assert len(set(picks)) == 1
    b = RandomBackend(seed=1)
    assert all(b.choose_landmark("R", snap(), None).index != 0 for _ in range(30))


def test_baselines_delegate_reading():
    b = RandomBackend(seed=0)
    img = np.full((200, 380, 3), 190, np.uint8)
    img[40:160, 40:340] = label_texture("3027")
    r = b.read_label(img)
    assert r.value == "3027" and r.record.backend == "random"
    assert b.choose_interaction(None, "None").kind == 1


def test_offline_backend_records():
    b = OfflineBackend()
    assert isinstance(b, Backend)
    c = b.choose_landmark("Room 3027", snap(), None)
    assert c.record.model == "rapidocr+reasoner" and c.record.kind == "choose_landmark"
    assert c.record.response == [c.reasoning] and c.record.latency_s >= 0.0
    n = b.write_note("Room 3027", "North", None, "Robot: where?\nPerson: Turn left and go about 10 metres.")
    assert n.text == "Note: Go West about 10 m."
    assert "You are facing North." in n.record.prompt[0]["content"]
    with pytest.raises(BackendError, match="robot_facing"):
        b.write_note("Room 3027", "sideways", None, "Person: left")
    all_visited = Snapshot([Landmark("d", DOOR, (0, 0, 0), visited=True)], robot=Pose2D(0, 0))
    with pytest.raises(BackendError, match="no unvisited"):
        b.choose_landmark("Room 1", all_visited, None)


def test_factory_names_and_errors(tmp_path):
    assert make_backend("offline").name == "offline"
    assert make_backend("closest").name == "closest"
    assert make_backend("random", seed=2).seed == 2
    o = make_backend("openai", base_url="http://127.0.0.1:9/v1", api_key="k", cache_path=tmp_path / "c.jsonl")
    assert o.cache is not None and o.cache.mode == "record"
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("gpt")
    with pytest.raises(ValueError, match="bad configuration"):
        make_backend("offline", colour="red")


def test_fallback_records_it():
    primary = make_backend("openai", base_url="http://127.0.0.1:9/v1", api_key="k", max_retries=0)
    fb = FallbackBackend(primary, OfflineBackend())
    c = fb.choose_landmark("Room 3027", snap(), None)
    assert not snap().landmarks[c.index].visited
    assert c.record.fallback == "offline" and "openai failed" in c.record.error
    assert make_backend("random", fallback="offline").name == "random+offline"
