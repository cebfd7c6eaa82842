"""Plate textures for the simulated building, and the textured quad mesh they are shown on.

Everything here is deterministic: the same text always gives the same pixels. The OCR and arrow
readers (``reasonnav.perception`` / ``reasonnav.vlm``) read these plates back from rendered camera
images, so the design below is a contract; change it only together with them.

Pixel design (all textures are HxWx3 uint8 RGB, row 0 at the top, ``PX_PER_M`` = 1000 pixels per metre
of plate, so a texture's shape gives the plate's size):

* Room label plate (:func:`label_texture`): 0.30 m x 0.12 m -> 300 x 120 px. Background dark blue
  ``LABEL_BG`` = (30, 60, 140); the text in white ``(255, 255, 255)``, DejaVu Sans Bold, centred, as large
  as fits in the plate less a 6 % margin on every side (for "3027": about 90 px tall glyphs).
* Directional sign (:func:`sign_texture`): 0.45 m wide x ``min(0.10 + 0.08 * rows, 0.45)`` m high.
  White background, dark green ``SIGN_BORDER`` = (0, 100, 40) border 10 px wide. Row ``i`` (0 = top)
  occupies the band ``y in [50 + 80 i, 130 + 80 i)`` px (rows shrink evenly when the 0.45 m cap applies).
  In each row a FILLED black arrow glyph sits in the square ``x in [24, 84)`` at the left of the band,
  pointing left (``left``), right (``right``), up (``forward``) or down (``backwards``), then the row text
  in black DejaVu Sans Bold from ``x = 100`` px, left-aligned, vertically centred, height 60 % of the row
  band (shrunk to fit the width).
* Poster (:func:`poster_texture`): ``size`` metres (default 0.45 x 0.35). A saturated background colour
  chosen from ``POSTER_COLOURS`` by a hash of the text (orange first), a 6 px black inner frame, the text
  wrapped on words in black DejaVu Sans Bold, centred.
* Call-button panel (:func:`button_panel_texture`): 0.12 m x 0.25 m steel grey (150, 155, 160) with two
  round buttons (white ring, dark face) holding white up/down triangles.

Quads (:func:`write_quad_obj`): a ``width`` x ``height`` rectangle in the local y-z plane centred on the
origin with its visible face towards local +x. A viewer standing on +x and looking back at it sees the
texture upright and unmirrored (texture column 0 on the viewer's left). Place a plate with the body's
yaw equal to the direction the face points to.
"""

from __future__ import annotations

import functools
import hashlib
import math
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from reasonnav.sim.floorplan import SignRow

PX_PER_M = 1000
LABEL_SIZE = (0.30, 0.12)
LABEL_BG = (30, 60, 140)
SIGN_WIDTH = 0.45
SIGN_MAX_HEIGHT = 0.45
SIGN_BORDER = (0, 100, 40)
BUTTON_PANEL_SIZE = (0.12, 0.25)
POSTER_COLOURS: tuple[tuple[int, int, int], ...] = (
    (255, 140, 0),
    (250, 200, 40),
    (230, 90, 160),
    (90, 200, 230),
    (140, 210, 90),
)


class TextureError(ValueError):
    """A texture cannot be made from the given input."""


@functools.lru_cache(maxsize=1)
def _font_path() -> str:
    # The font file matplotlib ships, found without importing matplotlib (17 MB of an episode's memory).
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")
    roots = list(spec.submodule_search_locations or []) if spec is not None else []
    path = Path(roots[0] if roots else ".") / "mpl-data" / "fonts" / "ttf" / "DejaVuSans-Bold.ttf"
    if not path.is_file():
        raise TextureError(f"font not found: {path} (matplotlib's DejaVuSans-Bold.ttf is needed)")
    return str(path)


@functools.lru_cache(maxsize=256)
def _font(size: int) -> ImageFont.FreeTypeFont:
    return ImageFont.truetype(_font_path(), max(int(size), 4))


def _fit_font(draw: ImageDraw.ImageDraw, text: str, max_w: float, max_h: float) -> ImageFont.FreeTypeFont:
    """The largest font whose rendering of ``text`` fits max_w x max_h pixels."""
    size = int(max_h * 1.4)
    while size > 4:
        font = _font(size)
        x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
        if x1 - x0 <= max_w and y1 - y0 <= max_h:
            return font
        size = int(size * 0.93)
    return _font(4)


