import math

import pytest
from py_trees.common import Status

from reasonnav.behaviors.approach_closer import ApproachCloser
from reasonnav.behaviors.read_sign import ReadSign, rows_to_cardinals
from reasonnav.perception.landmarks import CARDINALS
from reasonnav.trees.harness import SimHarness

ROWS = {"left": ["L"], "right": ["R"], "forward": ["F"], "backwards": ["B"]}


@pytest.mark.parametrize(
    ("normal_deg", "expected"),
    [
        # Sign faces south: the reader looks north; left = West, right = East.
        (-90.0, {"North": ["F"], "West": ["L"], "East": ["R"], "South": ["B"]}),
        # Faces north: reader looks south; left = East.
        (90.0, {"South": ["F"], "East": ["L"], "West": ["R"], "North": ["B"]}),
        # Faces east: reader looks west; left = South.
        (0.0, {"West": ["F"], "South": ["L"], "North": ["R"], "East": ["B"]}),
        # Faces west: reader looks east; left = North.
        (180.0, {"East": ["F"], "North": ["L"], "South": ["R"], "West": ["B"]}),
        # Faces south-west: reader looks north-east; left = North-West.
        (-135.0, {"North-East": ["F"], "North-West": ["L"], "South-East": ["R"], "South-West": ["B"]}),
    ],
)
def test_rows_to_cardinals(normal_deg, expected):
    out = rows_to_cardinals(ROWS, math.radians(normal_deg))
    assert set(out) == set(CARDINALS)
    for k in CARDINALS:
        assert out[k] == expected.get(k, []), k


def test_rows_to_cardinals_rejects_bad_direction():
    with pytest.raises(ValueError, match="sign row direction"):
        rows_to_cardinals({"up": ["x"]}, 0.0)


def test_read_sign_in_the_small_world():
    # Sign S1 at (5.75, 2.25) faces south: 101-102 to the left (West), 103-104 to the right (East).
    h = SimHarness("small", start=(5.75, 0.8, 90.0))
    try:
        h.look(1.5)
        sign = h.nearest("sign", (5.75, 2.25), 1.0)
        assert sign is not None, [lm.id for lm in h.bank.objects()]
        closer = ApproachCloser(landmark_key="landmark", fallback_key=None, distance=1.5)
        assert h.run(closer, max_time=15.0, landmark=sign.id) == Status.SUCCESS
        leaf = ReadSign()
        assert h.run(leaf, max_time=20.0) == Status.SUCCESS
        print(h.runner.ascii())
        d = h.bank.get(sign.id).info["directions"]
        assert set(d) == set(CARDINALS)
        assert d["West"] == ["101-102"] and d["East"] == ["103-104"]
        assert not any(d[c] for c in CARDINALS if c not in ("West", "East"))
    finally:
        h.close()
