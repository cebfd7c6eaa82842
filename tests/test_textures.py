import numpy as np
import pytest

from reasonnav.sim import textures
from reasonnav.sim.floorplan import SignRow


def test_label_texture_design():
    img = textures.label_texture("3027")
    assert img.shape == (120, 300, 3) and img.dtype == np.uint8
    assert tuple(img[2, 2]) == textures.LABEL_BG
    white = (img > 200).all(axis=2)
    cols = np.flatnonzero(white.any(axis=0))
    rows = np.flatnonzero(white.any(axis=1))
    # Big text: spans most of the plate.
    assert cols[-1] - cols[0] > 0.6 * 300
    assert rows[-1] - rows[0] > 0.5 * 120
    assert np.array_equal(img, textures.label_texture("3027"))  # deterministic


def test_label_texture_rejects_empty():
    with pytest.raises(textures.TextureError):
        textures.label_texture("  ")


def _arrow_centroid(img, row, n_rows):
    band = (img.shape[0] - 100) / n_rows
    top = int(50 + row * band)
    sq = img[top:int(top + band), 24:84]
    black = (sq < 60).all(axis=2)
    # The arrow head's base is the tallest column (left/right) or widest row (forward/backwards):
    # it lies on the side the arrow points to.
    col = np.argmax(black.sum(axis=0)) - (black.shape[1] - 1) / 2
    row = np.argmax(black.sum(axis=1)) - (black.shape[0] - 1) / 2
    return col, row


def test_sign_texture_arrows_point_the_right_way():
    rows = [SignRow(arrow=a, text=f"{i}01-{i}09") for i, a in enumerate(["left", "right", "forward", "backwards"], 1)]
    img = textures.sign_texture(rows)
    assert img.shape == (int(round(textures.sign_height(4) * 1000)), 450, 3)
    assert tuple(img[3, 3]) == textures.SIGN_BORDER
    (lx, _), (rx, _), (_, fy), (_, by) = (_arrow_centroid(img, i, 4) for i in range(4))
    assert lx < -1 and rx > 1 and fy < -1 and by > 1
    # Text is black on white to the right of the arrows.
    assert (img[60:120, 110:300] < 60).all(axis=2).sum() > 300


def test_sign_height_caps():
    assert textures.sign_height(1) == pytest.approx(0.18)
    assert textures.sign_height(10) == pytest.approx(0.45)
    with pytest.raises(textures.TextureError):
        textures.sign_texture([])


def test_poster_and_panel():
    img = textures.poster_texture("Flu clinic 3-5 pm", (0.45, 0.35))
    assert img.shape == (350, 450, 3)
    assert tuple(img[5, 5]) in textures.POSTER_COLOURS
    assert (img < 40).all(axis=2).sum() > 1000  # black text
    panel = textures.button_panel_texture()
    assert panel.shape == (250, 120, 3)


def test_quad_obj(tmp_path):
    path = textures.write_quad_obj(tmp_path / "q.obj", 0.3, 0.12)
    text = path.read_text()
    assert text.count("\nv ") == 4 and text.count("\nf ") == 2 and text.count("\nvt ") == 4
    with pytest.raises(textures.TextureError):
        textures.write_quad_obj(tmp_path / "bad.obj", 0.0, 1.0)


def test_save_texture_writes_a_lossless_bmp_that_pybullet_loads(tmp_path) -> None:
    import cv2
    import pybullet as p

    img = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
    path = textures.save_texture(img, tmp_path / "t.bmp")
    assert np.array_equal(cv2.imread(str(path))[:, :, ::-1], img)
    client = p.connect(p.DIRECT)
    try:
        assert p.loadTexture(str(path), physicsClientId=client) >= 0
    finally:
        p.disconnect(physicsClientId=client)
    with pytest.raises(textures.TextureError):
        textures.save_texture(img[:, :, 0], tmp_path / "bad.bmp")
