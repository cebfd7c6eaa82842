"""One delivery episode: a simulated building, a goal, a backend, an ablation -> success, time, distance.

``run_episode(EpisodeConfig(world="small", goal="103"))`` builds the simulator, the perception
stream, the backend and the behaviour tree, ticks the tree until the goal's label is read or the
time limit passes (robot clock), and writes the JSONL log (appended and flushed as things happen),
a map PNG per decision and a final map with the path and numbered landmarks.

:func:`build_agent` is the robot-agnostic part (blackboard, memory bank, backend and fallback,
perception stream, tree, runner): ``run_episode`` and the ROS node (``reasonnav.ros.agent_node``)
both build their agent with it, so the tree, the blackboard and the recoveries are the same on
the simulator and on a robot.
"""

from __future__ import annotations

import math
import os
import re
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import py_trees
from py_trees.common import Status

from reasonnav.behaviors import keys
from reasonnav.behaviors.update_goal import floor_of_room
from reasonnav.eplog import EpisodeLog, recovery_counts
from reasonnav.labels import parse_label
from reasonnav.trees.config import ABLATIONS, TreeConfig
from reasonnav.vlm.policy import episode_backend_stats

if TYPE_CHECKING:
    from reasonnav.behaviors.episode_guard import EpisodeGuard
    from reasonnav.perception.landmarks import MemoryBank
    from reasonnav.perception.stream import PerceptionStream
    from reasonnav.trees.runner import TreeRunner


class GoalError(ValueError):
    """A goal string that is neither a room number nor a name."""


class EpisodeConfigError(ValueError):
    """An episode setting that is out of range or unknown."""


_ROOM_GOAL = re.compile(r"^(?:room\s*|rm\.?\s*|#\s*)?([A-Za-z]?\d{1,5}[A-Za-z]?)$", re.IGNORECASE)
_NAME_GOAL = re.compile(r"^[A-Za-z][A-Za-z .'\-]{0,60}$")
_LABEL_GOAL = re.compile(r"^(?:room\s*|rm\.?\s*|#\s*)?[A-Za-z]{0,2}-?(?:\d{1,2}[-.])?\d{2,5}[A-Za-z]?$", re.IGNORECASE)


def parse_goal(goal: str | None) -> tuple[str | None, str | None]:
    """Split a goal into (goal, goal_room).

    ``"3027"`` / ``"Room 3027"`` -> ("3027", "3027"); ``"Dr. Lee"`` -> ("Dr. Lee", None); None -> (None, None).

    Raises:
        GoalError: an empty, overlong or malformed goal (say what is accepted).
    """
    if goal is None:
        return None, None
    text = str(goal).strip()
    m = _ROOM_GOAL.match(text)
    if m:
        room = m.group(1).upper()
        return room, room
    # Any other label format a person writes ("B-219", "1-101", "3.027"): one parser (reasonnav.labels).
    label = parse_label(text)
    if label is not None and _LABEL_GOAL.match(text):
        return str(label), str(label)
    if _NAME_GOAL.match(text) and any(c.isalpha() for c in text):
        return text, None
    raise GoalError(
        f"goal {goal!r} is neither a room number (e.g. '3027', 'Room 3027', 'B214', 'B-219', '1-101', "
        f"'3.027') nor a staff name "
        f"(letters, spaces, '.', '-', e.g. 'Dr. Lee'); pass None to ask a person for the task"
    )


