import math

import numpy as np
import pytest

from reasonnav.sim import textures
from reasonnav.sim.floorplan import (
    Corridor,
    Door,
    Elevator,
    Floor,
    FloorPlan,
    Npc,
    Poster,
    Room,
    Sign,
    SignRow,
    Start,
)
from reasonnav.sim.layout import free_space, plan_bounds
from reasonnav.sim.world import SimWorld, WorldError, free_rects, wall_rects


def _plan() -> FloorPlan:
    """One corridor, two rooms north, one south, a free-standing sign, a poster, a nurse, an elevator."""
    f1 = Floor(
        level=1,
        corridors=[Corridor(id="C", rect=(0.0, 0.0, 12.0, 2.4))],
        rooms=[
            Room(number="101", rect=(1.0, 2.6, 5.0, 6.6), door=Door(wall="south", offset=2.0), label="1047"),
            Room(number="103", rect=(6.5, 2.6, 10.5, 6.6), door=Door(wall="south", offset=2.0), label_side="left"),
            Room(number="102", rect=(1.0, -4.2, 5.0, -0.2), door=Door(wall="north", offset=2.0)),
        ],
        signs=[Sign(id="S1", pos=(8.0, 1.2), facing=180.0,
                    rows=[SignRow(arrow="left", text="101-102"), SignRow(arrow="right", text="103")])],
        posters=[Poster(id="P1", pos=(5.75, 0.15), facing=90.0, text="Flu clinic")],
        npcs=[Npc(id="N1", name="Nurse Kim", role="nurse", pos=(11.0, 1.2), yaw=180.0)],
    )
    f2 = Floor(level=2, corridors=[Corridor(id="C2", rect=(0.0, 0.0, 12.0, 2.4))])
    lift = Elevator(id="E1", rect=(11.0, -2.2, 12.0, -0.2), door=Door(wall="north", offset=0.5, width=0.9),
                    floors=[1, 2])
    return FloorPlan(name="t", floors=[f1, f2], elevators=[lift], start=Start(floor=1, x=1.0, y=1.2))


@pytest.fixture(scope="module")
def world():
    w = SimWorld(_plan())
    yield w
    w.close()


def _cam(x, y, z, yaw, pitch=0.0):
    f = np.array([math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)])
    r = np.array([math.sin(yaw), -math.cos(yaw), 0.0])
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = r, np.cross(f, r), f, (x, y, z)
    return T


def _body(world, label, element_attr, value):
    for b, lab in world.labels.items():
        el = world.elements.get(b)
        if lab == label and getattr(el, element_attr, el) == value:
            return b
    raise AssertionError(f"no {label} {value}")


def test_walls_are_exact_complement_of_free_space():
    plan = _plan()
    bounds = plan_bounds(plan, margin=plan.wall_thickness)
    free = free_rects(plan, 1)
    walls = wall_rects(free, bounds)
    mask, origin = free_space(plan, 1, resolution=0.05, bounds=bounds)
    # Sample raster cell centres: inside a wall rect exactly when the raster says not free.
    ys, xs = np.mgrid[0:mask.shape[0], 0:mask.shape[1]]
    cx, cy = origin[0] + (xs + 0.5) * 0.05, origin[1] + (ys + 0.5) * 0.05
    solid = np.zeros_like(mask)
    for x0, y0, x1, y1 in walls:
        solid |= (cx > x0) & (cx < x1) & (cy > y0) & (cy < y1)
    assert (solid == ~mask).mean() > 0.995
    # Merged into few boxes that do not overlap.
    area = sum((r[2] - r[0]) * (r[3] - r[1]) for r in walls)
    assert area == pytest.approx((~mask).sum() * 0.05 ** 2, rel=0.03)
    assert len(walls) < 40


def test_registry(world):
    labels = list(world.labels.values())
    assert labels.count("door") == 3 and labels.count("room label") == 3
    assert labels.count("directions sign") == 1 and labels.count("poster") == 1 and labels.count("person") == 1
    assert labels.count("button panel") == 2  # one per served floor
    assert labels.count("elevator") >= 2 * 3  # frame + two panels per floor
    assert {type(world.elements[b]).__name__ for b in world.labels} >= {"Room", "Sign", "Poster", "Elevator", "str"}
    assert world.floor_z(2) == pytest.approx(4.0)
    with pytest.raises(WorldError):
        world.floor_z(7)


def _correlate(a, b):
    a = a.astype(float).ravel() - a.mean()
    b = b.astype(float).ravel() - b.mean()
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-9))


def test_label_plate_reads_left_to_right_from_the_corridor(world):
    import cv2

    world.set_active_level(1)
    plate = _body(world, "room label", "number", "101")
    pos, _ = world._home[plate]
    # Stand in the corridor 1.0 m in front of the plate, facing north (the plate faces south).
    rgb, depth, seg = world.render(_cam(pos[0], 1.4, 1.5, math.pi / 2), 640, 480, math.radians(69))
    mask = seg == plate
    assert mask.sum() > 2000
    assert world.labels[plate] == "room label"
    assert depth[mask].mean() == pytest.approx(2.4 - 0.02 - 1.4, abs=0.05)
    rows, cols = np.nonzero(mask)
    crop = rgb[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    tex = textures.label_texture("1047")
    tex = cv2.resize(tex, (crop.shape[1], crop.shape[0]), interpolation=cv2.INTER_AREA)
    gray = lambda im: im.astype(float).mean(axis=2)  # noqa: E731
    straight = _correlate(gray(crop), gray(tex))
    mirrored = _correlate(gray(crop), gray(tex[:, ::-1]))
    assert straight > 0.8 and straight > mirrored + 0.2
    # Label side: 101 hangs right of its door as seen from the corridor, 103 left.
    door_x = world._home[_body(world, "door", "number", "101")][0][0]
    assert pos[0] > door_x
    assert world._home[_body(world, "room label", "number", "103")][0][0] < 8.5


def test_sign_invisible_from_behind(world):
    world.set_active_level(1)
    sign = _body(world, "directions sign", "id", "S1")
    # Free-standing sign at (8, 1.2) facing west. From the west we see it, from the east only its back.
    _, _, seg = world.render(_cam(6.5, 1.2, 1.6, 0.0), 320, 240, math.radians(69))
    assert (seg == sign).sum() > 300
    _, _, seg = world.render(_cam(9.5, 1.2, 1.6, math.pi), 320, 240, math.radians(69))
    assert (seg == sign).sum() == 0
    assert (seg >= 0).sum() > 0


def test_elevator_doors_slide_and_floors_park(world):
    world.set_active_level(1)
    door = world.elevator_doors[("E1", 1)]
    left0 = np.array(world._home[door.panels[0]][0])
    world.set_elevator_door("E1", 1, 1.0)
    left1 = np.array(world._home[door.panels[0]][0])
    assert np.linalg.norm(left1 - left0) == pytest.approx(0.45, abs=1e-6)
    world.set_elevator_door("E1", 1, 0.0)
    # Floor 2 is parked while floor 1 is rendered: standing on floor 2 shows nothing of it.
    _, _, seg = world.render(_cam(6.0, 1.2, 4.0 + 1.45, 0.0), 160, 120, math.radians(69))
    assert {world._body_level[int(b)] for b in np.unique(seg) if b >= 0} <= {1}
    world.set_active_level(2)
    _, _, seg = world.render(_cam(6.0, 1.2, 4.0 + 1.45, 0.0), 160, 120, math.radians(69))
    assert {world._body_level[int(b)] for b in np.unique(seg) if b >= 0} == {2}
    world.set_active_level(1)
