"""Failure causes of failed episodes, from evidence (paper Table 3), plus pose error and map IoU.

A failed episode's JSONL log (and its final occupancy grid, ``map_final.npz``, when the episode
wrote one) is compared with the simulator's ground truth: the floor plan, the true poses in the
log's ``pose`` records, and the people's answers in ``sim_truth``. The agent never sees any of it.

"mapping failure" is named only when the map or the pose estimate demonstrably caused the failure:

- the goal's door was seen but mislocated: a door landmark whose true position (the landmark's
  estimate corrected by the pose error at the time) has the goal's door as its nearest door, more
  than :data:`MISLOCATED_M` metres away, and the goal was never read;
- a doorway or corridor closed in the robot's map that is open in truth: the goal's door is
  reachable from the start in the true building (by a robot-sized body) but not through the
  robot's final map, whose occupied cells cut the route;
- a plan failed on a map artefact: a navigation goal that failed with "no path" / "blocked" was
  reachable in truth from where the robot really stood, but not through the robot's map.

Otherwise the decision trace decides: *incorrect human info* (a person's answer the simulator
marked untrue), *incorrect detection* (a chosen door or sign with no true one there; a label read
that is not the nearest door's number), *detection missed* (the robot passed the goal's door
without reading it), *planner/controller failure* (three or more navigation failures that the map
does not explain), *reasoning failure* (the memory held a sign or note naming the target, or the
decisions kept going elsewhere), *timeout* (the robot was close to the goal when time ran out).

Pose error (largest distance between estimated and true position) and map IoU (free space in the
robot's final map against the true free space, over the cells the robot observed) are reported
as their own numbers (:func:`episode_metrics`), never folded into a cause.

``python -m reasonnav.failures RESULTS_DIR`` re-classifies stored bench results and prints the
failure table before and after; ``--labels FILE`` compares with hand labels; ``--write`` stores
the new causes in each ``result.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from reasonnav.evaluation import Task
    from reasonnav.sim.floorplan import FloorPlan
    from reasonnav.types import OccupancyGrid

#: The paper's failure categories (Table 3) plus timeout.
FAILURE_CAUSES = (
    "incorrect detection",
    "detection missed",
    "reasoning failure",
    "incorrect human info",
    "mapping failure",
    "planner/controller failure",
    "timeout",
)

MISLOCATED_M = 1.0
"""Metres between a door landmark's true position and the goal's door that count as mislocated."""
SEEN_DOOR_M = 3.0
"""A door landmark within this many metres of the goal's door (true frame) was the goal's door."""
PASSED_GOAL_M = 2.5
"""The robot's true position within this many metres of the goal's door means it passed it."""
LEFT_GOAL_M = 5.0
"""Metres from the goal's door the robot must go again after being near it, to count as passing it."""
NEAR_GOAL_M = 8.0
"""Final true distance to the goal's door under which a timeout is the cause (it was nearly there)..."""
NEAR_GOAL_SHARE = 0.3
"""... when it is also under this share of the start's distance to the door."""
ROBOT_RADIUS = 0.3
"""Metres, the simulated robot's radius (reachability through a map)."""
WALL_MARGIN = 0.15
"""Metres: robot-map obstacles closer than this to a true wall are drawing noise, not artefacts."""


@dataclass
class Diagnosis:
    """What the evidence says about one failed episode.

    Attributes:
        causes: the top-3 causes, strongest first.
        evidence: one line per piece of evidence, ``cause: what was seen``.
        scores: the score of every cause that had evidence.
    """

    causes: list[str]
    evidence: list[str] = field(default_factory=list)
    scores: dict[str, float] = field(default_factory=dict)


@dataclass
class Metrics:
    """Map and pose quality of one episode (successful or not).

    Attributes:
        pose_error_max: metres, largest |estimated - true| position over the ``pose`` records.
        pose_error_final: metres, at the last ``pose`` record.
        map_iou: free-space IoU of the final map against the truth over observed cells (None when
            the episode wrote no ``map_final.npz``).
    """

    pose_error_max: float | None
    pose_error_final: float | None
    map_iou: float | None


# ----------------------------------------------------------------------------------------------
# Reading an episode
# ----------------------------------------------------------------------------------------------


def read_log(path: Path) -> list[dict[str, Any]]:
    """The JSONL records of an episode log (unreadable lines skipped)."""
    records = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict):
                records.append(rec)
    return records


