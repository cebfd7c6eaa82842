"""The VLM's map image: North up, symbols and numbers where landmarks are, facing view rotated."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from reasonnav.perception.landmarks import Landmark, Snapshot
from reasonnav.perception.map_image import (
    SYMBOLS,
    MapImageError,
    render_decision_map,
    render_facing_map,
    save_png,
    world_to_image,
)
from reasonnav.types import OccupancyGrid, Pose2D


def grid() -> OccupancyGrid:
    data = np.full((200, 200), -1, np.int8)  # 10 m x 10 m at 5 cm, origin (0, 0)
    data[80:120, 20:180] = 0  # an East-West corridor, y 4..6
    data[78:80, 20:180] = 100
    data[120:122, 20:180] = 100
    return OccupancyGrid(data, 0.05, (0.0, 0.0))


def snap(yaw: float = 0.0) -> Snapshot:
    return Snapshot(
        [Landmark("door_0", "door", (5.0, 6.0, 1.0)), Landmark("sign_0", "sign", (8.0, 5.0, 1.6)),
         Landmark("person_0", "person", (2.0, 5.0, 1.0)), Landmark("f", "frontier", (9.0, 5.0, 0.0))],
        robot=Pose2D(5.0, 5.0, yaw),
    )


def colour_near(img: np.ndarray, uv: tuple[float, float], rgb: tuple[int, int, int], r: int = 4) -> bool:
    u, v = int(round(uv[0])), int(round(uv[1]))
    patch = img[v - r : v + r + 1, u - r : u + r + 1].reshape(-1, 3).astype(int)
    return bool((np.abs(patch - np.array(rgb)).sum(axis=1) < 30).any())


def test_north_up_symbols_at_landmarks() -> None:
    g, s = grid(), snap()
    img = render_decision_map(g, s, size=768)
    assert img.shape == (768, 768, 3) and img.dtype == np.uint8
    for lm in s.landmarks:
        uv = world_to_image(g, s, lm.xy)
        assert colour_near(img, uv, SYMBOLS[lm.category][1]), lm.category
    door = world_to_image(g, s, (5.0, 6.0))
    robot = world_to_image(g, s, (5.0, 5.0))
    sign = world_to_image(g, s, (8.0, 5.0))
    assert door[1] < robot[1]  # North is up
    assert sign[0] > robot[0]  # East is right
    # Free, unknown and occupied cells are drawn in different colours.
    assert len({tuple(img[int(robot[1]) + 10, int(robot[0])]), tuple(img[20, 300]),
                tuple(img[int(world_to_image(g, s, (5.0, 3.95))[1]), int(robot[0])])}) == 3


def test_facing_map_puts_heading_up() -> None:
    g = grid()
    s = snap(yaw=0.0)  # facing East: the sign (East of the robot) is above it
    img = render_facing_map(g, s, size=512)
    robot = world_to_image(g, s, (5.0, 5.0), size=512, facing=True)
    sign = world_to_image(g, s, (8.0, 5.0), size=512, facing=True)
    door = world_to_image(g, s, (5.0, 6.0), size=512, facing=True)
    assert sign[1] < robot[1] - 50 and abs(sign[0] - robot[0]) < 3
    assert door[0] < robot[0] - 10  # North is on the robot's left when it faces East
    assert colour_near(img, sign, SYMBOLS["sign"][1])


def test_index_numbers_drawn_and_visited_greyed() -> None:
    g, s = grid(), snap()
    plain = render_decision_map(g, s)
    s.landmarks[0].visited = True
    visited = render_decision_map(g, s)
    uv = world_to_image(g, s, (5.0, 6.0))
    assert colour_near(plain, uv, SYMBOLS["door"][1]) and not colour_near(visited, uv, SYMBOLS["door"][1], r=2)
    # Changing the landmark order changes the drawn numbers (pixels next to the symbols differ).
    s2 = Snapshot(list(reversed(snap().landmarks)), robot=snap().robot)
    assert not np.array_equal(render_decision_map(g, s2), plain)


def test_save_png_and_errors(tmp_path: Path) -> None:
    path = save_png(render_decision_map(grid(), snap(), size=256), tmp_path / "m.png")
    assert cv2.imread(str(path)).shape == (256, 256, 3)
    with pytest.raises(MapImageError, match="at least 128"):
        render_decision_map(grid(), snap(), size=64)
    with pytest.raises(MapImageError, match="non-empty"):
        render_decision_map(OccupancyGrid(np.zeros((0, 0), np.int8), 0.05, (0, 0)), snap())


def test_robot_heading_drawn() -> None:
    g = grid()
    s = snap(yaw=math.pi / 2)
    img = render_decision_map(g, s)
    robot = world_to_image(g, s, (5.0, 5.0))
    ahead = world_to_image(g, s, (5.0, 5.25))
    behind = world_to_image(g, s, (5.0, 4.75))
    red = (220, 0, 0)
    assert colour_near(img, ahead, red, r=2) and not colour_near(img, behind, red, r=2)
    assert colour_near(img, robot, red, r=3)
