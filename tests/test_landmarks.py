"""Landmarks and the memory bank: the paper's JSON (golden), round trips, cardinal bins."""

from __future__ import annotations

import json
import math

import pytest

from reasonnav.perception.landmarks import (
    CARDINALS,
    DETECTOR_LABELS,
    JSON_NAMES,
    Landmark,
    MemoryBank,
    cardinal_to_yaw,
    empty_directions,
    yaw_to_cardinal,
)
from reasonnav.types import Pose2D


@pytest.mark.parametrize(
    ("deg", "name"),
    [(90, "North"), (45, "North-East"), (0, "East"), (-45, "South-East"), (-90, "South"), (-135, "South-West"),
     (180, "West"), (135, "North-West"), (100, "North"), (112, "North"), (113, "North-West"), (-170, "West"),
     (359, "East")],
)
def test_yaw_to_cardinal_all_bins(deg: float, name: str) -> None:
    assert yaw_to_cardinal(math.radians(deg)) == name


def test_cardinal_round_trip() -> None:
    for c in CARDINALS:
        assert yaw_to_cardinal(cardinal_to_yaw(c)) == c


def test_paper_json_golden() -> None:
    bank = MemoryBank()
    d0 = bank.upsert(Landmark(bank.new_id("door"), "door", (1.0, 2.0, 1.0)))
    d1 = bank.upsert(Landmark(bank.new_id("door"), "door", (4.0, 2.0, 1.0)))
    s0 = bank.upsert(Landmark(bank.new_id("sign"), "sign", (5.0, 2.0, 1.6)))
    p0 = bank.upsert(Landmark(bank.new_id("person"), "person", (7.0, 1.0, 1.0)))
    bank.upsert(Landmark(bank.new_id("room_label"), "room_label", (1.5, 2.0, 1.5)))
    bank.attach(d1.id, label="3012")
    bank.mark_visited(d1.id)
    dirs = empty_directions()
    dirs["North"] = ["Room 3326-3340"]
    dirs["South"] = ["Room 3101-3307"]
    bank.attach(s0.id, directions=dirs)
    bank.mark_visited(s0.id)
    bank.attach(p0.id, note="Go North to find the door")
    bank.mark_visited(p0.id)
    bank.set_frontiers([(10.0, 1.0)])
    snap = bank.snapshot(Pose2D(0, 0, 0))
    assert d0.json_name() == "a door"
    assert snap.to_prompt_json() == {
        "0": {"name": "a door"},
        "1": {"name": "Visited_a door_3012"},
        "2": {"name": "Visited_a directions sign", "directions": {
            "North": ["Room 3326-3340"], "North-East": [], "East": [], "South-East": [],
            "South": ["Room 3101-3307"], "South-West": [], "West": [], "North-West": []}},
        "3": {"name": "Visited_a person", "info": "Go North to find the door"},
        "4": {"name": "a frontier"},
    }
    assert list(snap.to_prompt_json()["2"]["directions"]) == list(CARDINALS)
    assert json.loads(snap.prompt_json_text()) == snap.to_prompt_json()
    assert snap.unvisited_indices() == [0, 4]


def test_unreadable_label_is_not_in_name() -> None:
    lm = Landmark("door_0", "door", (0, 0, 0), visited=True, info={"label": -1})
    assert lm.json_name() == "Visited_a door"


def test_lossless_json_round_trip() -> None:
    bank = MemoryBank()
    lm = Landmark(bank.new_id("door"), "door", (1.0, 2.0, 1.0), floor=3, normal=-1.5, approach=Pose2D(1, 0.8, 1.5),
                  hits=4, last_seen=2.5, size=(1.1, 2.1), info={"label": "3012"})
    bank.upsert(lm)
    bank.set_frontiers([(3.0, 4.0)], floor=3)
    bank.mark_visited(bank.frontiers[0].id)
    bank.hidden_categories = {"person"}
    again = MemoryBank.from_json(bank.to_json())
    assert again.to_json() == bank.to_json()
    assert again.get("door_0") == lm
    assert again.new_id("door") == "door_1"
    assert Landmark.from_dict(json.loads(json.dumps(lm.to_dict()))) == lm


def test_names_and_labels_tables() -> None:
    assert JSON_NAMES["sign"] == "a directions sign"
    assert DETECTOR_LABELS["directions sign"] == "sign" and DETECTOR_LABELS["room label"] == "room_label"


def test_frontier_suppression_and_reset() -> None:
    bank = MemoryBank()
    bank.set_frontiers([(0.0, 0.0), (5.0, 0.0)])
    bank.mark_visited(bank.frontiers[0].id)
    bank.set_frontiers([(0.5, 0.0), (5.0, 0.0)])
    assert [f.xy for f in bank.frontiers] == [(5.0, 0.0)]
    bank.upsert(Landmark("door_0", "door", (0, 0, 0)))
    bank.reset()
    assert bank.objects() == [] and bank.frontiers == []
    with pytest.raises(KeyError, match="door_0"):
        bank.get("door_0")