def _draw_centred(draw: ImageDraw.ImageDraw, text: str, font: ImageFont.FreeTypeFont, cx: float, cy: float,
                  fill: tuple[int, int, int]) -> None:
    x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
    draw.text((cx - (x0 + x1) / 2.0, cy - (y0 + y1) / 2.0), text, font=font, fill=fill)


def label_texture(text: str) -> np.ndarray:
    """A room-label plate: white bold text on dark blue, 0.30 x 0.12 m.

    Args:
        text: the label, e.g. "3027".

    Returns:
        120 x 300 x 3 uint8 RGB image.
    """
    if not text.strip():
        raise TextureError("label_texture: empty label text (rooms with label '' get no plate)")
    w, h = int(LABEL_SIZE[0] * PX_PER_M), int(LABEL_SIZE[1] * PX_PER_M)
    img = Image.new("RGB", (w, h), LABEL_BG)
    draw = ImageDraw.Draw(img)
    font = _fit_font(draw, text, w * 0.88, h * 0.76)
    _draw_centred(draw, text, font, w / 2.0, h / 2.0, (255, 255, 255))
    return np.asarray(img, dtype=np.uint8).copy()


def sign_height(n_rows: int) -> float:
    """Height in metres of a sign with ``n_rows`` rows."""
    return min(0.10 + 0.08 * n_rows, SIGN_MAX_HEIGHT)


def _arrow_polygon(arrow: str, x0: float, y0: float, size: float) -> list[tuple[float, float]]:
    """A filled block arrow inside the square (x0, y0, size), pointing right, then rotated."""
    # Arrow pointing +x in unit coordinates (0..1), y down.
    pts = [(0.0, 0.36), (0.55, 0.36), (0.55, 0.08), (1.0, 0.5), (0.55, 0.92), (0.55, 0.64), (0.0, 0.64)]
    angle = {"right": 0.0, "forward": -math.pi / 2, "left": math.pi, "backwards": math.pi / 2}[arrow]
    c, s = math.cos(angle), math.sin(angle)
    out = []
    for px, py in pts:
        dx, dy = px - 0.5, py - 0.5
        rx, ry = c * dx - s * dy, s * dx + c * dy
        out.append((x0 + (rx + 0.5) * size, y0 + (ry + 0.5) * size))
    return out


