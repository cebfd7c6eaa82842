"""The sign subtree in a hall with four signs, one on each wall, each facing the centre."""

from pathlib import Path

import py_trees
import yaml
from py_trees.common import Status

from reasonnav.behaviors.scan360 import Scan360
from reasonnav.perception.landmarks import CARDINALS
from reasonnav.skills.sign import create_sign_subtree
from reasonnav.trees.harness import SimHarness

# Sign facing -> (position, expected bins of its "left" and "right" rows).
SIGNS = {
    "faces_south": ((5.0, 9.85), -90.0, "West", "East"),
    "faces_north": ((5.0, 0.15), 90.0, "East", "West"),
    "faces_east": ((0.15, 5.0), 0.0, "South", "North"),
    "faces_west": ((9.85, 5.0), 180.0, "North", "South"),
}


def _hall(tmp_path: Path) -> Path:
    signs = []
    for i, (sid, (pos, facing, _, _)) in enumerate(SIGNS.items()):
        signs.append({"id": sid, "pos": list(pos), "facing": facing,
                      "rows": [{"arrow": "left", "text": f"{i + 1}01-{i + 1}09"},
                               {"arrow": "right", "text": f"{i + 5}01-{i + 5}09"}]})
    plan = {"name": "sign_hall", "floors": [{"level": 1, "corridors": [{"id": "H", "rect": [0.0, 0.0, 10.0, 10.0]}],
                                             "signs": signs}],
            "start": {"floor": 1, "x": 5.0, "y": 5.0, "yaw": 0.0}}
    path = tmp_path / "sign_hall.yaml"
    path.write_text(yaml.safe_dump(plan))
    return path


def test_sign_subtree_bins_rows_by_the_signs_facing(tmp_path: Path):
    h = SimHarness(str(_hall(tmp_path)))
    try:
        assert h.run(Scan360(steps=4, dwell=0.6), max_time=25.0) == Status.SUCCESS
        for i, (sid, (pos, _, left_bin, right_bin)) in enumerate(SIGNS.items()):
            sign = h.nearest("sign", pos, 1.2)
            assert sign is not None, (sid, [(lm.id, lm.xy) for lm in h.bank.objects()])
            tree = create_sign_subtree(h.config)
            status = h.run(tree, max_time=40.0, landmark=sign.id)
            print(sid, py_trees.display.unicode_tree(tree, show_status=True))
            assert status == Status.SUCCESS, sid
            d = h.bank.get(sign.id).info["directions"]
            assert set(d) == set(CARDINALS)
            assert d[left_bin] == [f"{i + 1}01-{i + 1}09"], (sid, d)
            assert d[right_bin] == [f"{i + 5}01-{i + 5}09"], (sid, d)
            h.bank.mark_visited(sign.id)
    finally:
        h.close()