def load_final_map(log_path: Path) -> OccupancyGrid | None:
    """The robot's final occupancy grid saved beside the log (``map_final.npz``), if any."""
    from reasonnav.types import OccupancyGrid

    path = Path(log_path).parent / "map_final.npz"
    if not path.is_file():
        return None
    try:
        d = np.load(path)
        return OccupancyGrid(data=d["data"], resolution=float(d["resolution"]),
                             origin=(float(d["origin"][0]), float(d["origin"][1])))
    except (OSError, KeyError, ValueError):
        return None


def _poses(records: list[dict[str, Any]]) -> list[tuple[float, tuple[float, float], tuple[float, float]]]:
    """(t, estimated xy, true xy) of every pose record that has both."""
    out = []
    for r in records:
        if r.get("kind") == "pose" and r.get("x") is not None and r.get("truth"):
            out.append((float(r.get("t", 0.0)), (float(r["x"]), float(r["y"])),
                        (float(r["truth"][0]), float(r["truth"][1]))))
    return out


def _error_at(poses: list[tuple[float, tuple[float, float], tuple[float, float]]], t: float) -> tuple[float, float]:
    """Estimated minus true position (x, y) at the pose record nearest in time to ``t``."""
    if not poses:
        return (0.0, 0.0)
    _, est, tru = min(poses, key=lambda p: abs(p[0] - t))
    return (est[0] - tru[0], est[1] - tru[1])


# ----------------------------------------------------------------------------------------------
# Maps: truth, robot, reachability
# ----------------------------------------------------------------------------------------------


def _disk(radius_cells: float) -> np.ndarray:
    k = int(math.ceil(radius_cells))
    yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
    return (xx**2 + yy**2) <= radius_cells**2


def _truth_on_grid(plan: FloorPlan, level: int, grid: OccupancyGrid) -> np.ndarray:
    """True free space (doors open) rasterised on the robot grid's cells."""
    from reasonnav.sim.layout import free_space

    h, w = grid.shape
    ox, oy = grid.origin
    res = grid.resolution
    mask, _ = free_space(plan, level, resolution=res, bounds=(ox, oy, ox + w * res, oy + h * res))
    out = np.zeros((h, w), dtype=bool)
    hh, ww = min(h, mask.shape[0]), min(w, mask.shape[1])
    out[:hh, :ww] = mask[:hh, :ww]
    return out