@dataclass
class EpisodeConfig:
    """One episode's settings.

    Attributes:
        world: built-in world name or floor-plan file.
        goal: room number, staff name, or None to ask the nearest person for the task.
        start: start pose (floorplan Start, or dict x/y/yaw[deg]/floor); None: the plan's start.
        backend: ``offline``, ``openai``, ``closest`` or ``random``.
        ablation: one of the paper's ablations (``closest`` / ``random`` also pick the backend).
        seed: seeds sim noise, detector errors and NPC wording.
        time_limit: robot seconds (paper: 900).
        out_dir: folder for the log and pictures.
        decision_latency: modelled robot seconds per backend call (None: measured).
        detector: ``default`` (realistic errors), ``ideal``, or ``owl`` (OWL-ViT on the rendered frames).
        owl_model: with ``detector="owl"``: the local OWL-ViT/OWLv2 checkpoint folder.
        tick: robot seconds per tree tick.
        speech: ``text`` (the simulator's channel) or ``audio``.
        progress: print progress lines (through ``on_progress``).
        task_goal: what a person answers to "How can I help you?" when ``goal`` is None.
        use_directory: offer the building's staff directory to the decision node as a landmark (the
            directory skill looks a staff name up on the robot clock, with modelled latency).
        goal_floor: the goal's floor when the room number does not tell it.
        backend_config: extra keyword arguments for the backend.
        record: ``none``, ``bag`` (a ROS 2 bag in ``out_dir/bag``) or ``failures`` (kept only when the
            episode failed); see :mod:`reasonnav.record`.
        view_port: serve the same streams live to Foxglove on this loopback port (None: no live view).
        sim: overrides of the simulated robot's :class:`reasonnav.sim.robot.SimConfig` (e.g.
            ``camera_width``, ``camera_height``, ``camera_rate``, ``reuse_frames``).
        realism: ``easy`` (today's world) or ``paper`` (box-only detections, noisy depth, vague and
            busy people, 1280x720 full-resolution frames; :mod:`reasonnav.realism`); ``sim``
            overrides win over the preset's simulator settings.
    """

    world: str = "hospital"
    goal: str | None = "3027"
    start: Any = None
    backend: str = "offline"
    ablation: str = "full"
    seed: int = 0
    time_limit: float = 900.0
    out_dir: Path = Path("runs/episode")
    decision_latency: float | None = 2.0
    detector: str = "default"
    tick: float = 0.1
    speech: str = "text"
    progress: bool = True
    task_goal: str | None = None
    use_directory: bool = True
    goal_floor: int | None = None
    backend_config: dict[str, Any] = field(default_factory=dict)
    owl_model: str | None = None
    record: str = "none"
    view_port: int | None = None
    sim: dict[str, Any] = field(default_factory=dict)
    realism: str = "easy"

    def __post_init__(self) -> None:
        self.out_dir = Path(self.out_dir)
        from reasonnav.realism import RealismError, check_realism

        try:
            check_realism(self.realism)
        except RealismError as exc:
            raise EpisodeConfigError(str(exc)) from None
        from reasonnav.sim.robot import SimConfig

        unknown = sorted(set(self.sim) - set(SimConfig.__dataclass_fields__))
        if unknown:
            raise EpisodeConfigError(f"sim: unknown SimConfig field(s) {unknown}")
        if self.ablation not in ABLATIONS:
            raise EpisodeConfigError(f"unknown ablation {self.ablation!r}; choose one of {', '.join(ABLATIONS)}")
        if self.detector not in ("default", "ideal", "owl"):
            raise EpisodeConfigError(f"detector must be 'default', 'ideal' or 'owl', got {self.detector!r}")
        if self.detector == "owl" and not self.owl_model:
            raise EpisodeConfigError("detector 'owl' needs owl_model: a local OWL-ViT/OWLv2 checkpoint folder")
        if self.record not in ("none", "bag", "failures"):
            raise EpisodeConfigError(f"record must be 'none', 'bag' or 'failures', got {self.record!r}")
        if self.speech not in ("text", "audio"):
            raise EpisodeConfigError(f"speech must be 'text' or 'audio', got {self.speech!r}")
        if not (isinstance(self.time_limit, int | float) and math.isfinite(self.time_limit) and self.time_limit > 0):
            raise EpisodeConfigError(f"time_limit must be a number of seconds > 0, got {self.time_limit!r}")
        if self.decision_latency is not None and not self.decision_latency >= 0:
            raise EpisodeConfigError(f"decision_latency must be >= 0 s or None, got {self.decision_latency!r}")
        if not (self.tick > 0 and self.tick <= 1.0):
            raise EpisodeConfigError(f"tick must be in (0, 1] s, got {self.tick!r}")
        parse_goal(self.goal)  # raises GoalError early

    @property
    def effective_backend(self) -> str:
        """The backend actually used (the ``closest`` / ``random`` ablations replace it)."""
        return self.ablation if self.ablation in ("closest", "random") else self.backend


