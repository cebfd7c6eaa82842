"""Blackboard keys shared by the leaves, skills and the root (one place, so names never drift).

Every key lives under the ``/reasonnav`` namespace. Values:

* ``goal``: what the user asked for (``"3027"``, ``"Dr. Lee"``) or None before the task is known.
* ``goal_room``: the room number being searched (None while only a staff name is known).
* ``goal_reached``: True once the goal room's label was read.
* ``landmark``: id of the landmark the current skill works on (the decider's choice).
* ``landmark_xy``: (x, y) of that landmark when chosen (frontiers are re-extracted and change ids).
* ``label_id``: id of the ``room_label`` found near the current door.
* ``interaction``: the chosen interaction type (1, 2 or 3, paper appendix prompt 4).
* ``question``: the question text the robot asks.
* ``heard``: the transcript of the last reply ("" for no answer).
* ``conversation``: the ``Robot: ...`` / ``Person: ...`` transcript of the last exchange, one line each.
* ``floor``: the floor the robot believes it is on.
* ``target_floor``: the floor the goal room is on, when known.
* ``skill``: name of the skill running now (for progress lines).
* ``decisions``: number of decisions made so far.
"""

from __future__ import annotations

NAMESPACE = "/reasonnav"

GOAL = "goal"
GOAL_ROOM = "goal_room"
GOAL_REACHED = "goal_reached"
LANDMARK = "landmark"
LANDMARK_XY = "landmark_xy"
LABEL_ID = "label_id"
INTERACTION = "interaction"
QUESTION = "question"
HEARD = "heard"
CONVERSATION = "conversation"
FLOOR = "floor"
TARGET_FLOOR = "target_floor"
SKILL = "skill"
DECISIONS = "decisions"

ALL_KEYS: tuple[str, ...] = (
    GOAL,
    GOAL_ROOM,
    GOAL_REACHED,
    LANDMARK,
    LANDMARK_XY,
    LABEL_ID,
    INTERACTION,
    QUESTION,
    HEARD,
    CONVERSATION,
    FLOOR,
    TARGET_FLOOR,
    SKILL,
    DECISIONS,
)


def target_text(goal: str | None, goal_room: str | None) -> str:
    """The target as the prompts name it: ``"Room 3027"``, or the staff name while the room is unknown."""
    if goal_room:
        return f"Room {goal_room}"
    return goal or "None"
