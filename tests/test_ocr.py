"""OCR readers on the simulator's plate textures and on frames rendered in pybullet."""

import math

import numpy as np
import pytest

from reasonnav.sim.floorplan import SignRow, Start, load_floorplan
from reasonnav.sim.textures import label_texture, poster_texture, sign_texture
from reasonnav.vlm import ocr
from reasonnav.vlm.bench import plates, render_plate


def on_wall(tex, pad=40, colour=(200, 195, 185)):
    h, w = tex.shape[:2]
    img = np.full((h + 2 * pad, w + 2 * pad, 3), colour, np.uint8)
    img[pad : pad + h, pad : pad + w] = tex
    return img


@pytest.mark.parametrize("text", ["3027", "B214", "101"])
def test_label_texture(text):
    r = ocr.read_label(on_wall(label_texture(text)))
    assert r.value == text and 0.5 < r.confidence <= ocr.MAX_CONFIDENCE


def test_tight_crop_of_plate_reads():
    assert ocr.read_label(label_texture("3041")).value == "3041"


def test_half_plate_is_minus_one():
    img = on_wall(label_texture("3027"))
    assert ocr.read_label(img[:, : img.shape[1] // 2]).value == -1


def test_no_plate_is_minus_one():
    assert ocr.read_label(np.full((120, 200, 3), 190, np.uint8)).value == -1


def test_tiny_plate_is_minus_two():
    import cv2

    tiny = cv2.resize(label_texture("3027"), (20, 8), interpolation=cv2.INTER_AREA)
    assert ocr.read_label(on_wall(tiny, pad=30)).value == -2


def test_poster_is_not_a_label():
    assert ocr.read_label(on_wall(poster_texture("Flu clinic 3-5 pm"))).value == -1


def test_sign_texture_rows():
    rows = [
        SignRow(arrow="left", text="3001-3012"),
        SignRow(arrow="forward", text="3026-3040"),
        SignRow(arrow="backwards", text="Elevators"),
        SignRow(arrow="right", text="Radiology"),
    ]
    r = ocr.read_sign(on_wall(sign_texture(rows)))
    assert r.rows == {
        "left": ["3001-3012"],
        "right": ["Radiology"],
        "forward": ["3026-3040"],
        "backwards": ["Elevators"],
    }


def test_no_sign():
    r = ocr.read_sign(np.full((100, 100, 3), 128, np.uint8))
    assert r.rows == {"left": [], "right": [], "forward": [], "backwards": []} and "no directional sign" in r.reason


def test_bad_input_is_clear():
    with pytest.raises(ValueError, match="uint8"):
        ocr.read_label(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(TypeError):
        ocr.read_sign("image.png")


def test_normalise_sign_text():
    assert ocr.normalise_sign_text("3O17 - 3024 Waitng,Public servlce") == "3017-3024 Waiting, Public service"


@pytest.mark.parametrize(
    ("read", "meant"),
    [
        # What the recogniser returned for rows 6 px high at 2 m (bench reading, 1280x720).
        ("3017-3024 Waiting, Publle service", "3017-3024 Waiting, Public service"),
        ("3017-3024 Waiting, Public servlec", "3017-3024 Waiting, Public service"),
        ("3025-3041 Exam, Support, Stalts", "3025-3041 Exam, Support, Stairs"),
        ("3025-3041 Exam, Sup0rt, Stals", "3025-3041 Exam, Support, Stairs"),
        ("3005-3016Consultatlon", "3005-3016 Consultation"),
        # Words far from every sign word stay as read; so do numbers.
        ("3040-3060 Dermatology, Xylophone", "3040-3060 Dermatology, Xylophone"),
        ("3017-3074 Wing", "3017-3074 Wing"),
    ],
)
def test_look_alike_words_on_small_sign_text(read, meant):
    assert ocr.normalise_sign_text(read) == meant


@pytest.mark.parametrize(
    ("read", "meant"),
    [
        # bench reading, S1 at 2 m and 30 deg: a dropped stroke turned both 2s of 3024 / 3025 into 7s.
        (["3001-3004 Reception", "3005-3016 Consultation", "3017-3074 Waiting, Public service",
          "3075-3041 Exam, Support, Stairs"],
         ["3001-3004 Reception", "3005-3016 Consultation", "3017-3024 Waiting, Public service",
          "3025-3041 Exam, Support, Stairs"]),
        # S2 at 2 m and 45 deg: 3025 read 3625 (the row above is too far gone to mend: 3321).
        (["3005-3016 Consultation", "3001-3004 Reception", "3017-3321 Wing, Public service",
          "3625-3041 Exam, Support, Stairs"],
         ["3005-3016 Consultation", "3001-3004 Reception", "3017-3321 Wing, Public service",
          "3025-3041 Exam, Support, Stairs"]),
        # Consistent signs, ranges that do not meet, rows without ranges: left as read.
        (["3035-3039 Support", "3040-3041 Stairs", "3001-3034"],
         ["3035-3039 Support", "3040-3041 Stairs", "3001-3034"]),
        (["101-112 Wards", "140-176 Imaging"], ["101-112 Wards", "140-176 Imaging"]),
        (["3017-3074 Waiting", "Exit"], ["3017-3074 Waiting", "Exit"]),
        (["Exit", "Stairs"], ["Exit", "Stairs"]),
    ],
)
def test_sign_ranges_reconciled_against_the_other_rows(read, meant):
    assert ocr.reconcile_sign_ranges(read) == meant


@pytest.fixture(scope="module")
def small_robot():
    from reasonnav.sim.robot import SimConfig, SimRobot

    plan = load_floorplan("small")
    robot = SimRobot(plan, SimConfig(camera_rate=0.0))
    yield robot
    robot.close()


def place_facing(robot, plate, distance):
    """Put the robot ``distance`` m in front of a plate, facing it (pan/tilt zero)."""
    from reasonnav.sim.robot import SimRobot

    x = plate.position[0] + distance * math.cos(plate.facing)
    y = plate.position[1] + distance * math.sin(plate.facing)
    yaw = math.degrees(plate.facing + math.pi)
    return SimRobot(robot.plan, robot.config, start=Start(floor=1, x=x, y=y, yaw=yaw), world=robot.world)


@pytest.mark.parametrize("distance", [1.0, 2.0])
def test_label_in_pybullet_frame(small_robot, distance):
    label = next(p for p in plates(small_robot.world, "room label") if p.element.number == "101")
    robot = place_facing(small_robot, label, distance)
    frame = robot.camera_frame(full_resolution=True)
    assert frame.rgb.shape == (robot.config.full_height, robot.config.full_width, 3)
    r = ocr.read_label(frame.rgb)
    assert r.value == "101", r.reason


def test_sign_in_pybullet_frame(small_robot):
    sign = plates(small_robot.world, "directions sign")[0]
    robot = place_facing(small_robot, sign, 1.3)
    r = ocr.read_sign(robot.camera_frame(full_resolution=True).rgb)
    assert r.rows == {"left": ["101-102"], "right": ["103-104"], "forward": [], "backwards": []}


@pytest.mark.parametrize("deg", [-45, 30])
def test_oblique_views_rendered(small_robot, deg):
    world = small_robot.world
    label = next(p for p in plates(world, "room label") if p.element.number == "104")
    assert ocr.read_label(render_plate(world, label, 1.5, math.radians(deg))).value == "104"
    sign = plates(world, "directions sign")[0]
    r = ocr.read_sign(render_plate(world, sign, 1.2, math.radians(deg)))
    assert r.rows["left"] == ["101-102"] and r.rows["right"] == ["103-104"]
