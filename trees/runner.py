"""TreeRunner: tick a tree against a robot, advancing the robot clock between ticks.

Used by the episode runner and the tree-level tests. While a backend call whose modelled
latency has elapsed is still computing, the simulated clock is held (the runner waits for the
call instead of stepping the world), so durations do not depend on the host's speed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Status

from reasonnav.behaviors.backend_call import CallTracker
from reasonnav.eplog import EpisodeLog


def tick_tree(tree: py_trees.trees.BehaviourTree) -> None:
    """:meth:`py_trees.trees.BehaviourTree.tick`, without walking the whole tree when nothing needs it.

    ``BehaviourTree.tick`` iterates every node after each tick for "full" visitors even when there are
    none; with every skill subtree built that walk costs about as much as the tick itself. Handlers
    and visitors behave exactly as in ``tick``.
    """
    if any(v.full for v in tree.visitors):
        tree.tick()
        return
    for handler in tree.pre_tick_handlers:
        handler(tree)
    for visitor in tree.visitors:
        visitor.initialise()
    for node in tree.root.tick():
        for visitor in tree.visitors:
            node.visit(visitor)
    for visitor in tree.visitors:
        visitor.finalise()
    for handler in tree.post_tick_handlers:
        handler(tree)
    tree.count += 1


class TreeRunner:
    """Own a :class:`py_trees.trees.BehaviourTree` and the loop that ticks it.

    Args:
        root: the tree's root.
        robot: a Robot.
        tick: robot seconds per tick (the world advances this much after each tick).
        log: episode log (in memory when None).
        **shared: more shared objects for ``setup`` (bank, backend, fallback, stream, config ...).
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, robot: Any, tick: float = 0.1,
                 log: EpisodeLog | None = None, **shared: Any) -> None:
        self.root = root
        self.robot = robot
        self.tick_s = tick
        self.calls = CallTracker()
        self.log = log if log is not None else EpisodeLog(None, clock=robot.clock)
        self.tree = py_trees.trees.BehaviourTree(root=root)
        self.tree.setup(robot=robot, calls=self.calls, log=self.log, **shared)
        self.ticks = 0

    def step(self) -> Status:
        """Tick once, then advance the robot (or wait for a backend call holding the clock)."""
        tick_tree(self.tree)
        self.ticks += 1
        if self.calls.hold(self.robot.clock()):
            self.calls.wait(0.05)
        else:
            self.robot.spin_once(self.tick_s)
        return self.root.status

    def run(self, max_time: float, until: Callable[[], bool] | None = None,
            on_step: Callable[[TreeRunner], None] | None = None) -> Status:
        """Tick until the root completes, ``until()`` holds, or ``max_time`` robot seconds passed.

        Returns:
            The root's last status (RUNNING when stopped by ``until`` or ``max_time``).
        """
        t_end = self.robot.clock() + max_time
        status = Status.RUNNING
        while self.robot.clock() < t_end:
            status = self.step()
            if on_step is not None:
                on_step(self)
            if status in (Status.SUCCESS, Status.FAILURE):
                return status
            if until is not None and until():
                return status
        return status

    def shutdown(self) -> None:
        """Stop the tree (interrupting whatever runs: navigation goals are cancelled)."""
        self.root.stop(Status.INVALID)

    def ascii(self) -> str:
        """The tree with statuses, as unicode art (for test logs)."""
        return py_trees.display.unicode_tree(self.root, show_status=True)