@dataclass
class EpisodeResult:
    """What an episode achieved.

    Attributes:
        success: the goal's label was read in time.
        duration: robot seconds (modelled decision latency included).
        distance: metres driven (simulator truth).
        decisions: landmark decisions made.
        vlm_calls: backend calls made.
        tokens: prompt + completion tokens reported by the server over every HTTP response.
        cost: USD for those tokens; None when the model's price is unknown (0 for local backends).
        failure_reason: "" on success; "timeout", "no task", "error: ..." otherwise.
        log_path: the JSONL log.
        map_png: the final map picture.
        wall_time: host seconds the episode took.
        sim_wall_ratio: robot seconds per host second.
        trajectory: (x, y) robot positions (map frame, ~1 Hz).
        final_floor: the floor the robot ended on.
        recording: the bag and what it cost (:func:`reasonnav.record.finish_recording`); {} when none.
        backend_stats: calls, fallbacks, retries, re-asks, tokens in / out, cost, decisions by source
            (:func:`reasonnav.vlm.policy.episode_backend_stats`).
        render_stats: camera frames rendered and re-used (exact re-use of a still scene), stream and
            full resolution (:attr:`reasonnav.sim.robot.SimRobot.render_stats`).
        cpu_time: CPU seconds (user + system, every thread of this process) the episode took.
        sim_cpu_ratio: robot seconds per CPU second (the speed figure that a loaded machine does not skew).
        slam_stats: the robot's SLAM counters and CPU (:class:`reasonnav.navigation.slam.SlamStats`);
            {} when the pose was raw odometry.
        recoveries: how often each skill recovery ran (:func:`reasonnav.eplog.recovery_counts`):
            retried subtrees (a second call press, a re-planned approach) and moved approach poses.
    """

    success: bool
    duration: float
    distance: float
    decisions: int
    vlm_calls: int
    tokens: int
    cost: float | None
    failure_reason: str
    log_path: Path
    map_png: Path | None
    wall_time: float
    sim_wall_ratio: float
    trajectory: list[tuple[float, float]] = field(default_factory=list)
    final_floor: int = 0
    recording: dict[str, Any] = field(default_factory=dict)
    backend_stats: dict[str, Any] = field(default_factory=dict)
    render_stats: dict[str, Any] = field(default_factory=dict)
    cpu_time: float = 0.0
    sim_cpu_ratio: float = 0.0
    slam_stats: dict[str, Any] = field(default_factory=dict)
    recoveries: dict[str, int] = field(default_factory=dict)


class AudioChannelRobot:
    """``speech="audio"``: a Robot whose replies pass through speech synthesis and recognition.

    Everything is delegated to the wrapped robot; ``heard()`` synthesizes the person's answer,
    recognizes it with the offline recognizer (recognition errors included) in a worker thread,
    and returns None until the transcript is ready, so the tree never blocks.

    Args:
        robot: the simulated robot.
        dialogue: a :class:`reasonnav.speech.AudioDialogue`.
    """

    def __init__(self, robot: Any, dialogue: Any) -> None:
        self._robot = robot
        self._dialogue = dialogue
        self._question = ""
        self._future: Any = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._robot, name)

    def say(self, text: str) -> None:
        """Say ``text`` (remembered as the question of the next exchange)."""
        self._question = text
        self._robot.say(text)

    def listen(self, timeout: float) -> None:
        """Start listening; forget the previous transcript."""
        self._future = None
        self._robot.listen(timeout)

    def heard(self) -> str | None:
        """The recognized reply, "" for silence, None while listening or recognizing."""
        if self._future is None:
            text = self._robot.heard()
            if text is None:
                return None
            from reasonnav.behaviors.backend_call import executor

            self._future = executor().submit(self._dialogue.exchange, self._question, text)
        if not self._future.done():
            return None
        return str(self._future.result())


