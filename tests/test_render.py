"""Map rendering: shape, North-up orientation, overlays, PNG output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from reasonnav.navigation.render import MARGIN, OCCUPIED_RGB, TITLE_BAND, render_map, save_png, world_to_pixel
from reasonnav.perception.frontiers import Frontier
from reasonnav.types import OccupancyGrid, Pose2D


def _grid() -> OccupancyGrid:
    data = np.zeros((50, 80), dtype=np.int8)
    data[45:48, 10:20] = 100  # a wall in the north-west
    data[:, 70:] = -1
    return OccupancyGrid(data=data, resolution=0.1, origin=(-2.0, -1.0))


def test_shape_and_north_up() -> None:
    grid = _grid()
    img = render_map(grid, scale=3)
    assert img.shape == (50 * 3 + 2 * MARGIN + TITLE_BAND, 80 * 3 + 2 * MARGIN, 3)
    assert img.dtype == np.uint8
    dark = np.all(img == np.array(OCCUPIED_RGB, dtype=np.uint8), axis=2)
    top, bottom = MARGIN + TITLE_BAND, MARGIN + TITLE_BAND + 150
    dark[:top] = False  # only the map area (the letters are anti-aliased dark pixels too)
    dark[bottom:] = False
    dark[:, :MARGIN] = False
    dark[:, MARGIN + 240 :] = False
    rows, cols = np.nonzero(dark)
    assert rows.size > 0
    assert rows.max() < (top + bottom) / 2  # the northern wall is in the top half
    assert cols.max() < img.shape[1] / 2  # and in the western half
    # world_to_pixel lands on the wall cell.
    x, y = grid.cell_to_world(46, 15)
    u, v = world_to_pixel(grid, x, y, scale=3)
    assert dark[v, u]


def test_cardinal_letters_drawn_in_borders() -> None:
    img = render_map(_grid(), scale=2)
    border_top = img[TITLE_BAND : TITLE_BAND + MARGIN, MARGIN:-MARGIN]
    border_left = img[MARGIN + TITLE_BAND : -MARGIN, :MARGIN]
    assert (border_top < 100).any() and (border_left < 100).any()


def test_overlays_and_png(tmp_path: Path) -> None:
    grid = _grid()
    plain = render_map(grid, scale=2)
    frontier = Frontier(midpoint=(4.5, 2.0), size=1.0, points=np.array([[4.5, 1.5], [4.5, 2.5]]))
    img = render_map(
        grid,
        pose=Pose2D(0.0, 0.5, 0.0),
        path=[(0.0, 0.5), (3.0, 0.5), (3.0, 3.0)],
        frontiers=[frontier],
        trajectory=[(-1.5, -0.5), (0.0, 0.5)],
        scale=2,
        title="episode 1",
    )
    assert img.shape == plain.shape
    u, v = world_to_pixel(grid, 0.0, 0.5, 2)
    assert tuple(img[v, u]) != tuple(plain[v, u])  # robot drawn there
    u, v = world_to_pixel(grid, 4.5, 2.0, 2)
    assert tuple(img[v, u]) != tuple(plain[v, u])  # frontier marker
    out = tmp_path / "map.png"
    save_png(img, out)
    back = np.asarray(Image.open(out).convert("RGB"))
    assert back.shape == img.shape and (back == img).all()
