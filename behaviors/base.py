"""The base class of every reasonnav leaf: shared objects from ``setup()``, a blackboard client.

Lifecycle (STYLE.md): ``__init__`` takes configuration only, so a tree can be built and drawn
with no robot; ``setup(**kwargs)`` receives the shared objects; ``initialise()`` starts work;
``update()`` polls and never blocks; ``terminate(INVALID)`` cancels what was started.

Shared objects passed to ``BehaviourTree.setup(**kwargs)`` (or ``behaviour.setup(**kwargs)``):

* ``robot``: a :class:`reasonnav.robot.Robot` (required by leaves that move, look or talk).
* ``bank``: the :class:`reasonnav.perception.landmarks.MemoryBank`.
* ``backend``: the decision / reading :class:`reasonnav.vlm.base.Backend`.
* ``fallback``: a backend answering when ``backend`` raises BackendError (optional).
* ``log``: an :class:`reasonnav.eplog.EpisodeLog` (optional; an in-memory one otherwise).
* ``calls``: a :class:`reasonnav.behaviors.backend_call.CallTracker` (optional).
* ``stream``: the perception stream (used by the low-level stream leaf only).
* ``config``: a :class:`reasonnav.trees.config.TreeConfig` (optional; defaults otherwise).
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Access

from reasonnav.behaviors import keys
from reasonnav.eplog import EpisodeLog
from reasonnav.perception.landmarks import Landmark, MemoryBank


class SetupError(RuntimeError):
    """A leaf was set up without a shared object it needs (e.g. no ``robot=``)."""


class RobotBehaviour(py_trees.behaviour.Behaviour):
    """A leaf that talks to the robot, the memory bank, the backend and the episode log.

    Subclasses list the blackboard keys they read and write in ``READS`` / ``WRITES``.

    Args:
        name: the node's name in pictures of the tree.
    """

    READS: tuple[str, ...] = ()
    WRITES: tuple[str, ...] = ()
    NEEDS: tuple[str, ...] = ("robot",)

    def __init__(self, name: str) -> None:
        super().__init__(name=name)
        self.bb = self.attach_blackboard_client(name=name, namespace=keys.NAMESPACE)
        for key in self.READS:
            if key not in self.WRITES:
                self.bb.register_key(key=key, access=Access.READ)
        for key in self.WRITES:
            self.bb.register_key(key=key, access=Access.WRITE)
        self.robot: Any = None
        self.bank: MemoryBank | None = None
        self.backend: Any = None
        self.fallback: Any = None
        self.log: EpisodeLog = EpisodeLog(None)
        self.calls: Any = None
        self.config: Any = None

    def setup(self, **kwargs: Any) -> None:
        """Take the shared objects this leaf needs from ``kwargs``.

        Raises:
            SetupError: a required object (see ``NEEDS``) is missing.
        """
        for name in self.NEEDS:
            if kwargs.get(name) is None:
                raise SetupError(
                    f"{type(self).__name__} {self.name!r} needs setup({name}=...); got keys {sorted(kwargs)}"
                )
        self.robot = kwargs.get("robot")
        self.bank = kwargs.get("bank")
        self.backend = kwargs.get("backend")
        self.fallback = kwargs.get("fallback")
        if kwargs.get("log") is not None:
            self.log = kwargs["log"]
        self.calls = kwargs.get("calls")
        if kwargs.get("config") is not None:
            self.config = kwargs["config"]
        if self.config is None:
            from reasonnav.trees.config import TreeConfig

            self.config = TreeConfig()

    # -- helpers --------------------------------------------------------------------------
    def read(self, key: str, default: Any = None) -> Any:
        """A blackboard value, or ``default`` when the key was never written."""
        return self.bb.get(key) if self.bb.exists(key) else default

    def now(self) -> float:
        """Robot clock, seconds."""
        return float(self.robot.clock()) if self.robot is not None else 0.0

    def landmark(self, key: str = keys.LANDMARK) -> Landmark | None:
        """The landmark whose id is on the blackboard under ``key`` (None if unknown / forgotten)."""
        lm_id = self.read(key)
        if lm_id is None or self.bank is None:
            return None
        try:
            return self.bank.get(lm_id)
        except KeyError:
            return None

    def fail(self, reason: str, **data: Any) -> py_trees.common.Status:
        """Record a failure with its reason and return FAILURE."""
        self.feedback_message = reason
        self.log.write("leaf_failure", leaf=self.name, reason=reason, **data)
        return py_trees.common.Status.FAILURE
