"""The cue registry: built-in cue models, a user's cue added without touching the others."""

from __future__ import annotations

import pytest

from reasonnav.perception.landmarks import DOOR, FRONTIER, Landmark, Snapshot
from reasonnav.types import Pose2D
from reasonnav.vlm.cues import (
    Cue,
    CueContext,
    Evidence,
    default_cues,
    gaussian_field,
    register_cue,
    registered_cues,
    unregister_cue,
)
from reasonnav.vlm.reasoner import SymbolicReasoner

BUILTIN = {"sign", "department", "directory", "floor", "gradient", "note", "series", "visited"}


def test_builtin_cues_are_registered_with_trust_weights():
    cues = registered_cues()
    assert BUILTIN <= set(cues)
    trust = {c.name: c.trust for c in default_cues()}
    # A sign outranks a person's note (a note can be a lie).
    assert trust["sign"] > trust["note"]
    assert trust["floor"] == 1.0
    assert {c.name: c.trust for c in default_cues({"note": 0.1})}["note"] == 0.1


def test_bad_registry_use_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown cue"):
        default_cues({"nonsense": 0.5})
    with pytest.raises(TypeError, match="not a Cue"):
        register_cue(dict)  # type: ignore[arg-type]


def test_a_users_cue_joins_the_belief_and_the_reasoning():
    @register_cue
    class ExitSignCue(Cue):
        """A made-up cue: the goal is near the far end of the corridor (x = 30)."""

        name = "far_end"
        default_trust = 0.7

        def observe(self, ctx: CueContext) -> list[Evidence]:
            return [self.evidence("hint", "the far end", field=gaussian_field((30.0, 0.0), 3.0))]

    try:
        assert "far_end" in registered_cues()
        lms = [Landmark("door_a", DOOR, (3.0, 1.0, 0.0)), Landmark("frontier_f", FRONTIER, (28.0, 0.0, 0.0))]
        d = SymbolicReasoner().choose("Room 3027", Snapshot(lms, robot=Pose2D(0.0, 0.0), floor=3))
        assert "far_end" in d.cues
        assert d.belief is not None and d.belief.mass_near((30.0, 0.0), 5.0) > 0.1
        assert "far_end (trust 0.7" in d.reasoning and d.reasoning.endswith(f"[{d.index}]")
    finally:
        unregister_cue("far_end")
    assert "far_end" not in registered_cues()
    assert "far_end" not in {c.name for c in SymbolicReasoner().cues}
