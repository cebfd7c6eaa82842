"""Decision-map index labels: no overlaps, leader lines, visited in the legend, read back by the project's OCR."""

from __future__ import annotations

import numpy as np
import pytest

from reasonnav.behaviors.choose_landmark import thin_frontiers
from reasonnav.perception.frontiers import Frontier
from reasonnav.perception.map_image import (
    LEADER_RGB,
    VISITED_RGB,
    _legend_rows,
    decision_map_labels,
    index_legibility,
    render_decision_map,
    world_to_image,
)
from reasonnav.vlm.bench import random_bank


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


@pytest.mark.parametrize("n", [20, 40, 100])
def test_labels_overlap_neither_each_other_nor_symbols(n: int) -> None:
    snap, grid = random_bank(n, seed=1)
    img, labels = decision_map_labels(grid, snap, size=768)
    assert [lab.index for lab in labels] == list(range(n))
    r = 768 // 90
    symbols = []
    for lm in snap.landmarks:
        u, v = world_to_image(grid, snap, lm.xy)
        symbols.append((int(u) - r, int(v) - r, int(u) + r, int(v) + r))
    for i, a in enumerate(labels):
        assert 0 <= a.box[0] < a.box[2] <= 768 and 0 <= a.box[1] < a.box[3] <= 768
        for b in labels[i + 1 :]:
            assert not _overlap(a.box, b.box), (a, b)
        for s in symbols:
            assert not _overlap(a.box, s), (a, s)
    far = [lab for lab in labels if lab.leader]
    if n == 100:
        assert far  # crowded: some labels moved away with a leader line
        lab = far[0]
        mid = ((lab.anchor[0] + lab.box[0]) // 2, (lab.anchor[1] + lab.box[1]) // 2)
        patch = img[mid[1] - 12 : mid[1] + 13, mid[0] - 12 : mid[0] + 13].reshape(-1, 3).astype(int)
        assert (np.abs(patch - np.array(LEADER_RGB)).sum(axis=1) < 60).any()


def test_legend_names_visited() -> None:
    snap, grid = random_bank(20, seed=0)
    assert any(lm.visited for lm in snap.landmarks)
    rows = _legend_rows(snap)
    assert rows[-1][0] == "visited (any kind)" and rows[-1][2] == VISITED_RGB and rows[-1][3] is False
    for lm in snap.landmarks:
        lm.visited = False
    assert all(not t.startswith("visited") for t, *_ in _legend_rows(snap))
    render_decision_map(grid, snap)  # draws without a visited row


def test_ocr_reads_back_the_indices_of_a_40_landmark_map() -> None:
    snap, grid = random_bank(40, seed=0)
    img, labels = decision_map_labels(grid, snap, size=768)
    ok, total = index_legibility(img, labels)
    assert total == 40 and ok / total >= 0.95, f"{ok}/{total}"


@pytest.mark.slow
def test_ocr_reads_back_the_indices_of_100_landmark_maps() -> None:
    ok = total = 0
    for seed in range(3):
        snap, grid = random_bank(100, seed=seed)
        a, b = index_legibility(*decision_map_labels(grid, snap, size=768))
        ok, total = ok + a, total + b
    assert ok / total >= 0.90, f"{ok}/{total}"


def test_thin_frontiers_keeps_the_longest_of_a_cluster() -> None:
    pts = np.zeros((2, 2))
    fronts = [Frontier((0.0, 0.0), 0.8, pts), Frontier((0.5, 0.0), 3.0, pts), Frontier((5.0, 0.0), 1.2, pts),
              Frontier((5.0, 1.5), 1.0, pts)]
    assert thin_frontiers(fronts, 2.0) == [(0.5, 0.0), (5.0, 0.0)]
    assert len(thin_frontiers(fronts, 0.1)) == 4
