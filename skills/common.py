"""Pieces shared by the skill subtrees."""

from __future__ import annotations

import py_trees

from reasonnav.behaviors.approach import Approach
from reasonnav.behaviors.pan_tilt import PanTilt
from reasonnav.behaviors.recovery import create_recovery, spin_recovery


def approach_with_recovery(config: object, standoff: float, tolerance: float | None = None,
                           name: str = "Approach") -> py_trees.behaviour.Behaviour:
    """Approach the chosen landmark, retried after a recovery spin (``config.nav_retries`` times)."""
    return create_recovery(
        Approach(name=name, standoff=standoff, tolerance=tolerance),
        spin_recovery(),
        retries=int(config.nav_retries),  # type: ignore[attr-defined]
    )


def head_home(name: str = "Head home") -> py_trees.behaviour.Behaviour:
    """Return the head to straight ahead; never fails the skill."""
    return py_trees.decorators.FailureIsSuccess(name=f"{name} (best effort)", child=PanTilt(name=name))



def _deepest_failure(root: py_trees.behaviour.Behaviour) -> str:
    """``"leaf: message"`` of the last failed leaf under ``root`` with a message ("" if none)."""
    reason = ""
    for node in root.iterate():
        if node.status == py_trees.common.Status.FAILURE and not node.children and node.feedback_message:
            reason = f"{node.name}: {node.feedback_message}"
    return reason


class NoteSkillFailure(py_trees.behaviour.Behaviour):
    """Keep the reason ``skill`` failed; always SUCCESS.

    It is read on the clean-up's first tick, before the selector invalidates the failed steps.

    Args:
        skill: the failed steps.
    """

    def __init__(self, skill: py_trees.behaviour.Behaviour) -> None:
        super().__init__(name=f"Why {skill.name} failed")
        self.skill = skill
        self.reason = ""

    def update(self) -> py_trees.common.Status:
        """Read the reason."""
        self.reason = _deepest_failure(self.skill) or f"{self.skill.name} failed"
        self.feedback_message = self.reason
        return py_trees.common.Status.SUCCESS


class SkillFailed(py_trees.behaviour.Behaviour):
    """FAILURE with the noted reason, after the clean-up ran.

    The decision loop's ``Record failure`` reads the last failed leaf's message: this node is that
    leaf, so a clean-up step's own failure (a head that did not get home) never hides the reason.

    Args:
        note: the node that noted the reason.
    """

    def __init__(self, note: NoteSkillFailure, name: str = "Skill failed") -> None:
        super().__init__(name=name)
        self.note = note

    def update(self) -> py_trees.common.Status:
        """Fail with the reason."""
        self.feedback_message = self.note.reason or "failed"
        return py_trees.common.Status.FAILURE


def head_home_on_failure(steps: py_trees.composites.Sequence, name: str) -> py_trees.behaviour.Behaviour:
    """``Selector(steps, Sequence(note why, head home (best effort), SkillFailed))``.

    A skill that fails half-way with the camera turned toward a plate (the label search pattern,
    a head pointed at a sign or label) brings the head home before failing, so the next skill does
    not start with the camera looking sideways.

    Args:
        steps: the skill's sequence.
        name: the skill's name (the selector's).
    """
    note = NoteSkillFailure(steps)
    after = py_trees.composites.Sequence(
        name="After a failure", memory=True,
        children=[note, head_home(name="Head home after a failure"), SkillFailed(note, name=f"{name} failed")],
    )
    return py_trees.composites.Selector(name=name, memory=True, children=[steps, after])
