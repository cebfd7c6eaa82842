"""``reasonnav ros``: the ReasonNav agent as a ROS 2 node (a real robot, or ``reasonnav sim --ros``).

The same behaviour tree as a simulated episode (``reasonnav.trees.root.create_root`` ticked by
``reasonnav.trees.runner.TreeRunner``) runs against a :class:`~reasonnav.ros.robot.RosRobot`. The
memory bank is published for RViz, the decision map image and the tree status for monitoring.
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


def run_agent(robot: Any, goal: str | None, backend_name: str, detector: Any, time_limit: float, tick: float,
              out_dir: Path, stop: dict[str, bool] | None = None) -> dict[str, Any]:
    """Tick the ReasonNav tree against ``robot`` until success, failure, the limit or ``stop['flag']``.

    Returns:
        ``{success, duration, decisions, failure_reason, log}``.
    """
    import py_trees

    from reasonnav.behaviors import keys
    from reasonnav.behaviors.update_goal import floor_of_room
    from reasonnav.episode import parse_goal
    from reasonnav.eplog import EpisodeLog
    from reasonnav.perception.landmarks import MemoryBank
    from reasonnav.perception.stream import PerceptionStream
    from reasonnav.trees.config import TreeConfig
    from reasonnav.trees.root import create_root
    from reasonnav.trees.runner import TreeRunner
    from reasonnav.vlm.factory import make_backend

    stop = stop if stop is not None else {"flag": False}
    goal, goal_room = parse_goal(goal)
    backend = make_backend(backend_name)
    fallback = make_backend("closest") if backend_name != "closest" else None
    out_dir.mkdir(parents=True, exist_ok=True)
    log = EpisodeLog(out_dir / "episode.jsonl", clock=robot.clock)
    tree_cfg = TreeConfig(goal=goal, time_limit=time_limit)
    bank = MemoryBank()
    stream = PerceptionStream(detector, bank, floor_fn=robot.floor)
    py_trees.blackboard.Blackboard.clear()
    bb = py_trees.blackboard.Client(name="ros_agent", namespace=keys.NAMESPACE)
    for k in keys.ALL_KEYS:
        bb.register_key(key=k, access=py_trees.common.Access.WRITE)
    bb.set(keys.GOAL, goal)
    bb.set(keys.GOAL_ROOM, goal_room)
    bb.set(keys.GOAL_REACHED, False)
    bb.set(keys.FLOOR, robot.floor())
    bb.set(keys.TARGET_FLOOR, floor_of_room(goal_room))
    bb.set(keys.DECISIONS, 0)
    bb.set(keys.SKILL, "")
    root = create_root(tree_cfg)
    trajectory: list[tuple[float, float]] = []
    runner = TreeRunner(root, robot, tick=tick, log=log, bank=bank, backend=backend, fallback=fallback,
                        stream=stream, config=tree_cfg, trajectory=trajectory)
    log.write("episode_start", goal=goal, goal_room=goal_room, start=robot.pose(), floor=robot.floor(),
              backend=backend_name, transport="ros2")
    t0 = robot.clock()
    state = {"next": t0}

    def on_step(r: TreeRunner) -> None:
        now = robot.clock()
        if now >= state["next"]:
            state["next"] = now + 1.0
            pose = robot.pose()
            trajectory.append((pose.x, pose.y))
            log.write("pose", x=round(pose.x, 3), y=round(pose.y, 3), yaw=round(pose.yaw, 3), floor=robot.floor())
            robot.publish_landmarks(bank)
            robot.publish_status(py_trees.display.unicode_tree(root, show_status=True))

    status = py_trees.common.Status.RUNNING
    failure = ""
    try:
        status = runner.run(max_time=time_limit + 30.0, until=lambda: stop["flag"], on_step=on_step)
    except Exception as exc:  # noqa: BLE001 - the node must still shut down cleanly, cause logged
        failure = f"error: {type(exc).__name__}: {exc}"
        log.write("error", error=failure)
    finally:
        runner.shutdown()
        robot.cancel()
    success = status == py_trees.common.Status.SUCCESS and bool(bb.get(keys.GOAL_REACHED))
    if not success and not failure:
        failure = "interrupted" if stop["flag"] else "timeout"
    result = {"success": success, "duration": round(robot.clock() - t0, 3),
              "decisions": int(bb.get(keys.DECISIONS) or 0), "failure_reason": "" if success else failure,
              "log": str(out_dir / "episode.jsonl")}
    log.write("episode_end", **result)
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

    detector = _detector(args)
    robot = RosRobot(use_sim_time=True if args.use_sim_time else None, ros_args=ros_args)
    stop = {"flag": False}

    def _stop(signum: int, _frame: Any) -> None:
        stop["flag"] = True  # the tree stops at the next tick: goal cancelled, log flushed

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        wall0 = time.monotonic()
        robot.wait_for_topics(timeout=args.wait)
        print(f"reasonnav ros: topics up after {time.monotonic() - wall0:.1f} s; goal {args.goal!r}", flush=True)
        result = run_agent(robot, args.goal, args.backend, detector, args.time_limit, args.tick, Path(args.out), stop)
        print("reasonnav ros: " + json.dumps(result), flush=True)
        return 0 if result["success"] else 1
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        robot.shutdown()


if __name__ == "__main__":
    sys.exit(main_ros())
