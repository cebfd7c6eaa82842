"""The goal-likelihood map (vlm/belief.py): evidence moves it, flatness, mass, drawing."""

from __future__ import annotations

import numpy as np
import pytest

from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.cues import Evidence, cone_field, dip_field, gaussian_field


def test_a_flat_belief_is_flat_and_evidence_concentrates_it():
    b = BeliefMap((0.0, 0.0, 40.0, 20.0), cell=1.0)
    assert b.shape == (20, 40)
    assert b.flatness() == pytest.approx(1.0)
    assert b.is_flat()
    moved = b.add(Evidence("test", "spot", 1.0, "a spot", field=gaussian_field((30.0, 10.0), 3.0)))
    assert moved > 0.1
    assert not b.is_flat()
    px, py = b.peak()
    assert abs(px - 30.0) <= 1.0 and abs(py - 10.0) <= 1.0
    assert b.mass_near((30.0, 10.0), 5.0) > b.mass_near((5.0, 10.0), 5.0) * 3
    assert b.expected_distance((30.0, 10.0)) < b.expected_distance((5.0, 10.0))
    assert b.probability().sum() == pytest.approx(1.0)
    assert [c.cue for c in b.moved_by()] == ["test"]


def test_trust_scales_how_far_evidence_moves_the_belief():
    strong, weak = BeliefMap((0, 0, 40, 20)), BeliefMap((0, 0, 40, 20))
    f = cone_field((20.0, 10.0), 0.0, 0.6)
    assert strong.add(Evidence("sign", "sign", 0.9, "", field=f)) > weak.add(Evidence("note", "note", 0.3, "", field=f))


def test_a_sign_outranks_a_contradicting_note():
    b = BeliefMap((-30, -30, 30, 30))
    b.add(Evidence("sign", "sign", 0.9, "north", field=cone_field((0.0, 0.0), np.pi / 2, 0.6)))
    b.add(Evidence("note", "note", 0.5, "south", field=cone_field((0.0, 0.0), -np.pi / 2, 1.0)))
    assert b.mass_near((0.0, 20.0), 8.0) > b.mass_near((0.0, -20.0), 8.0)


def test_evidence_without_a_field_or_trust_does_not_move_it():
    b = BeliefMap((0, 0, 10, 10))
    assert b.add(Evidence("x", "informative", 1.0, "")) == 0.0
    assert b.add(Evidence("x", "spot", 0.0, "", field=gaussian_field((5, 5), 1.0))) == 0.0
    assert b.contributions == []


def test_a_bad_field_is_a_clear_error():
    b = BeliefMap((0, 0, 10, 10))
    with pytest.raises(ValueError, match="cue 'bad'"):
        b.add(Evidence("bad", "spot", 1.0, "", field=lambda xs, ys: np.zeros(3)))
    with pytest.raises(ValueError, match="empty bounds"):
        BeliefMap((0, 0, 0, 10))


def test_dips_lower_the_belief_round_points():
    b = BeliefMap((0, 0, 20, 20))
    b.add(Evidence("visited", "visited", 1.0, "", field=dip_field([(5.0, 5.0)], 2.0)))
    assert b.value_at((5.0, 5.0)) < b.value_at((15.0, 15.0))
    assert b.value_at((100.0, 100.0)) == 0.0


def test_for_snapshot_covers_the_map_and_the_landmarks_with_a_margin():
    grid = OccupancyGrid(data=np.zeros((100, 200), np.int8), resolution=0.1, origin=(-5.0, -5.0))
    lms = [Landmark("door_1", DOOR, (30.0, 2.0, 0.0))]
    b = BeliefMap.for_snapshot(lms, Pose2D(0.0, 0.0), grid, margin=10.0)
    assert b.origin == (-15.0, -15.0)
    assert b.xs.max() > 39.0 and b.ys.max() > 14.0
    # A huge extent grows the cell instead of the grid.
    big = BeliefMap((0, 0, 2000, 2000), cell=1.0, max_cells=10000)
    assert big.xs.size <= 10000 and big.cell >= 20.0


def test_draw_tints_where_the_belief_is_high():
    b = BeliefMap((0, 0, 20, 20))
    b.add(Evidence("t", "spot", 1.0, "", field=gaussian_field((15.0, 15.0), 2.0)))
    img = np.full((200, 200, 3), 255, np.uint8)

    def to_px(xy):  # North up: 10 px per metre
        return (xy[0] * 10.0, 200.0 - xy[1] * 10.0)

    out = b.draw(img, to_px)
    assert out.shape == img.shape and (img == 255).all()  # a copy
    assert (out[50, 150] != 255).any()  # (15, 15) m
    assert (out[180, 20] == 255).all()  # (2, 2) m: below the flat level, untouched


def test_the_belief_is_drawn_into_the_decision_picture_where_it_is_high():
    from reasonnav.perception.landmarks import FRONTIER, Snapshot
    from reasonnav.perception.map_image import render_decision_map, world_to_image
    from reasonnav.vlm.belief import draw_on_decision_map

    data = np.full((200, 400), -1, np.int8)
    data[80:120, :] = 0  # a corridor along x, 20 m x 2 m
    grid = OccupancyGrid(data=data, resolution=0.05, origin=(0.0, 0.0))
    snap = Snapshot([Landmark("frontier_e", FRONTIER, (18.0, 5.0, 0.0))], robot=Pose2D(2.0, 5.0))
    img = render_decision_map(grid, snap, size=384)
    b = BeliefMap.for_snapshot(snap.landmarks, snap.robot, grid)
    b.add(Evidence("t", "spot", 1.0, "", field=gaussian_field((16.0, 5.0), 1.5)))
    out = draw_on_decision_map(img, b, grid, snap)
    u, v = world_to_image(grid, snap, (16.0, 5.0), size=384)
    u2, v2 = world_to_image(grid, snap, (2.0, 5.0), size=384)
    changed = np.abs(out.astype(int) - img.astype(int)).sum(axis=2)
    assert changed[int(v), int(u)] > 30
    assert changed[int(v2), int(u2) + 3] == 0


def test_draw_on_a_north_up_picture_tints_the_cells_a_per_pixel_lookup_gives():
    b = BeliefMap((-3.0, -2.0, 17.0, 11.0), cell=0.7)
    b.add(Evidence("t", "spot", 1.0, "", field=gaussian_field((9.0, 4.0), 3.0)))
    img = np.random.default_rng(1).integers(0, 256, (90, 130, 3), dtype=np.uint8)

    def to_px(xy):  # North up, 6.5 px per metre, offset
        return (xy[0] * 6.5 + 11.0, 80.0 - xy[1] * 6.5)

    out = b.draw(img, to_px, alpha=0.5)
    p = b.probability()
    strength = np.clip(np.log(np.maximum(p * p.size, 1e-12)) / 2.0, 0.0, 1.0)
    ref = img.copy()
    for v in range(img.shape[0]):
        for u in range(img.shape[1]):
            x, y = (u + 0.5 - 11.0) / 6.5, (80.0 - (v + 0.5)) / 6.5
            c, r = int(np.floor((x + 3.0) / 0.7)), int(np.floor((y + 2.0) / 0.7))
            if 0 <= r < b.shape[0] and 0 <= c < b.shape[1] and strength[r, c] > 0:
                a = 0.5 * strength[r, c]
                ref[v, u] = (img[v, u].astype(float) * (1.0 - a) + np.array([255.0, 120.0, 0.0]) * a).astype(np.uint8)
    # The same pixels as a per-pixel lookup, up to a cell boundary rounded the other way.
    assert np.mean(np.any(out != ref, axis=2)) < 0.01
    assert (out != img).any()