@dataclass
class Agent:
    """The ReasonNav agent built against one robot, ready to tick (see :func:`build_agent`).

    Attributes:
        root: the behaviour tree (``reasonnav.trees.root.create_root``).
        runner: the :class:`~reasonnav.trees.runner.TreeRunner` ticking ``root`` against the robot.
        bank: the landmark memory bank the perception stream fills.
        guard: the tree's ``EpisodeGuard`` (its ``reason`` says why the episode ended).
        blackboard: a client with write access to every key of ``reasonnav.behaviors.keys``.
        stream: the perception stream (detector -> tracker -> bank).
        backend: the decision backend.
        fallback: the closest-landmark backend used when ``backend`` fails (None when it is ``closest``).
        config: the tree configuration.
        log: the episode log the runner and the leaves write to.
        trajectory: (x, y) map-frame positions, metres; shared with the runner, appended by the caller.
        goal: the task (room number or name), None to ask a person.
        goal_room: the goal's room number when known.
    """

    root: py_trees.behaviour.Behaviour
    runner: TreeRunner
    bank: MemoryBank
    guard: EpisodeGuard
    blackboard: py_trees.blackboard.Client
    stream: PerceptionStream
    backend: Any
    fallback: Any
    config: TreeConfig
    log: EpisodeLog
    trajectory: list[tuple[float, float]]
    goal: str | None
    goal_room: str | None

    def run(self, max_time: float, until: Callable[[], bool] | None = None,
            on_step: Callable[[TreeRunner], None] | None = None) -> tuple[Status, str]:
        """Tick until the tree completes, ``until()`` holds or ``max_time`` robot seconds passed; then stop it.

        An exception from the tree (a bug, a backend crash) ends the run: it is logged as an ``error``
        record and returned as the failure, and the tree is stopped either way (goals cancelled).

        Returns:
            (the root's last status, "" or ``"error: <type>: <message>"``).
        """
        failure = ""
        status = Status.RUNNING
        try:
            status = self.runner.run(max_time=max_time, until=until, on_step=on_step)
        except Exception as exc:  # a bug or a backend crash ends this episode cleanly, with the cause logged
            failure = f"error: {type(exc).__name__}: {exc}"
            self.log.write("error", error=failure)
        finally:
            self.runner.shutdown()
        return status, failure

    def succeeded(self, status: Status) -> bool:
        """Whether ``status`` (from :meth:`run`) is a success: the tree succeeded and the goal was read."""
        return status == Status.SUCCESS and bool(self.blackboard.get(keys.GOAL_REACHED))


def make_backends(name: str, config: dict[str, Any] | None = None) -> tuple[Any, Any]:
    """The decision backend ``name`` and its fallback (``closest``; None when ``name`` is ``closest``).

    The backend is wrapped in the failure policy (:class:`reasonnav.vlm.policy.GuardedBackend`:
    visible fallbacks, refused requests and repeated failures end the episode, accounting).

    Raises:
        ValueError: an unknown backend name or bad backend settings (from ``reasonnav.vlm.factory``).
    """
    from reasonnav.vlm.policy import guard_backends

    return guard_backends(name, config)


