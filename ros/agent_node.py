"""``reasonnav ros``: the ReasonNav agent as a ROS 2 node (a real robot, or ``reasonnav sim --ros``).

The same agent as a simulated episode (:func:`reasonnav.episode.build_agent`: blackboard, memory
bank, backend and fallback, perception stream, ``create_root`` tree, ``TreeRunner``) runs against a
:class:`~reasonnav.ros.robot.RosRobot`. The memory bank is published for RViz, the decision map
image and the tree status for monitoring. ``--speech local`` (or ``-p speech_mode:=local``) talks
through the robot's own loudspeaker and microphone (:class:`reasonnav.speech.LocalSpeech`).
Ctrl-C (SIGINT) or SIGTERM stops the tree (the goal is cancelled, the base stopped), flushes the
log and destroys the node.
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
    p.add_argument("--detector", default="sim", choices=["sim", "hog", "owl"],
                   help="object detector: sim (segmentation from `reasonnav sim --ros`, needs --world), hog "
                        "(OpenCV people only) or owl (OWL-ViT, needs local weights) (default: sim)")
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


def _detector(args: argparse.Namespace) -> Any:
    if args.detector == "hog":
        from reasonnav.perception.hog import HogPersonDetector

        return HogPersonDetector()
    if args.detector == "owl":
        from reasonnav.perception.owl import OwlDetector

        return OwlDetector()
    if not args.world:
        raise SystemExit("reasonnav ros: error: --detector sim needs --world (the world `reasonnav sim --ros` serves)")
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
    state = {"next": t0}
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
        status, failure = agent.run(max_time=time_limit + 30.0, until=lambda: stop["flag"], on_step=on_step)
    finally:
        robot.cancel()
    success = agent.succeeded(status)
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
    if args.localhost:
        from reasonnav.ros.env import isolate_ros_graph

        isolate_ros_graph(args.domain_id if args.domain_id is not None else int(os.environ.get("ROS_DOMAIN_ID", 0)))
    elif args.domain_id is not None:
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    from reasonnav.ros.robot import RosRobot
    from reasonnav.speech import SpeechUnavailable

    detector = _detector(args)
    try:
        speech = _local_speech() if args.speech == "local" else None
    except SpeechUnavailable as exc:
        print(f"reasonnav ros: error: --speech local: {exc}", file=sys.stderr, flush=True)
        return 2
    try:
        robot = RosRobot(use_sim_time=True if args.use_sim_time else None, ros_args=ros_args, speech=speech,
                         parameters={"speech_mode": args.speech} if args.speech else None)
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
