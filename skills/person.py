"""Person skill (asking for directions, paper Sec. 3.2 and appendix Human Interaction Details).

Approach the person, choose the interaction (prompt 4), say the paper's question, listen, then
either write a note in cardinal directions (prompt 5) or, for a directory answer, update the goal.
"""

from __future__ import annotations

import operator

import py_trees

from reasonnav.behaviors import keys
from reasonnav.behaviors.choose_interaction import ChooseInteraction
from reasonnav.behaviors.listen import Listen
from reasonnav.behaviors.speak import Speak
from reasonnav.behaviors.update_goal import UpdateGoal
from reasonnav.behaviors.write_note import WriteNote
from reasonnav.skills.common import approach_with_recovery, head_home


def record_answer_subtree() -> py_trees.behaviour.Behaviour:
    """Directory / task answers (interaction 1 or 3) update the goal; otherwise write a note."""
    is_directions = py_trees.behaviours.CheckBlackboardVariableValue(
        name="Asked for directions?",
        check=py_trees.common.ComparisonExpression(
            variable=f"{keys.NAMESPACE}/{keys.INTERACTION}", value=2, operator=operator.eq
        ),
    )
    return py_trees.composites.Selector(
        name="Record answer",
        memory=True,
        children=[
            py_trees.composites.Sequence(
                name="Directions -> note", memory=True, children=[is_directions, WriteNote()]
            ),
            UpdateGoal(),
            WriteNote(name="WriteNote (fallback)"),
        ],
    )


def create_person_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """Sequence: Approach, head straight, ChooseInteraction, Speak, Listen, record the answer.

    Args:
        config: a TreeConfig.
    """
    return py_trees.composites.Sequence(
        name="Person skill",
        memory=True,
        children=[
            approach_with_recovery(config, standoff=config.person_standoff, name="Approach person"),  # type: ignore[attr-defined]
            head_home(),
            ChooseInteraction(),
            Speak(name="Ask"),
            Listen(),
            record_answer_subtree(),
        ],
    )