def build_agent(
    robot: Any,
    *,
    detector: Any,
    log: EpisodeLog,
    goal: str | None = None,
    goal_room: str | None = None,
    goal_floor: int | None = None,
    backend_name: str = "offline",
    backend_config: dict[str, Any] | None = None,
    backends: tuple[Any, Any] | None = None,
    ablation: str = "full",
    time_limit: float = 900.0,
    decision_latency: float | None = 2.0,
    tick: float = 0.1,
    client_name: str = "agent",
    directory: Any = None,
) -> Agent:
    """Build the ReasonNav agent against any Robot (the simulator's, the ROS bridge's).

    Clears the (global) blackboard and sets the task keys, builds the memory bank (hiding the
    ablation's categories), the backend and its fallback, the perception stream, the tree and the
    runner (whose ``setup`` hands the robot and these objects to every leaf). Nothing is ticked.

    Args:
        robot: a :class:`reasonnav.robot.Robot`.
        detector: the object detector the perception stream runs on camera frames.
        log: the episode log.
        goal: the task, as :func:`parse_goal` gives it; None asks a person first.
        goal_room: the goal's room number when known (a parsed room, or a directory look-up).
        goal_floor: the goal's floor; None takes it from the room number.
        backend_name: decision backend (``offline``, ``openai``, ``closest``, ``random``), when
            ``backends`` is None.
        backend_config: keyword arguments for that backend.
        backends: (backend, fallback) already made (:func:`make_backends`); overrides ``backend_name``.
        ablation: one of :data:`reasonnav.trees.config.ABLATIONS`.
        time_limit: robot seconds.
        decision_latency: modelled robot seconds per backend call (None: the measured latency);
            2.0 is :class:`~reasonnav.trees.config.TreeConfig`'s default.
        tick: robot seconds per tree tick.
        client_name: name of the blackboard client (shows in blackboard activity logs).
        directory: a staff directory (``lookup(name)``, ``latency``) for the directory skill; with a
            name goal and no room, a ``directory`` landmark is put into the memory bank for the
            decision node to choose (the lookup then runs on the robot clock).

    Returns:
        The agent.

    Raises:
        TreeConfigError: an unknown ablation or an out-of-range limit.
        ValueError: an unknown backend or bad backend settings.
    """
    from reasonnav.behaviors.episode_guard import EpisodeGuard
    from reasonnav.perception.landmarks import MemoryBank
    from reasonnav.perception.stream import PerceptionStream
    from reasonnav.trees.root import create_root
    from reasonnav.trees.runner import TreeRunner

    tree_cfg = TreeConfig(ablation=ablation, goal=goal, time_limit=time_limit, decision_latency=decision_latency)
    backend, fallback = backends if backends is not None else make_backends(backend_name, backend_config)
    bank = MemoryBank()
    bank.hidden_categories = tree_cfg.hidden_categories
    stream = PerceptionStream(detector, bank, floor_fn=robot.floor)
    bank.anchor_source = getattr(robot, "slam", None)  # landmarks follow SLAM's keyframes on a loop closure

    py_trees.blackboard.Blackboard.clear()
    bb = py_trees.blackboard.Client(name=client_name, namespace=keys.NAMESPACE)
    for k in keys.ALL_KEYS:
        bb.register_key(key=k, access=py_trees.common.Access.WRITE)
    bb.set(keys.GOAL, goal)
    bb.set(keys.GOAL_ROOM, goal_room)
    bb.set(keys.GOAL_REACHED, False)
    bb.set(keys.FLOOR, robot.floor())
    bb.set(keys.TARGET_FLOOR, goal_floor if goal_floor is not None else floor_of_room(goal_room))
    bb.set(keys.DECISIONS, 0)
    bb.set(keys.SKILL, "")

    root = create_root(tree_cfg)
    if directory is not None and goal is not None and goal_room is None:
        from reasonnav.perception.landmarks import Landmark
        from reasonnav.skills.directory import DIRECTORY

        # The directory is a web page, not a place: it stands where the robot starts.
        pose = robot.pose()
        bank.upsert(Landmark(id="directory_0", category=DIRECTORY, position=(pose.x, pose.y, 0.0),
                             floor=robot.floor()))
    trajectory: list[tuple[float, float]] = []
    runner = TreeRunner(root, robot, tick=tick, log=log, bank=bank, backend=backend, fallback=fallback,
                        stream=stream, config=tree_cfg, trajectory=trajectory, directory=directory)
    guard = next(n for n in root.iterate() if isinstance(n, EpisodeGuard))
    return Agent(root=root, runner=runner, bank=bank, guard=guard, blackboard=bb, stream=stream, backend=backend,
                 fallback=fallback, config=tree_cfg, log=log, trajectory=trajectory, goal=goal, goal_room=goal_room)


