"""Recovery as a pattern (Nav2's RecoveryNode): a main child retried after a recovery child.

``create_recovery(main, recovery, retries)`` ticks ``main``; when it fails, ticks ``recovery``
(spin, back up, wait for the map to update) and tries ``main`` again, at most ``retries`` more
times. SUCCESS as soon as ``main`` succeeds; FAILURE when the retries are spent (the last
recovery is skipped, so a failure costs no extra motion). Every retry is written to the episode
log as a ``retry`` record (subtree, what failed, the recovery run, the attempt), so the episode's
``recoveries`` count (``result.json``, the console summary, the bench tables) shows it.
"""

from __future__ import annotations

import math
from typing import Any

import py_trees
from py_trees.common import Status

from reasonnav.behaviors.rotate import Rotate
from reasonnav.behaviors.wait_for import WaitFor


class _RecoveryRound(py_trees.behaviour.Behaviour):
    """Counts attempts so the recovery child is skipped after the last one, and logs each retry (internal)."""

    def __init__(self, name: str, retries: int, subtree: str = "", main: str = "", recovery: str = "") -> None:
        super().__init__(name=name)
        self.retries = retries
        self.used = 0
        self.subtree, self.main, self.recovery = subtree, main, recovery
        self.log: Any = None

    def setup(self, **kwargs: Any) -> None:
        """Take the episode log when given."""
        self.log = kwargs.get("log")

    def update(self) -> Status:
        self.used += 1
        if self.used > self.retries:
            return Status.FAILURE
        if self.log is not None:
            self.log.write("retry", subtree=self.subtree, failed=self.main, recovery=self.recovery,
                           attempt=self.used + 1, retries=self.retries)
        return Status.SUCCESS


def create_recovery(
    main: py_trees.behaviour.Behaviour, recovery: py_trees.behaviour.Behaviour, retries: int, name: str | None = None
) -> py_trees.behaviour.Behaviour:
    """Wrap ``main`` with bounded retries, running ``recovery`` before each retry.

    Args:
        main: the behaviour to get done (e.g. an Approach).
        recovery: what to do after a failure (e.g. :func:`spin_recovery`).
        retries: maximum retries after the first attempt (0: no retry).
        name: node name (default ``"<main> (recovery)"``).

    Returns:
        The subtree: ``Retry(Selector[main, Sequence[budget left?, recovery, fail]])``.
    """
    name = name or f"{main.name} (recovery)"
    budget = _RecoveryRound(name="Retries left?", retries=retries, subtree=name, main=main.name,
                            recovery=recovery.name)
    round_ = py_trees.composites.Sequence(
        name="Recover",
        memory=True,
        children=[budget, recovery, py_trees.behaviours.Failure(name="Retry main")],
    )
    body = py_trees.composites.Selector(name=f"{main.name} or recover", memory=True, children=[main, round_])
    retry = py_trees.decorators.Retry(name=name, child=body, num_failures=retries + 1)

    # Reset the attempt counter whenever the whole subtree starts afresh.
    original_initialise = retry.initialise

    def initialise() -> None:
        budget.used = 0
        original_initialise()

    retry.initialise = initialise  # type: ignore[method-assign]
    return retry


def spin_recovery(
    name: str = "Spin and wait", angle: float = math.pi / 2, wait: float = 1.0
) -> py_trees.behaviour.Behaviour:
    """The default navigation recovery: turn in place (the lidar refreshes the map), then wait."""
    return py_trees.composites.Sequence(
        name=name,
        memory=True,
        children=[
            py_trees.decorators.FailureIsSuccess(name="Spin (best effort)", child=Rotate(name="Spin", angle=angle)),
            WaitFor(name="Let the map settle", duration=wait),
        ],
    )