class _MapCheck:
    """Reachability for a robot-sized body in the true building and through the robot's map."""

    def __init__(self, plan: FloorPlan, level: int, grid: OccupancyGrid) -> None:
        from scipy import ndimage

        self.grid = grid
        self.truth = _truth_on_grid(plan, level, grid)
        rad = (ROBOT_RADIUS - 0.03) / grid.resolution
        occupied = grid.data >= grid.OCCUPIED_THRESHOLD
        # Robot-map obstacles hugging a true wall are the wall itself (drawn a cell off): not artefacts.
        wall_near = ~ndimage.binary_erosion(self.truth, structure=_disk(WALL_MARGIN / grid.resolution),
                                            border_value=0)
        self.artefacts = occupied & self.truth & ~wall_near
        self.truth_labels, _ = ndimage.label(ndimage.binary_erosion(self.truth, structure=_disk(rad), border_value=0))
        robot_free = self.truth & ~ndimage.binary_dilation(self.artefacts, structure=_disk(rad))
        self.robot_labels, _ = ndimage.label(ndimage.binary_erosion(robot_free, structure=_disk(rad), border_value=0))

    def _label(self, labels: np.ndarray, xy: tuple[float, float]) -> int:
        r, c = self.grid.world_to_cell(*xy)
        win = max(1, int(round(0.4 / self.grid.resolution)))
        r0, r1, c0, c1 = max(0, r - win), r + win + 1, max(0, c - win), c + win + 1
        patch = labels[r0:r1, c0:c1]
        if patch.size == 0:
            return 0
        if 0 <= r < labels.shape[0] and 0 <= c < labels.shape[1] and labels[r, c]:
            return int(labels[r, c])
        rr, cc = np.nonzero(patch)
        if not len(rr):
            return 0
        k = int(np.argmin((rr + r0 - r) ** 2 + (cc + c0 - c) ** 2))
        return int(patch[rr[k], cc[k]])

    def truth_connects(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        la = self._label(self.truth_labels, a)
        return la > 0 and la == self._label(self.truth_labels, b)

    def map_connects(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        la = self._label(self.robot_labels, a)
        return la > 0 and la == self._label(self.robot_labels, b)



def map_iou(grid: OccupancyGrid, truth: np.ndarray) -> float | None:
    """Free-space IoU of the robot's map against the true free space, over the cells it observed."""
    known = grid.data >= 0
    pred = known & (grid.data < grid.FREE_THRESHOLD)
    true = known & truth
    union = int((pred | true).sum())
    return float((pred & true).sum()) / union if union else None


# ----------------------------------------------------------------------------------------------
# Classification
# ----------------------------------------------------------------------------------------------


def _goal_room(plan: FloorPlan, goal: str, records: list[dict[str, Any]]) -> str:
    for r in records:
        if r.get("kind") == "episode_start" and r.get("goal_room"):
            return str(r["goal_room"])
    if any(rm.number == goal for f in plan.floors for rm in f.rooms):
        return goal
    from reasonnav.sim.directory import StaffDirectory

    return StaffDirectory(plan).lookup(goal) or goal


def _mentions_target(text: str, goal: str) -> bool:
    """Whether a sign text or a person's note names the goal room (by number or by range)."""
    from reasonnav.sim.floorplan import rooms_in_text

    return goal in text or bool(rooms_in_text(text, [goal]))


def diagnose(log_path: Path, plan: FloorPlan, goal: str, grid: OccupancyGrid | None = None) -> Diagnosis:
    """The causes of a failed episode, with the evidence for each.

    Args:
        log_path: the episode's JSONL log.
        plan: the true floor plan.
        goal: the task's goal (room number or staff name).
        grid: the robot's final map (default: ``map_final.npz`` beside the log, if any).

    Returns:
        Top-3 causes (strongest first) and the evidence lines.
    """
    from reasonnav.sim.layout import room_door_outside

    records = read_log(Path(log_path))
    grid = grid if grid is not None else load_final_map(Path(log_path))
    goal = _goal_room(plan, goal, records)
    scores: Counter[str] = Counter()
    evidence: list[str] = []

    def add(cause: str, score: float, why: str) -> None:
        scores[cause] += score
        evidence.append(f"{cause}: {why}")

    start = next((r for r in records if r.get("kind") == "episode_start"), {})
    level = int(start.get("floor", plan.start.floor))
    doors: list[tuple[int, float, float, str]] = []
    goal_door: tuple[int, float, float] | None = None
    for fl in plan.floors:
        for rm in fl.rooms:
            x, y, _ = room_door_outside(rm, plan.wall_thickness)
            doors.append((fl.level, x, y, rm.number))
            if rm.number == goal:
                goal_door = (fl.level, x, y)
    signs = [(fl.level, s.pos[0], s.pos[1]) for fl in plan.floors for s in fl.signs]
    poses = _poses(records)
    floor_at: list[tuple[float, int]] = [(0.0, level)]
    for r in records:
        if r.get("kind") == "floor_change" and r.get("floor") is not None:
            floor_at.append((float(r.get("t", 0.0)), int(r["floor"])))

    def floor_when(t: float) -> int:
        return [lv for tt, lv in floor_at if tt <= t][-1]

    def true_xy(pos: list[float], t: float) -> tuple[float, float]:
        ex, ey = _error_at(poses, t)
        return (float(pos[0]) - ex, float(pos[1]) - ey)

    read_goal = False
    target_known_at: float | None = None
    positions: dict[str, tuple[list[float], float]] = {}
    mislocated: list[float] = []
    phantom, misread = 0, 0
    nav_failures: list[dict[str, Any]] = []
    decisions = 0
    for rec in records:
        kind = rec.get("kind", "")
        t = float(rec.get("t", 0.0))
        if kind in ("decision", "skill_start") and rec.get("landmark") and rec.get("position"):
            positions[str(rec["landmark"])] = (rec["position"], t)
        if kind == "decision":
            decisions += 1
            cat, pos = rec.get("category"), rec.get("position")
            lvl = floor_when(t)
            if pos and cat in ("door", "sign"):
                tx, ty = true_xy(pos, t)
                if cat == "door":
                    same = [d for d in doors if d[0] == lvl]
                    near = min(same, key=lambda d: math.dist((tx, ty), d[1:3]), default=None)
                    dist = math.dist((tx, ty), near[1:3]) if near else math.inf
                    if near is not None and near[3] == goal and MISLOCATED_M < dist <= SEEN_DOOR_M:
                        mislocated.append(dist)
                    elif dist > 1.5:
                        phantom += 1
                elif not any(s[0] == lvl and math.dist((tx, ty), s[1:3]) < 1.0 for s in signs):
                    phantom += 1
            if target_known_at is None and _mentions_target(json.dumps(rec.get("snapshot", "")), goal):
                target_known_at = t
        elif kind == "attach" and "label" in rec:
            value = rec.get("label")
            if str(value) == goal:
                read_goal = True
            got = positions.get(str(rec.get("landmark", "")))
            if got and value not in (None, -1, -2, "-1", "-2"):
                tx, ty = true_xy(got[0], t)
                lvl = floor_when(t)
                near = min((d for d in doors if d[0] == lvl), key=lambda d: math.dist((tx, ty), d[1:3]), default=None)
                if near is not None and str(value) != near[3] and math.dist((tx, ty), near[1:3]) < 1.5:
                    misread += 1
        elif kind == "attach" and "note" in rec:
            if target_known_at is None and _mentions_target(str(rec.get("note", "")), goal):
                target_known_at = t
        elif kind == "attach" and "text" in rec:
            if target_known_at is None and _mentions_target(str(rec.get("text", "")), goal):
                target_known_at = t
        elif kind == "sim_truth":
            for e in rec.get("people", []):
                if e.get("responded") and e.get("true") is False:
                    add("incorrect human info", 3, f"{e.get('npc')} gave untrue directions at t={e.get('t', 0):.0f} s")
        elif kind == "leaf_failure":
            reason = str(rec.get("reason", ""))
            if any(w in reason for w in ("no path", "stuck", "blocked")):
                nav_failures.append(rec)

    # -- mapping: only with evidence that the map or pose estimate caused the failure ----------
    if mislocated and not read_goal:
        add("mapping failure", 4, f"the goal's door was seen but mislocated by {min(mislocated):.1f} m")
    check = _MapCheck(plan, level, grid) if grid is not None and any(f.level == level for f in plan.floors) else None
    explained = 0
    if check is not None:
        first = poses[0][2] if poses else (plan.start.x, plan.start.y)
        if goal_door is not None and goal_door[0] == level and check.truth_connects(first, goal_door[1:3]) \
                and not check.map_connects(first, goal_door[1:3]):
            add("mapping failure", 4, "the route to the goal's door is closed in the robot's map but open in truth "
                f"({int(check.artefacts.sum())} obstacle cells where the building is free)")
        artefact_plans = 0
        for rec in nav_failures:
            g, t = rec.get("goal"), float(rec.get("t", 0.0))
            if not isinstance(g, dict) or g.get("x") is None or floor_when(t) != level:
                continue
            if not poses or not str(rec.get("reason", "")).startswith(("no path", "blocked")):
                continue
            _, est, tru = min(poses, key=lambda p: abs(p[0] - t))
            ex, ey = est[0] - tru[0], est[1] - tru[1]
            goal_est = (float(g["x"]), float(g["y"]))
            goal_true = (goal_est[0] - ex, goal_est[1] - ey)
            # Reachable where the robot really stood, in the real building; not through its map.
            if check.truth_connects(tru, goal_true) and not check.map_connects(est, goal_est):
                artefact_plans += 1
        if artefact_plans:
            explained = artefact_plans
            add("mapping failure", 2 + artefact_plans, f"{artefact_plans} plan(s) failed on obstacles in the robot's "
                "map where the building is free")
    # -- the decision trace --------------------------------------------------------------------
    passed = [p for p in poses if goal_door is not None and floor_when(p[0]) == goal_door[0]
              and math.dist(p[2], goal_door[1:3]) < PASSED_GOAL_M]
    # Passed by: near the door, then more than LEFT_GOAL_M away again (still there at the end is a timeout).
    left = bool(passed) and any(p[0] > passed[0][0] and math.dist(p[2], goal_door[1:3]) > LEFT_GOAL_M  # type: ignore[index]
                                for p in poses)
    if passed and left and not read_goal:
        add("detection missed", 3, f"passed {min(math.dist(p[2], goal_door[1:3]) for p in passed):.1f} m from the "
            f"goal's door at t={passed[0][0]:.0f} s without reading it")  # type: ignore[index]
    if phantom:
        add("incorrect detection", min(phantom, 3), f"{phantom} chosen door/sign landmark(s) with no true door/sign")
    if misread:
        add("incorrect detection", min(misread, 3), f"{misread} label(s) read that are not the door's number")
    unexplained = len(nav_failures) - explained
    if unexplained >= 3:
        add("planner/controller failure", 2, f"{unexplained} navigation goals failed (no path, stuck, blocked) "
            "that the map does not explain")
    final = poses[-1][2] if poses else None
    end_floor = floor_when(math.inf)
    first = poses[0][2] if poses else (plan.start.x, plan.start.y)
    near_end = (final is not None and goal_door is not None and goal_door[0] == end_floor == level
                and math.dist(final, goal_door[1:3])
                < min(NEAR_GOAL_M, NEAR_GOAL_SHARE * math.dist(first, goal_door[1:3])))
    ended = next((r for r in records if r.get("kind") == "episode_end"), {})
    timed_out = "time" in str(ended.get("failure_reason", ""))
    if near_end and timed_out:
        # Nearly there when time ran out: the decisions were leading to the goal.
        add("timeout", 3, f"ended {math.dist(final, goal_door[1:3]):.1f} m from the goal's door")  # type: ignore[arg-type,index]
    elif target_known_at is not None:
        add("reasoning failure", 2, f"a sign or note naming the target was in memory from t={target_known_at:.0f} s")
    if not scores:
        if decisions >= 3:
            add("reasoning failure", 1, f"{decisions} decisions never led to the goal's door")
        else:
            add("timeout", 1, f"only {decisions} decision(s) before the episode ended")
    causes = [c for c, _ in sorted(scores.items(), key=lambda kv: (-kv[1], FAILURE_CAUSES.index(kv[0])))][:3]
    return Diagnosis(causes=causes, evidence=evidence, scores=dict(scores))


def classify_failure(log_path: Path, world: str, task: Task) -> list[str]:
    """Top-3 failure causes of a failed episode (see :func:`diagnose`); the bench stores them."""
    from reasonnav.sim.floorplan import load_floorplan

    return diagnose(Path(log_path), load_floorplan(world), task.goal).causes


_PLANS: dict[str, Any] = {}


def record_metrics(log_path: str | Path) -> Metrics:
    """:func:`episode_metrics` with the world named in the log's ``episode_start`` (plans cached)."""
    from reasonnav.sim.floorplan import load_floorplan

    try:
        with open(log_path, encoding="utf-8") as f:
            first = json.loads(f.readline() or "{}")
        world = str(first.get("world", ""))
        if world not in _PLANS:
            _PLANS[world] = load_floorplan(world)
        return episode_metrics(Path(log_path), _PLANS[world])
    except Exception:  # noqa: BLE001 - a missing or foreign log has no metrics, the table says "-"
        return Metrics(None, None, None)


def episode_metrics(log_path: Path, plan: FloorPlan) -> Metrics:
    """Pose error and map IoU of one episode, from its log and ``map_final.npz``."""
    try:
        records = read_log(Path(log_path))
    except OSError:
        return Metrics(None, None, None)
    poses = _poses(records)
    errs = [math.dist(e, t) for _, e, t in poses]
    grid = load_final_map(Path(log_path))
    iou = None
    if grid is not None:
        end = next((r for r in records if r.get("kind") == "episode_end"), {})
        level = int(end.get("floor", plan.start.floor))
        if any(f.level == level for f in plan.floors):
            iou = map_iou(grid, _truth_on_grid(plan, level, grid))
    return Metrics(max(errs) if errs else None, errs[-1] if errs else None, iou)


# ----------------------------------------------------------------------------------------------
# Re-classifying stored results, agreement with hand labels
# ----------------------------------------------------------------------------------------------


def agreement(predicted: dict[str, list[str]], labels: dict[str, str]) -> dict[str, float]:
    """How well the classifier matches hand labels (one primary cause per episode).

    Returns:
        ``top1`` (share whose first cause is the label), ``top3`` (share whose causes include it),
        ``n`` (episodes compared).
    """
    keys = [k for k in labels if k in predicted]
    if not keys:
        return {"n": 0, "top1": float("nan"), "top3": float("nan")}
    top1 = sum(1 for k in keys if predicted[k][:1] == [labels[k]])
    top3 = sum(1 for k in keys if labels[k] in predicted[k])
    return {"n": len(keys), "top1": top1 / len(keys), "top3": top3 / len(keys)}


def _table(causes: Iterable[list[str]]) -> dict[str, int]:
    c = Counter(x for cs in causes for x in cs)
    return {k: c.get(k, 0) for k in FAILURE_CAUSES if c.get(k, 0) or k in FAILURE_CAUSES}


def main(argv: list[str] | None = None) -> int:
    """``python -m reasonnav.failures RESULTS_DIR``: re-classify stored failed episodes."""
    p = argparse.ArgumentParser(prog="python -m reasonnav.failures",
                                description="Re-classify the failed episodes of a bench results folder from "
                                "their logs and print the failure table before and after.")
    p.add_argument("results", nargs="+", help="bench --out folder(s) (holding <ablation>/<task>/result.json); "
                   "with several, episodes are named <folder>/<ablation>/<task>")
    p.add_argument("--suite", help="suite file or name (default: the name stored in the results)")
    p.add_argument("--labels", help="YAML mapping '<ablation>/<task>': hand-labelled primary cause")
    p.add_argument("--write", action="store_true", help="store the new causes in each result.json")
    p.add_argument("--evidence", action="store_true", help="print each episode's evidence")
    args = p.parse_args(argv)
    import yaml

    from reasonnav.evaluation import load_suite, resolve_world
    from reasonnav.sim.floorplan import load_floorplan

    roots = [Path(r) for r in args.results]
    results = [(root, path) for root in roots for path in sorted(root.glob("*/*/result.json"))]
    if not results:
        print(f"error: no */*/result.json under {', '.join(map(str, roots))}", file=sys.stderr)
        return 2
    before: dict[str, list[str]] = {}
    after: dict[str, list[str]] = {}
    metrics: dict[str, Metrics] = {}
    plans: dict[str, Any] = {}
    suite = None
    for root, path in results:
        rec = json.loads(path.read_text(encoding="utf-8"))
        if suite is None:
            suite = load_suite(args.suite or rec.get("suite", "hospital"))
        task = next((t for t in suite.tasks if t.id == rec["task"]), None)
        if task is None:
            continue
        key = f"{rec['ablation']}/{rec['task']}"
        if len(roots) > 1:
            key = f"{root.name}/{key}"
        world = resolve_world(task.world, suite.base_dir, root / "worlds")
        plan = plans.setdefault(world, load_floorplan(world))
        log = Path(rec["log_path"])
        if not log.exists():  # a moved results folder: the log beside result.json (latest attempt)
            found = sorted(path.parent.rglob(log.name or "episode.jsonl"))
            log = found[-1] if found else log
        metrics[key] = episode_metrics(log, plan)
        if rec.get("success"):
            continue
        before[key] = list(rec.get("causes", []))
        if not log.exists():
            after[key] = before[key]
            print(f"{key:28s} log {log} is missing: causes kept as stored")
            continue
        d = diagnose(log, plan, task.goal)
        after[key] = d.causes
        m = metrics[key]
        iou = m.map_iou if m.map_iou is not None else float("nan")
        print(f"{key:36s} before {', '.join(before[key]) or '-':55s} after {', '.join(d.causes)}"
              f"  [pose err {m.pose_error_max or 0:.2f} m, IoU {iou:.2f}]")
        if args.evidence:
            for line in d.evidence:
                print(f"    {line}")
        if args.write:
            rec["causes"] = d.causes
            tmp = path.with_suffix(".json.tmp")
            tmp.write_text(json.dumps(rec, indent=1), encoding="utf-8")
            tmp.replace(path)
    b, a = _table(before.values()), _table(after.values())
    nb, na = sum(b.values()), sum(a.values())
    print(f"\n{len(before)} failed episodes; share of top-3 mentions per cause")
    print("| Failure Cause | Before (count, %) | After (count, %) |\n|---|---|---|")
    for cause in FAILURE_CAUSES:
        print(f"| {cause} | {b.get(cause, 0)} ({100 * b.get(cause, 0) / max(nb, 1):.1f} %) | "
              f"{a.get(cause, 0)} ({100 * a.get(cause, 0) / max(na, 1):.1f} %) |")
    if args.labels:
        raw = yaml.safe_load(Path(args.labels).read_text(encoding="utf-8")) or {}
        labels = {str(k): str(v) for k, v in raw.items()}
        bad = sorted(set(labels.values()) - set(FAILURE_CAUSES))
        if bad:
            print(f"error: {args.labels}: unknown cause(s) {bad}; use {', '.join(FAILURE_CAUSES)}", file=sys.stderr)
            return 2
        for name, pred in (("before", before), ("after", after)):
            ag = agreement(pred, labels)
            print(f"agreement with {int(ag['n'])} hand labels, {name}: top-1 {100 * ag['top1']:.0f} %, "
                  f"top-3 {100 * ag['top3']:.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