def sign_texture(rows: Sequence[SignRow]) -> np.ndarray:
    """A directional sign: one filled arrow glyph plus text per row, black on white, green border.

    Args:
        rows: the sign's rows, top first.

    Returns:
        H x 450 x 3 uint8 RGB image, H = :func:`sign_height` * 1000.
    """
    if not rows:
        raise TextureError("sign_texture: a sign needs at least one row")
    w = int(SIGN_WIDTH * PX_PER_M)
    h = int(round(sign_height(len(rows)) * PX_PER_M))
    img = Image.new("RGB", (w, h), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    draw.rectangle([0, 0, w - 1, h - 1], outline=SIGN_BORDER, width=10)
    band = (h - 100) / len(rows)
    for i, row in enumerate(rows):
        if row.arrow not in ("left", "right", "forward", "backwards"):
            raise TextureError(f"sign_texture: unknown arrow {row.arrow!r}")
        top = 50 + i * band
        size = min(60.0, band * 0.75)
        cy = top + band / 2.0
        draw.polygon(_arrow_polygon(row.arrow, 24 + (60 - size) / 2, cy - size / 2, size), fill=(0, 0, 0))
        if row.text:
            font = _fit_font(draw, row.text, w - 100 - 20, band * 0.6)
            x0, y0, x1, y1 = draw.textbbox((0, 0), row.text, font=font)
            draw.text((100 - x0, cy - (y0 + y1) / 2.0), row.text, font=font, fill=(0, 0, 0))
    return np.asarray(img, dtype=np.uint8).copy()


def _wrap(draw: ImageDraw.ImageDraw, text: str, max_w: float, max_h: float) -> tuple[list[str], ImageFont.FreeTypeFont]:
    """Split ``text`` into lines and pick the largest font so the block fits max_w x max_h."""
    words = text.split()
    best: tuple[int, list[str]] = (0, [text])
    for n_lines in range(1, max(len(words), 1) + 1):
        per = math.ceil(len(words) / n_lines)
        lines = [" ".join(words[i:i + per]) for i in range(0, len(words), per)]
        size = int(max_h / (len(lines) * 1.25))
        while size > 4:
            font = _font(size)
            widths = [draw.textbbox((0, 0), ln, font=font)[2] for ln in lines]
            if max(widths) <= max_w:
                break
            size = int(size * 0.93)
        if size > best[0]:
            best = (size, lines)
    return best[1], _font(best[0])


def poster_texture(text: str, size: tuple[float, float] = (0.45, 0.35)) -> np.ndarray:
    """A colourful distractor poster with black text.

    Args:
        text: poster text (may hold digits, like "Flu clinic 3-5 pm").
        size: (width, height) metres.

    Returns:
        H x W x 3 uint8 RGB image at 1000 px/m.
    """
    if size[0] <= 0 or size[1] <= 0:
        raise TextureError(f"poster_texture: bad size {size!r}")
    w, h = int(size[0] * PX_PER_M), int(size[1] * PX_PER_M)
    idx = hashlib.sha1(text.encode()).digest()[0] % len(POSTER_COLOURS)
    img = Image.new("RGB", (w, h), POSTER_COLOURS[idx])
    draw = ImageDraw.Draw(img)
    draw.rectangle([12, 12, w - 13, h - 13], outline=(0, 0, 0), width=6)
    if text.strip():
        lines, font = _wrap(draw, text, w * 0.82, h * 0.72)
        line_h = font.size * 1.25
        y = h / 2.0 - line_h * (len(lines) - 1) / 2.0
        for ln in lines:
            _draw_centred(draw, ln, font, w / 2.0, y, (0, 0, 0))
            y += line_h
    return np.asarray(img, dtype=np.uint8).copy()


def button_panel_texture() -> np.ndarray:
    """An elevator call-button panel: steel plate with an up and a down button, 0.12 x 0.25 m.

    Returns:
        250 x 120 x 3 uint8 RGB image.
    """
    w, h = int(BUTTON_PANEL_SIZE[0] * PX_PER_M), int(BUTTON_PANEL_SIZE[1] * PX_PER_M)
    img = Image.new("RGB", (w, h), (150, 155, 160))
    draw = ImageDraw.Draw(img)
    draw.rectangle([0, 0, w - 1, h - 1], outline=(90, 95, 100), width=5)
    for cy, up in ((h * 0.32, True), (h * 0.68, False)):
        cx, r = w / 2.0, 34
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=(240, 240, 240))
        draw.ellipse([cx - r + 7, cy - r + 7, cx + r - 7, cy + r - 7], fill=(40, 40, 45))
        t = 15
        tri = [(cx - t, cy + t * 0.6), (cx + t, cy + t * 0.6), (cx, cy - t * 0.9)] if up else \
              [(cx - t, cy - t * 0.6), (cx + t, cy - t * 0.6), (cx, cy + t * 0.9)]
        draw.polygon(tri, fill=(255, 255, 255))
    return np.asarray(img, dtype=np.uint8).copy()


def save_texture(image: np.ndarray, path: Path | str) -> Path:
    """Write an RGB texture for ``pybullet.loadTexture`` (lossless; its format from the suffix).

    A ``.bmp`` (what the world writes) is stored uncompressed: about 6x cheaper to write and 2x to
    load than a PNG, the same pixels. Any other suffix is written by Pillow (PNG for ``.png``).

    Args:
        image: HxWx3 uint8.
        path: file to write.

    Returns:
        The path written.
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise TextureError(f"save_texture: need an HxWx3 uint8 image, got {image.shape} {image.dtype}")
    path = Path(path)
    if path.suffix.lower() == ".bmp":
        if not cv2.imwrite(str(path), np.ascontiguousarray(image[:, :, ::-1])):
            raise TextureError(f"save_texture: could not write {path}")
    else:
        Image.fromarray(image).save(path)
    return path


def write_quad_obj(path: Path | str, width: float, height: float) -> Path:
    """Write a textured quad mesh (two triangles with UVs) as a Wavefront OBJ.

    The quad lies in the local y-z plane, centred on the origin, its front face towards +x. Seen
    from +x, texture u grows to the viewer's right (local +y) and v grows upward (local +z), so a
    texture reads left to right, upright, from the front.

    Args:
        path: file to write.
        width: metres along local y.
        height: metres along local z.

    Returns:
        The path written.
    """
    if width <= 0 or height <= 0:
        raise TextureError(f"write_quad_obj: width and height must be positive, got {width} x {height}")
    w, h = width / 2.0, height / 2.0
    text = (
        "# reasonnav textured quad, front face +x\n"
        f"v 0 {-w:.6f} {-h:.6f}\nv 0 {w:.6f} {-h:.6f}\nv 0 {w:.6f} {h:.6f}\nv 0 {-w:.6f} {h:.6f}\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "vn 1 0 0\n"
        "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    path = Path(path)
    path.write_text(text)
    return path
