import cv2
import numpy as np
import pytest

from reasonnav.sim.floorplan import SignRow
from reasonnav.sim.textures import sign_texture
from reasonnav.vlm.arrows import ArrowError, classify_arrow


def glyph(direction):
    tex = sign_texture([SignRow(arrow=direction, text="")])
    return (tex[50:130, 20:90, 0] < 128).astype(np.uint8)


@pytest.mark.parametrize("direction", ["left", "right", "forward", "backwards"])
def test_texture_glyphs(direction):
    d, conf = classify_arrow(glyph(direction))
    assert d == direction and conf > 0.7


@pytest.mark.parametrize("direction", ["left", "right", "forward", "backwards"])
@pytest.mark.parametrize("squeeze", [0.7, 0.5])
def test_foreshortened_and_small(direction, squeeze):
    g = glyph(direction)
    small = cv2.resize(g * 255, None, fx=squeeze * 0.4, fy=0.4, interpolation=cv2.INTER_AREA) > 100
    assert classify_arrow(small.astype(np.uint8))[0] == direction


def test_perspective_warp():
    g = glyph("right").astype(np.float32)
    h, w = g.shape
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    dst = np.float32([[0, 4], [w * 0.7, 0], [w * 0.7, h], [0, h - 4]])
    warped = cv2.warpPerspective(g, cv2.getPerspectiveTransform(src, dst), (w, h)) > 0.5
    assert classify_arrow(warped.astype(np.uint8))[0] == "right"


def test_non_arrows_rejected():
    with pytest.raises(ArrowError):
        classify_arrow(np.zeros((10, 10), np.uint8))
    square = np.zeros((40, 40), np.uint8)
    square[5:35, 5:35] = 1
    with pytest.raises(ArrowError, match="heavier half"):
        classify_arrow(square)
