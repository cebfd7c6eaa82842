"""A small bench for running a subtree in a real simulated world (tests, notebooks, new skills).

``SimHarness("small", start=(7.5, 1.2, 90))`` builds the pybullet world, the simulated robot, the
perception stream (sim detector on rendered segmentation), the memory bank and a backend, and runs
any subtree in parallel with the low-level stream::

    h = SimHarness("small", start=(8.5, 1.2, 90.0), goal="103")
    status = h.run(create_door_subtree(h.config), max_time=40.0, landmark="door_0")
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.stream import LowLevelStream
from reasonnav.behaviors.update_goal import floor_of_room
from reasonnav.eplog import EpisodeLog
from reasonnav.trees.config import TreeConfig
from reasonnav.trees.runner import TreeRunner


class SimHarness:
    """A simulated robot with perception, a memory bank and a backend, ready to tick subtrees.

    Args:
        world: built-in world name or floor-plan file.
        start: (x, y, yaw_deg[, floor]) or None for the plan's start.
        seed: simulator / detector seed.
        detector: ``ideal`` (default here: deterministic tests) or ``default``.
        backend: backend name for ``make_backend`` or a backend object.
        goal: room number or name written to the blackboard.
        config: tree configuration (``decision_latency`` defaults to 2 s as in episodes).
        tick: robot seconds per tick.
        task_goal: what people answer to "How can I help you?".
    """

    def __init__(self, world: str = "small", start: tuple[float, ...] | None = None, seed: int = 0,
                 detector: str = "ideal", backend: Any = "offline", goal: str | None = None,
                 config: TreeConfig | None = None, tick: float = 0.1, task_goal: str | None = None) -> None:
        from reasonnav.perception.landmarks import MemoryBank
        from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig
        from reasonnav.perception.stream import PerceptionStream
        from reasonnav.sim.floorplan import Start, load_floorplan
        from reasonnav.sim.robot import SimConfig, SimRobot
        from reasonnav.vlm.factory import make_backend

        self.plan = load_floorplan(world)
        st = None
        if start is not None:
            floor = int(start[3]) if len(start) > 3 else self.plan.start.floor
            yaw = float(start[2]) if len(start) > 2 else 0.0
            st = Start(floor=floor, x=float(start[0]), y=float(start[1]), yaw=yaw)
        self.robot = SimRobot(self.plan, SimConfig(), seed=seed, start=st, task_goal=task_goal)
        self.config = config or TreeConfig()
        self.bank = MemoryBank()
        self.bank.hidden_categories = self.config.hidden_categories
        det_cfg = SimDetectorConfig.ideal() if detector == "ideal" else SimDetectorConfig.default()
        self.stream = PerceptionStream(SimDetector(self.robot.world.labels, det_cfg, seed=seed), self.bank,
                                       floor_fn=self.robot.floor)
        self.backend = make_backend(backend) if isinstance(backend, str) else backend
        self.log = EpisodeLog(None, clock=self.robot.clock)
        self.tick = tick
        py_trees.blackboard.Blackboard.clear()
        self.bb = py_trees.blackboard.Client(name="harness", namespace=keys.NAMESPACE)
        for k in keys.ALL_KEYS:
            self.bb.register_key(key=k, access=py_trees.common.Access.WRITE)
        self.set_goal(goal)
        self.bb.set(keys.GOAL_REACHED, False)
        self.bb.set(keys.FLOOR, self.robot.floor())
        self.bb.set(keys.DECISIONS, 0)
        self.runner: TreeRunner | None = None

    def set_goal(self, goal: str | None) -> None:
        """Write ``goal`` (a room number also becomes ``goal_room`` and sets ``target_floor``)."""
        from reasonnav.episode import parse_goal

        g, room = parse_goal(goal)
        self.bb.set(keys.GOAL, g)
        self.bb.set(keys.GOAL_ROOM, room)
        self.bb.set(keys.TARGET_FLOOR, floor_of_room(room))

    def shared(self) -> dict[str, Any]:
        """The setup() keyword arguments."""
        return {"bank": self.bank, "backend": self.backend, "stream": self.stream, "config": self.config}

    def look(self, seconds: float) -> None:
        """Run only the perception stream for ``seconds`` (robot standing still)."""
        self.run(py_trees.behaviours.Running(name="Stand still"), max_time=seconds)

    def run(self, subtree: py_trees.behaviour.Behaviour, max_time: float, with_stream: bool = True,
            landmark: str | None = None, until: Any = None) -> Status:
        """Tick ``subtree`` (in parallel with the low-level stream) until it completes or time is up.

        Args:
            subtree: the behaviour to run.
            max_time: robot seconds.
            with_stream: run the perception stream alongside.
            landmark: landmark id written to ``landmark`` first.
            until: optional predicate stopping the run early.

        Returns:
            The subtree's status (RUNNING if the time ran out).
        """
        if landmark is not None:
            self.bb.set(keys.LANDMARK, landmark)
        if with_stream:
            root: py_trees.behaviour.Behaviour = py_trees.composites.Parallel(
                name="Harness",
                policy=py_trees.common.ParallelPolicy.SuccessOnSelected(children=[subtree]),
                children=[LowLevelStream(), subtree],
            )
        else:
            root = subtree
        self.runner = TreeRunner(root, self.robot, tick=self.tick, log=self.log, **self.shared())
        self.runner.run(max_time=max_time, until=until)
        status = subtree.status
        if root.status == Status.RUNNING:
            self.runner.shutdown()
        return status

    def nearest(self, category: str, xy: tuple[float, float], max_dist: float = 1.5) -> Any:
        """The bank's landmark of ``category`` nearest ``xy`` within ``max_dist`` metres, or None."""
        return self.bank.nearest(category, xy, max_dist)

    def close(self) -> None:
        """Release the pybullet client."""
        self.robot.close()
