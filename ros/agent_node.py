"""``reasonnav ros``: the ReasonNav agent as a ROS 2 node (a real robot, or ``reasonnav sim --ros``).

The same agent as a simulated episode (:func:`reasonnav.episode.build_agent`: blackboard, memory
bank, backend and fallback, perception stream, ``create_root`` tree, ``TreeRunner``) runs against a
:class:`~reasonnav.ros.robot.RosRobot`. The memory bank is published for RViz, the decision map
image and the tree status for monitoring. ``--speech local`` (or ``-p speech_mode:=local``) talks
through the robot's own loudspeaker and microphone (:class:`reasonnav.speech.LocalSpeech`).
Ctrl-C (SIGINT) or SIGTERM stops the tree (the goal is cancelled, the base stopped), flushes the
log and destroys the node.

Arguments are checked before anything waits for topics (bad ones: one line, exit 2). While the
episode runs, an input watchdog ends it with ``robot not responding: <topics>`` (exit 1, clean
shutdown) when /odom, /scan or the camera stream stay silent for ``--input-timeout`` wall seconds
(ROS parameter ``input_timeout``, default 5 s): a dead simulator or driver never hangs the agent.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any


def build_ros_parser() -> argparse.ArgumentParser:
    """Argument parser of ``reasonnav ros``."""
    p = argparse.ArgumentParser(
        prog="reasonnav ros",
        description="Run the ReasonNav agent as a ROS 2 node against slam_toolbox + Nav2 + the robot's drivers "
                    "(or `reasonnav sim --ros`). Topic names, frames and tolerances are ROS parameters "
                    "(see docs/ros.md): pass them after --ros-args, e.g. "
                    "`reasonnav ros --goal 3027 --ros-args -p map_pose_topic:=/pose`.",
    )
    p.add_argument("--goal", default=None, help="the task: a room number (3027) or a staff name")
    p.add_argument("--backend", default="offline", help="decision backend: offline, openai, closest, random "
                                                       "(default: offline)")
    p.add_argument("--detector", default=None, choices=["sim", "hog", "owl"],
                   help="object detector: sim (segmentation from `reasonnav sim --ros`, needs --world), hog "
                        "(OpenCV people only) or owl (OWL-ViT, needs --owl-model) (default: the detector ROS "
                        "parameter, else sim)")
    p.add_argument("--owl-model", default=None, help="with --detector owl: local OWL-ViT/OWLv2 checkpoint folder "
                   "(default: the owl_model ROS parameter)")
    p.add_argument("--input-timeout", type=float, default=None,
                   help="wall seconds without /odom, /scan or camera before the episode ends 'robot not "
                        "responding' (default: the input_timeout ROS parameter, 5; 0: never)")
    p.add_argument("--world", default=None, help="with --detector sim: the world the simulator node serves")
    p.add_argument("--use-sim-time", action="store_true", help="follow /clock (set for `reasonnav sim --ros`)")
    p.add_argument("--time-limit", type=float, default=900.0, help="robot seconds (default: 900, the paper's)")
    p.add_argument("--tick", type=float, default=0.1, help="robot seconds per tree tick (default: 0.1)")
    p.add_argument("--wait", type=float, default=30.0, help="wall seconds to wait for the topics (default: 30)")
    p.add_argument("--out", default="runs/ros", help="folder for the JSONL log (default: runs/ros)")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: the environment's)")
    p.add_argument("--localhost", action="store_true", help="ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST")
    p.add_argument("--record", default="none", choices=["none", "bag", "failures"],
                   help="record the episode as a ROS 2 bag (MCAP) in OUT/bag with the same topics as a simulated "
                        "episode (no ground truth); 'failures' keeps it only when the episode fails (default: none)")
    p.add_argument("--speech", default=None, choices=["topic", "local"],
                   help="topic: a speech node's say/heard topics; local: this machine's loudspeaker (espeak-ng, "
                        "aplay) and microphone (arecord, a Vosk model in REASONNAV_VOSK_MODEL, device in "
                        "REASONNAV_MIC_DEVICE) (default: the speech_mode ROS parameter, 'topic')")
    return p


def check_args(args: argparse.Namespace) -> None:
    """Every check that needs no topic: run before the node waits for the robot.

    Raises:
        GoalError, UnreachableGoalError, ArgumentError, DomainIdError, OutputPathError,
        DetectorUnavailable, FloorPlanError: one line each (exit 2).
    """
    import math

    from reasonnav.episode import parse_goal
    from reasonnav.errors import ArgumentError, DomainIdError

    parse_goal(args.goal)
    from reasonnav.vlm.factory import BACKEND_NAMES

    if args.backend not in BACKEND_NAMES:
        raise ArgumentError(f"--backend {args.backend!r} is not one of {', '.join(BACKEND_NAMES)}")
    for name, lo in (("time_limit", 0.0), ("wait", 0.0)):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > lo):
            raise ArgumentError(f"--{name.replace('_', '-')} must be a number of seconds > 0, got {v}")
    if not (math.isfinite(args.tick) and 0 < args.tick <= 1.0):
        raise ArgumentError(f"--tick must be in (0, 1] s, got {args.tick}")
    if args.input_timeout is not None and not (math.isfinite(args.input_timeout) and args.input_timeout >= 0):
        raise ArgumentError(f"--input-timeout must be >= 0 s, got {args.input_timeout}")
    dom = args.domain_id if args.domain_id is not None else os.environ.get("ROS_DOMAIN_ID")
    if dom not in (None, ""):
        try:
            ok = 0 <= int(dom) <= 232
        except ValueError:
            ok = False
        if not ok:
            raise DomainIdError(f"ROS domain id must be a whole number in 0..232, got {dom!r}"
                                + (" (from $ROS_DOMAIN_ID)" if args.domain_id is None else ""))
    from reasonnav.cli import check_out_dir

    check_out_dir(Path(args.out))
    if args.detector is not None:
        _check_detector(args.detector, args.world, args.owl_model)
    if args.world:
        from reasonnav.sim.floorplan import load_floorplan
        from reasonnav.sim.goalcheck import check_goal

        check_goal(load_floorplan(args.world), args.goal)


def _check_detector(kind: str, world: str | None, owl_model: str | None) -> None:
    """The prerequisites of a detector choice (DetectorUnavailable: exit 2)."""
    from reasonnav.perception.detector import DetectorUnavailable

    if kind == "sim" and not world:
        raise DetectorUnavailable("--detector sim needs --world (the world `reasonnav sim --ros` serves)")
    if kind == "owl":
        if not owl_model:
            raise DetectorUnavailable("--detector owl needs --owl-model DIR (or -p owl_model:=DIR): a local "
                                      "OWL-ViT/OWLv2 checkpoint folder (nothing is downloaded)")
        if not Path(owl_model).is_dir():
            raise DetectorUnavailable(f"OWL weights folder {owl_model!r} does not exist (a local OWL-ViT/OWLv2 "
                                      "checkpoint folder with config.json and weights)")


def detector_choice(args: argparse.Namespace, params: dict[str, Any] | None = None) -> tuple[str, str | None]:
    """(detector kind, OWL folder): the command line first, then the ``detector`` / ``owl_model`` ROS parameters."""
    params = params or {}
    kind = args.detector or str(params.get("detector") or "") or "sim"
    owl = args.owl_model or str(params.get("owl_model") or "") or None
    return kind, owl


def _detector(args: argparse.Namespace, params: dict[str, Any] | None = None) -> Any:
    """Build the detector chosen by :func:`detector_choice` (DetectorUnavailable: what is missing)."""
    kind, owl_model = detector_choice(args, params)
    _check_detector(kind, args.world, owl_model)
    if kind == "hog":
        from reasonnav.perception.hog import HogPersonDetector

        return HogPersonDetector()
    if kind == "owl":
        from reasonnav.perception.owl import OwlDetector

        return OwlDetector(str(owl_model))
    # The simulator node builds the same world in the same order, so its body ids match these labels.
    from reasonnav.perception.sim_detector import SimDetector, SimDetectorConfig
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.world import SimWorld

    world = SimWorld(load_floorplan(args.world))
    labels = dict(world.labels)
    world.close()
    return SimDetector(labels, SimDetectorConfig.default())


def _local_speech() -> Any:
    """``--speech local``: the loudspeaker and microphone engine (:func:`reasonnav.speech.create_local_speech`).

    A missing microphone program or model is a warning here (the robot can still read signs and
    labels); asking a person then ends the episode with that error.

    Raises:
        SpeechUnavailable: espeak-ng or a loudspeaker player is missing.
    """
    from reasonnav.speech import SpeechUnavailable, create_local_speech

    speech = create_local_speech()
    try:
        speech.check_input()  # loads the Vosk model now rather than at the first question
    except SpeechUnavailable as exc:
        print(f"reasonnav ros: warning: --speech local: {exc}", file=sys.stderr, flush=True)
    return speech


def run_agent(robot: Any, goal: str | None, backend_name: str, detector: Any, time_limit: float, tick: float,
              out_dir: Path, stop: dict[str, bool] | None = None, record: str = "none") -> dict[str, Any]:
    """Tick the ReasonNav tree against ``robot`` until success, failure, the limit or ``stop['flag']``.

    The agent is :func:`reasonnav.episode.build_agent`'s, as in a simulated episode; once per robot
    second the pose is logged and the memory bank and the tree status are published. ``record``
    (``none`` / ``bag`` / ``failures``) writes a ROS 2 bag of the episode to ``out_dir/bag``
    (:mod:`reasonnav.record`).

    Returns:
        ``{success, duration, decisions, failure_reason, log}``.
    """
    import py_trees

    from reasonnav.behaviors import keys
    from reasonnav.episode import build_agent, make_backends, parse_goal
    from reasonnav.eplog import EpisodeLog

    stop = stop if stop is not None else {"flag": False}
    goal, goal_room = parse_goal(goal)
    backends = make_backends(backend_name)  # bad names fail here, before the log is opened
    out_dir.mkdir(parents=True, exist_ok=True)
    log = EpisodeLog(out_dir / "episode.jsonl", clock=robot.clock)
    agent = build_agent(robot, detector=detector, log=log, goal=goal, goal_room=goal_room, backends=backends,
                        time_limit=time_limit, tick=tick, client_name="ros_agent")
    log.write("episode_start", goal=goal, goal_room=goal_room, start=robot.pose(), floor=robot.floor(),
              backend=backend_name, transport="ros2")
    t0 = robot.clock()
    state: dict[str, Any] = {"next": t0, "silent": []}
    silent_inputs = getattr(robot, "silent_inputs", None)  # the ROS robot's input watchdog

    def until() -> bool:
        if stop["flag"]:
            return True
        if silent_inputs is not None:
            state["silent"] = silent_inputs()
        return bool(state["silent"])
    from reasonnav.record import finish_recording, open_recorder

    recorder = open_recorder(record, out_dir, robot, bank=agent.bank, log=log, root=agent.root)

    def on_step(r: Any) -> None:
        if recorder is not None:
            recorder.step()
        now = robot.clock()
        if now >= state["next"]:
            state["next"] = now + 1.0
            pose = robot.pose()
            agent.trajectory.append((pose.x, pose.y))
            log.write("pose", x=round(pose.x, 3), y=round(pose.y, 3), yaw=round(pose.yaw, 3), floor=robot.floor())
            robot.publish_landmarks(agent.bank)
            robot.publish_status(py_trees.display.unicode_tree(agent.root, show_status=True))

    try:
        status, failure = agent.run(max_time=time_limit + 30.0, until=until, on_step=on_step)
    finally:
        robot.cancel()
    success = agent.succeeded(status)
    if state["silent"] and not success:
        failure = "robot not responding: " + ", ".join(state["silent"])
        log.write("robot_not_responding", topics=state["silent"])
    if not success and not failure:
        failure = "interrupted" if stop["flag"] else "timeout"
    result = {"success": success, "duration": round(robot.clock() - t0, 3),
              "decisions": int(agent.blackboard.get(keys.DECISIONS) or 0),
              "failure_reason": "" if success else failure, "log": str(out_dir / "episode.jsonl")}
    log.write("episode_end", **result)
    recording = finish_recording(recorder, record, success, out_dir, log)
    if recording.get("bag"):
        result["bag"] = recording["bag"]
    log.close()
    return result


def main_ros(argv: list[str] | None = None) -> int:
    """Entry point of ``reasonnav ros``: 0 on success, 1 on a failed episode, 2 on bad input."""
    from reasonnav.ros.sim_node import _split_ros_args

    own, ros_args = _split_ros_args(list(sys.argv[1:] if argv is None else argv))
    args = build_ros_parser().parse_args(own)
    try:
        check_args(args)  # before any node exists or any topic is waited for
    except Exception as exc:  # noqa: BLE001 - user errors get one line
        from reasonnav.errors import is_user_error, user_message

        if not is_user_error(exc):
            raise
        print(f"reasonnav ros: error: {user_message(exc)}", file=sys.stderr, flush=True)
        return 2
    if args.localhost:
        from reasonnav.ros.env import isolate_ros_graph

        isolate_ros_graph(args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", 0)))
    elif args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    from reasonnav.ros.robot import RosRobot
    from reasonnav.speech import SpeechUnavailable

    try:
        speech = _local_speech() if args.speech == "local" else None
    except SpeechUnavailable as exc:
        print(f"reasonnav ros: error: --speech local: {exc}", file=sys.stderr, flush=True)
        return 2
    try:
        overrides: dict[str, Any] = {"speech_mode": args.speech} if args.speech else {}
        if args.input_timeout is not None:
            overrides["input_timeout"] = float(args.input_timeout)
        robot = RosRobot(use_sim_time=True if args.use_sim_time else None, ros_args=ros_args, speech=speech,
                         parameters=overrides or None)
    except BaseException as exc:
        if speech is not None:
            speech.close()
        if isinstance(exc, SpeechUnavailable):  # -p speech_mode:=local builds the engine inside the robot
            print(f"reasonnav ros: error: speech_mode local: {exc}", file=sys.stderr, flush=True)
            return 2
        raise
    stop = {"flag": False}

    def _stop(signum: int, _frame: Any) -> None:
        stop["flag"] = True  # the tree stops at the next tick: goal cancelled, log flushed

    try:
        detector = _detector(args, robot.p)  # after the node: -p detector:=owl -p owl_model:=DIR count too
    except Exception as exc:  # noqa: BLE001 - user errors get one line
        from reasonnav.errors import is_user_error, user_message

        robot.shutdown()
        if speech is not None:
            speech.close()
        if not is_user_error(exc):
            raise
        print(f"reasonnav ros: error: {user_message(exc)}", file=sys.stderr, flush=True)
        return 2
    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        wall0 = time.monotonic()
        robot.wait_for_topics(timeout=args.wait)
        print(f"reasonnav ros: topics up after {time.monotonic() - wall0:.1f} s; goal {args.goal!r}", flush=True)
        result = run_agent(robot, args.goal, args.backend, detector, args.time_limit, args.tick, Path(args.out), stop,
                           record=args.record)
        print("reasonnav ros: " + json.dumps(result), flush=True)
        return 0 if result["success"] else 1
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        robot.shutdown()
        if speech is not None:
            speech.close()


if __name__ == "__main__":
    sys.exit(main_ros())
