"""Directory skill: look a staff name up in the building's staff directory (the paper's "queryable website").

The directory is a landmark the decision node chooses like any other (category ``directory``, put
into the memory bank at the episode start when the goal is a name). Its subtree is one leaf,
:class:`LookUpDirectory`, that runs on the robot clock: the query takes the directory's modelled
latency, then the room it gives becomes ``goal_room`` (and ``target_floor``), and the landmark
gets a note saying what was learned. It is logged (``directory`` record) and timed like any skill.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.base import RobotBehaviour
from reasonnav.behaviors.update_goal import floor_of_room

DIRECTORY = "directory"
"""Landmark category of the staff directory."""


class LookUpDirectory(RobotBehaviour):
    """Query the staff directory for the goal's name; SUCCESS with ``goal_room`` written.

    ``setup(directory=...)`` takes an object with ``lookup(name) -> room | None`` and a ``latency``
    (robot seconds), e.g. :class:`reasonnav.sim.directory.StaffDirectory`. FAILURE when the goal is
    not a name, or the directory does not list it (a note on the landmark says so).

    Args:
        name: node name.
    """

    READS = (keys.GOAL, keys.GOAL_ROOM, keys.LANDMARK)
    WRITES = (keys.GOAL_ROOM, keys.TARGET_FLOOR)
    NEEDS = ("robot",)

    def __init__(self, name: str = "LookUpDirectory") -> None:
        super().__init__(name=name)
        self.directory: Any = None
        self._ready_at: float | None = None
        self._query = ""

    def setup(self, **kwargs: Any) -> None:
        """Take the directory from ``kwargs`` (besides the robot).

        Every tree has this skill, so an agent without a directory (a robot with no web access) sets
        up, and the leaf fails with a reason if it is ever run.
        """
        super().setup(**kwargs)
        self.directory = kwargs.get("directory")

    def initialise(self) -> None:
        """Start the query: its answer is ready after the directory's latency on the robot clock."""
        self._query = str(self.read(keys.GOAL) or "")
        self._ready_at = self.now() + float(getattr(self.directory, "latency", 0.0) or 0.0)

    def update(self) -> Status:
        """Poll the query; write the room when it is ready."""
        if self.directory is None:
            return self.fail("no staff directory was given to this agent (setup(directory=...))")
        if not self._query:
            return self.fail("no name to look up in the directory")
        if self._ready_at is None or self.now() < self._ready_at:
            self.feedback_message = f"looking up {self._query!r}"
            return Status.RUNNING
        room = self.directory.lookup(self._query)
        self.log.write("directory", name=self._query, room=room, latency=float(getattr(self.directory, "latency", 0.0)))
        landmark = self.read(keys.LANDMARK)
        department_of = getattr(self.directory, "department", None)
        dept = department_of(room) if (room and callable(department_of)) else None
        if room:
            note = f"{self._query} is in room {room}" + (f", department {dept}." if dept else ".")
        else:
            note = f"{self._query} is not in the staff directory."
        if self.bank is not None and landmark is not None:
            try:
                self.bank.attach(landmark, note=note)
            except KeyError:
                pass
        if not room:
            return self.fail(f"{self._query!r} is not in the staff directory")
        self.bb.set(keys.GOAL_ROOM, room)
        self.bb.set(keys.TARGET_FLOOR, floor_of_room(room))
        self.feedback_message = note
        return Status.SUCCESS


def create_directory_subtree(config: object) -> py_trees.behaviour.Behaviour:
    """The directory skill: one lookup on the robot clock (no driving: the directory is a web page).

    Args:
        config: a TreeConfig (unused; the directory carries its own latency).
    """
    return py_trees.composites.Sequence(name="Directory skill", memory=True, children=[LookUpDirectory()])