def _start_of(cfg: EpisodeConfig, plan: Any) -> Any:
    from reasonnav.sim.floorplan import Start

    s = cfg.start
    if s is None or isinstance(s, Start):
        return s
    if isinstance(s, dict):
        floor = s.get("floor")
        return Start(floor=plan.start.floor if floor is None else int(floor), x=float(s["x"]), y=float(s["y"]),
                     yaw=float(s.get("yaw", 0.0)))
    raise EpisodeConfigError(f"start must be a Start, a dict with x/y[/yaw/floor] or None, got {s!r}")


def _watch_backend(backend: Any, log: EpisodeLog, on_warning: Callable[[str], None] | None) -> None:
    """Report the backend's first fallback at once: a ``warning`` log record and ``on_warning``."""
    from reasonnav.vlm.policy import GuardedBackend

    if not isinstance(backend, GuardedBackend):
        return

    def warn(line: str) -> None:
        log.write("warning", warning=line)
        if on_warning is not None:
            on_warning(line)

    backend.on_warning = warn


def _process_cpu() -> float:
    """User + system CPU seconds of this process so far (all threads; ``getrusage``)."""
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


#: Episodes this process has started (1 for the first): the ``process`` record says which one this is.
_EPISODES_IN_PROCESS = 0


def run_episode(cfg: EpisodeConfig, on_progress: Callable[[str], None] | None = None,
                on_warning: Callable[[str], None] | None = None) -> EpisodeResult:
    """Run one episode in the simulator.

    Args:
        cfg: the episode.
        on_progress: called with a progress line (sim time, distance, skill, landmark) every ~5 s.
        on_warning: called with one line at the first backend fallback (also logged as ``warning``).

    Returns:
        The result (a failure is a result, not an exception).

    Raises:
        GoalError, EpisodeConfigError, FloorPlanError, ValueError: bad input, before anything runs.
    """
    from reasonnav.memory import tune_malloc
    from reasonnav.perception.sim_detector import SimDetector
    from reasonnav.sim.directory import StaffDirectory
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.robot import SimConfig, SimRobot
    from reasonnav.threads import limit_blas_threads

    malloc = tune_malloc()  # before the world and the OCR models: keeps freed large buffers off the heap
    goal, goal_room = parse_goal(cfg.goal)
    plan = load_floorplan(cfg.world)
    start = _start_of(cfg, plan)
    backends = make_backends(cfg.effective_backend, cfg.backend_config)
    backend = backends[0]

    wall0 = time.perf_counter()
    cpu0 = _process_cpu()
    cfg.out_dir.mkdir(parents=True, exist_ok=True)
    dialogue = None
    if cfg.speech == "audio":
        from reasonnav.speech import AudioDialogue

        dialogue = AudioDialogue(workdir=cfg.out_dir / "audio")  # SpeechUnavailable names what is missing
    from reasonnav.realism import detector_config, sim_overrides

    sim_robot = SimRobot(plan, SimConfig(**{**sim_overrides(cfg.realism), **cfg.sim}), seed=cfg.seed, start=start,
                         task_goal=cfg.task_goal)
    robot: Any = sim_robot if dialogue is None else AudioChannelRobot(sim_robot, dialogue)
    log = EpisodeLog(cfg.out_dir / "episode.jsonl", clock=robot.clock)
    if cfg.detector == "owl":
        from reasonnav.perception.owl import OwlDetector

        detector: Any = OwlDetector(str(cfg.owl_model))  # DetectorUnavailable names what is missing
    else:
        detector = SimDetector(sim_robot.world.labels, detector_config(cfg.realism, cfg.detector), seed=cfg.seed)

    log.write("episode_start", world=plan.name, goal=goal, goal_room=goal_room, start=robot.pose(),
              floor=robot.floor(), backend=getattr(backend, "name", cfg.effective_backend), ablation=cfg.ablation,
              seed=cfg.seed, time_limit=cfg.time_limit, decision_latency=cfg.decision_latency, detector=cfg.detector,
              speech=cfg.speech, realism=cfg.realism)
    _watch_backend(backend, log, on_warning)
    if callable(getattr(backend, "preflight", None)) and backend.preflight() is not None:
        log.write("error", error=str(backend.stopped))  # a wrong key or no server: the episode ends at once

    # Names: the building directory is a landmark the decision node may choose; the lookup is a
    # skill on the episode clock (skills/directory.py), logged and timed like any other.
    directory = StaffDirectory(plan) if (goal is not None and goal_room is None and cfg.use_directory) else None

    agent = build_agent(robot, detector=detector, log=log, goal=goal, goal_room=goal_room, goal_floor=cfg.goal_floor,
                        backends=backends, ablation=cfg.ablation, time_limit=cfg.time_limit,
                        decision_latency=cfg.decision_latency, tick=cfg.tick, client_name="episode",
                        directory=directory)
    from reasonnav.realism import tune_tracker

    tune_tracker(agent.stream.tracker.config, cfg.realism, sim_robot.config.camera_rate)  # paper: 1.3 s window
    # Every library is loaded by now: one BLAS thread (idle OpenBLAS workers spin; reasonnav.threads).
    global _EPISODES_IN_PROCESS
    _EPISODES_IN_PROCESS += 1  # a benchmark worker runs several (reasonnav.evaluation.EPISODES_PER_PROCESS)
    log.write("process", malloc=malloc, blas=limit_blas_threads(), pid=os.getpid(),
              episode_in_process=_EPISODES_IN_PROCESS)
    bb, bank, trajectory = agent.blackboard, agent.bank, agent.trajectory
    t0 = robot.clock()
    state = {"next_pose": t0, "next_progress": t0}
    from reasonnav.record import finish_recording, open_recorder

    recorder = open_recorder(cfg.record, cfg.out_dir, robot, bank=bank, log=log, root=agent.root,
                             truth=sim_robot.truth_pose, view_port=cfg.view_port)

    def on_step(r: TreeRunner) -> None:
        now = robot.clock()
        if recorder is not None:
            recorder.step()
        if now >= state["next_pose"]:
            state["next_pose"] = now + 1.0
            pose = robot.pose()
            trajectory.append((pose.x, pose.y))
            truth = sim_robot.truth_pose()  # evaluation only (odometry drift); the agent never reads it
            log.write("pose", x=round(pose.x, 3), y=round(pose.y, 3), yaw=round(pose.yaw, 3), floor=robot.floor(),
                      distance=round(robot.distance_travelled, 2), truth=[round(truth.x, 3), round(truth.y, 3)])
        if on_progress is not None and cfg.progress and now >= state["next_progress"]:
            state["next_progress"] = now + 5.0
            skill = bb.get(keys.SKILL) or "-"
            lm = bb.get(keys.LANDMARK) if bb.exists(keys.LANDMARK) else None
            on_progress(f"t={now - t0:6.1f} s  d={robot.distance_travelled:6.1f} m  floor {robot.floor()}  "
                        f"skill {skill:9s} landmark {lm or '-'}  decisions {bb.get(keys.DECISIONS)}")

    # The guard ends the episode at the limit; the margin only stops a stuck loop.
    try:
        status, failure = agent.run(max_time=cfg.time_limit + 30.0, on_step=on_step,
                                    until=lambda: getattr(backend, "stopped", None) is not None)
    except BaseException:  # Ctrl-C: the bag is still closed, so it has its index and metadata.yaml
        if recorder is not None:
            recorder.close()
        raise
    success = agent.succeeded(status)
    if getattr(backend, "stopped", None) is not None:  # refused / unavailable: not a navigation failure
        success, failure = False, str(backend.stopped)
    if not success and not failure:
        failure = agent.guard.reason or ("no task" if bb.get(keys.GOAL_ROOM) is None and goal is None else "timeout")
    duration = robot.clock() - t0
    wall = time.perf_counter() - wall0
    cpu = _process_cpu() - cpu0
    backend_stats = episode_backend_stats(backend, log.records)
    tokens = int(backend_stats.get("tokens_in", 0)) + int(backend_stats.get("tokens_out", 0))
    cost = backend_stats.get("cost_usd")
    map_png = _final_map(robot, bank, trajectory, cfg.out_dir)
    result = EpisodeResult(
        success=success,
        duration=round(duration, 3),
        distance=round(robot.distance_travelled, 3),
        decisions=int(bb.get(keys.DECISIONS) or 0),
        vlm_calls=agent.runner.calls.completed,
        tokens=tokens,
        cost=cost,
        failure_reason="" if success else failure,
        log_path=cfg.out_dir / "episode.jsonl",
        map_png=map_png,
        wall_time=round(wall, 3),
        sim_wall_ratio=round(duration / wall, 3) if wall > 0 else 0.0,
        trajectory=trajectory,
        final_floor=robot.floor(),
        backend_stats=backend_stats,
        render_stats=dict(getattr(sim_robot, "render_stats", {})),
        cpu_time=round(cpu, 3),
        sim_cpu_ratio=round(duration / cpu, 3) if cpu > 0 else 0.0,
        slam_stats=sim_robot.slam.stats.to_dict() if getattr(sim_robot, "slam", None) is not None else {},
        recoveries=recovery_counts(log.records),
    )
    people_log = getattr(getattr(sim_robot, "people", None), "log", [])
    log.write("sim_truth", people=[{k: e.get(k) for k in ("t", "npc", "kind", "goal", "knew", "true", "responded")}
                                   for e in people_log])
    log.write("episode_end", success=success, duration=result.duration, distance=result.distance,
              cpu_time=result.cpu_time, sim_cpu_ratio=result.sim_cpu_ratio, render=result.render_stats,
              decisions=result.decisions, vlm_calls=result.vlm_calls, failure_reason=result.failure_reason,
              wall_time=result.wall_time, goal_room=bb.get(keys.GOAL_ROOM), floor=robot.floor(),
              backend_stats=backend_stats, slam=result.slam_stats, recoveries=result.recoveries)
    result.recording = finish_recording(recorder, cfg.record, success, cfg.out_dir, log)
    log.close()
    robot.close()
    return result


def _final_map(robot: Any, bank: Any, trajectory: list[tuple[float, float]], out_dir: Path) -> Path | None:
    """The map with the path and numbered landmarks (None if it cannot be drawn)."""
    try:
        from reasonnav.perception.map_image import render_decision_map, save_png

        snap = bank.snapshot(robot.pose(), robot.floor())
        grid = robot.occupancy()
        # The grid itself too: failure causes and map IoU compare it with the true floor plan.
        import numpy as np

        out_dir.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out_dir / "map_final.npz", data=grid.data, resolution=grid.resolution,
                            origin=np.asarray(grid.origin, dtype=float), floor=int(robot.floor()))
        img = render_decision_map(grid, snap, size=768, trajectory=trajectory)
        return Path(save_png(img, out_dir / "map_final.png"))
    except Exception:  # the picture is a by-product: never fail an episode over it
        return None
