"""Evaluation: task suites, ablations, the paper's tables, failure causes and SPL.

``reasonnav bench episodes --suite hospital --ablations full,no-signs-people,closest,random``
runs every task of a suite under every ablation, in parallel processes (or on a Ray cluster),
resumably (a finished episode's ``result.json`` is kept and not run again), and prints the
paper's tables (Sec. 4, Tables 2-4): success rate, average duration and distance with failures
counted as 900 s and 100 m, SPL against the simulator's shortest path, decisions, backend calls,
tokens and cost, and the top-3 failure causes per failed episode.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections import Counter
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

#: The paper's penalties for failed episodes (Sec. 4, "Metrics").
FAIL_DURATION = 900.0
FAIL_DISTANCE = 100.0

#: Ablations that only make sense with a real VLM (they remove parts of the VLM's input).
VLM_ONLY_ABLATIONS = ("no-map-image", "no-json")
ALL_ABLATIONS = ("full", "no-signs-people", "no-map-image", "no-json", "closest", "random")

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


class SuiteError(ValueError):
    """A malformed or unknown task suite."""


@dataclass
class Task:
    """One evaluation task: (floor plan, start pose, goal, time limit).

    Attributes:
        id: unique within its suite.
        world: built-in world name, floor-plan path (relative to the suite file), or a generator
            spec ``generate:seed=3,rooms=200,floors=2``.
        goal: room number or staff name.
        start: ``{floor, x, y, yaw}`` (yaw in degrees), or None for the plan's start.
        time_limit: simulated seconds.
        seed: episode seed.
    """

    id: str
    world: str
    goal: str
    start: dict[str, float] | None = None
    time_limit: float = 900.0
    seed: int = 0


@dataclass
class Suite:
    """A named list of tasks."""

    name: str
    tasks: list[Task]
    base_dir: Path = field(default_factory=Path.cwd)


def list_suites() -> list[str]:
    """Names of the built-in suites."""
    folder = resources.files("reasonnav") / "suites"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_suite(source: str | Path) -> Suite:
    """Load a suite from a YAML file or by built-in name (``hospital``, ``generated``, ...).

    Raises:
        SuiteError: unknown name, unreadable file or malformed content (the message says which).
    """
    path = Path(source)
    if not path.exists():
        ref = resources.files("reasonnav") / "suites" / f"{source}.yaml"
        if not ref.is_file():
            raise SuiteError(f"unknown suite {str(source)!r}: not a file, and not one of {list_suites()}")
        path = Path(str(ref))
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise SuiteError(f"{path}: cannot read suite: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("tasks"), list) or not data["tasks"]:
        raise SuiteError(f"{path}: a suite needs 'name' and a non-empty 'tasks' list")
    tasks, seen = [], set()
    for i, t in enumerate(data["tasks"]):
        if not isinstance(t, dict):
            raise SuiteError(f"{path}: tasks[{i}] must be a mapping")
        unknown = set(t) - {"id", "world", "goal", "start", "time_limit", "seed"}
        if unknown:
            raise SuiteError(f"{path}: tasks[{i}]: unknown key(s) {sorted(unknown)}")
        for key in ("id", "world", "goal"):
            if key not in t:
                raise SuiteError(f"{path}: tasks[{i}]: missing '{key}'")
        if t["id"] in seen:
            raise SuiteError(f"{path}: tasks[{i}]: duplicate id {t['id']!r}")
        seen.add(t["id"])
        tasks.append(
            Task(
                id=str(t["id"]),
                world=str(t["world"]),
                goal=str(t["goal"]),
                start=t.get("start"),
                time_limit=float(t.get("time_limit", 900.0)),
                seed=int(t.get("seed", 0)),
            )
        )
    return Suite(name=str(data.get("name", path.stem)), tasks=tasks, base_dir=path.parent)


def resolve_world(spec: str, base_dir: Path, cache_dir: Path) -> str:
    """Turn a task's world spec into something ``load_floorplan`` accepts.

    Generator specs are generated once and written to ``cache_dir`` as YAML.
    """
    if spec.startswith("generate:"):
        from reasonnav.sim.floorplan import dump_floorplan
        from reasonnav.sim.generator import STYLES, generate

        kw: dict[str, Any] = {}
        for part in spec[len("generate:") :].split(","):
            if not part.strip():
                continue
            k, _, v = part.partition("=")
            if k.strip() == "style" and v.strip() in STYLES:
                kw["style"] = v.strip()
                continue
            if k.strip() not in ("seed", "rooms", "floors", "wings") or not v.strip().isdigit():
                raise SuiteError(
                    f"bad generator spec {spec!r}: use generate:seed=N,rooms=R,floors=F[,wings=W][,style=S] "
                    f"(styles: {', '.join(STYLES)})"
                )
            kw[k.strip()] = int(v)
        name = "gen_" + "_".join(f"{k}{v}" for k, v in sorted(kw.items())) + ".yaml"
        out = cache_dir / name
        if not out.exists():
            cache_dir.mkdir(parents=True, exist_ok=True)
            dump_floorplan(generate(**kw), out)
        return str(out)
    local = base_dir / spec
    if spec.endswith((".yaml", ".yml", ".json")) and local.exists():
        return str(local)
    return spec


def resolve_goal(goal: str, world: str, start: dict[str, float] | None = None) -> str:
    """Resolve ``auto-far`` / ``auto-mid`` / ``auto-other-floor`` goals of generated suites to a room.

    ``auto-far`` is the room whose door is farthest (straight line) from the start on the start
    floor, ``auto-mid`` the median one, ``auto-other-floor`` the farthest room on another floor.
    Other goals are returned unchanged.
    """
    if not goal.startswith("auto-"):
        return goal
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.layout import room_door_outside

    plan = load_floorplan(world)
    st = start or plan.start.model_dump()
    level = int(st["floor"])

    def dist(room: Any) -> float:
        x, y, _ = room_door_outside(room, plan.wall_thickness)
        return math.hypot(x - float(st["x"]), y - float(st["y"]))

    if goal == "auto-other-floor":
        rooms = [r for f in plan.floors if f.level != level for r in f.rooms]
    elif goal in ("auto-far", "auto-mid"):
        rooms = list(plan.floor(level).rooms)
    else:
        raise SuiteError(f"unknown automatic goal {goal!r}: use auto-far, auto-mid or auto-other-floor")
    if not rooms:
        raise SuiteError(f"{world}: no room for automatic goal {goal!r}")
    rooms.sort(key=dist)
    return rooms[-1].number if goal != "auto-mid" else rooms[len(rooms) // 2].number


# -- running ---------------------------------------------------------------------------------
@dataclass
class EpisodeRecord:
    """One finished episode as stored in ``result.json``."""

    suite: str
    task: str
    ablation: str
    backend: str
    success: bool
    duration: float
    distance: float
    shortest: float | None
    decisions: int
    vlm_calls: int
    tokens: int
    cost: float
    failure_reason: str
    causes: list[str]
    wall_time: float
    latency_model: str
    log_path: str


def _backend_for(ablation: str, backend: str) -> str:
    return ablation if ablation in ("closest", "random") else backend


def run_one(task: Task, ablation: str, backend: str, out_dir: Path, suite_name: str, world: str,
            decision_latency: float | None = None) -> EpisodeRecord:
    """Run one (task, ablation) episode and write its ``result.json`` (a pure function of its inputs)."""
    from reasonnav.episode import EpisodeConfig, run_episode

    ep_dir = out_dir / ablation / task.id
    kwargs: dict[str, Any] = dict(
        world=world,
        goal=task.goal,
        backend=_backend_for(ablation, backend),
        ablation=ablation,
        seed=task.seed,
        time_limit=task.time_limit,
        out_dir=ep_dir,
        progress=False,
    )
    if task.start:
        from reasonnav.sim.floorplan import Start

        kwargs["start"] = Start(**task.start)
    if decision_latency is not None:
        kwargs["decision_latency"] = decision_latency
    res = run_episode(EpisodeConfig(**kwargs))
    shortest = shortest_path_length(world, task)
    causes = [] if res.success else classify_failure(Path(res.log_path), world, task)
    rec = EpisodeRecord(
        suite=suite_name,
        task=task.id,
        ablation=ablation,
        backend=kwargs["backend"],
        success=bool(res.success),
        duration=float(res.duration),
        distance=float(res.distance),
        shortest=shortest,
        decisions=int(res.decisions),
        vlm_calls=int(res.vlm_calls),
        tokens=int(getattr(res, "tokens", 0) or 0),
        cost=float(getattr(res, "cost", 0.0) or 0.0),
        failure_reason=str(res.failure_reason or ""),
        causes=causes,
        wall_time=float(res.wall_time),
        latency_model="measured" if backend == "openai" and ablation not in ("closest", "random") else "modelled",
        log_path=str(res.log_path),
    )
    ep_dir.mkdir(parents=True, exist_ok=True)
    tmp = ep_dir / "result.json.tmp"
    tmp.write_text(json.dumps(asdict(rec), indent=1), encoding="utf-8")
    tmp.replace(ep_dir / "result.json")
    return rec


def _run_one_args(args: tuple[Any, ...]) -> EpisodeRecord:
    """Run one episode; an error becomes a failed record (no ``result.json``, so a rerun retries it)."""
    try:
        return run_one(*args)
    except Exception as exc:  # noqa: BLE001 - one broken episode must not stop the suite
        task, ablation, backend, out_dir, suite_name = args[0], args[1], args[2], Path(args[3]), args[4]
        ep_dir = out_dir / ablation / task.id
        ep_dir.mkdir(parents=True, exist_ok=True)
        message = f"{type(exc).__name__}: {exc}"
        (ep_dir / "error.txt").write_text(message + "\n", encoding="utf-8")
        return EpisodeRecord(
            suite=suite_name, task=task.id, ablation=ablation, backend=_backend_for(ablation, backend),
            success=False, duration=float(task.time_limit), distance=0.0, shortest=None, decisions=0,
            vlm_calls=0, tokens=0, cost=0.0, failure_reason=f"error: {message}", causes=["error"],
            wall_time=0.0, latency_model="modelled", log_path=str(ep_dir / "error.txt"),
        )


def run_suite(
    suite: Suite,
    ablations: Iterable[str],
    backend: str = "offline",
    out_dir: Path = Path("runs/bench"),
    workers: int = 1,
    executor: str = "local",
    address: str | None = None,
    decision_latency: float | None = None,
    progress: bool = True,
) -> list[EpisodeRecord]:
    """Run every task under every ablation; finished episodes (with ``result.json``) are reused.

    Args:
        suite: the tasks.
        ablations: names from :data:`ALL_ABLATIONS`.
        backend: ``offline`` or ``openai`` (``closest`` / ``random`` ablations pick their own).
        out_dir: results folder; ``<out_dir>/<ablation>/<task>/`` per episode.
        workers: parallel processes for the local executor.
        executor: ``local`` or ``ray``.
        address: Ray cluster address (``auto``, ``ray://host:10001``); None starts a local Ray.
        decision_latency: modelled seconds per backend call (None: the episode default).
        progress: print a line per finished episode.

    Returns:
        One record per (task, ablation), in suite order.
    """
    ablations = list(ablations)
    for a in ablations:
        if a not in ALL_ABLATIONS:
            raise SuiteError(f"unknown ablation {a!r}; choose from {', '.join(ALL_ABLATIONS)}")
        if a in VLM_ONLY_ABLATIONS and backend == "offline":
            raise SuiteError(f"ablation {a!r} removes part of a VLM's input: run it with --backend openai")
    out_dir = Path(out_dir)
    cache = out_dir / "worlds"
    jobs, done = [], {}
    for task in suite.tasks:
        world = resolve_world(task.world, suite.base_dir, cache)
        if task.goal.startswith("auto-"):
            task = Task(**{**asdict(task), "goal": resolve_goal(task.goal, world, task.start)})
        for a in ablations:
            result = out_dir / a / task.id / "result.json"
            if result.exists():
                done[(task.id, a)] = EpisodeRecord(**json.loads(result.read_text(encoding="utf-8")))
            else:
                jobs.append((task, a, backend, out_dir, suite.name, world, decision_latency))
    if progress and done:
        print(f"resuming: {len(done)} episode(s) already finished, {len(jobs)} to run", flush=True)
    records = dict(done)

    def _report(rec: EpisodeRecord) -> None:
        records[(rec.task, rec.ablation)] = rec
        if progress:
            verdict = "ok  " if rec.success else "FAIL"
            print(
                f"[{len(records):3d}/{len(done) + len(jobs)}] {verdict} {rec.ablation:16s} {rec.task:10s} "
                f"{rec.duration:6.1f} s {rec.distance:6.1f} m {rec.failure_reason}",
                flush=True,
            )

    if executor == "ray":
        import ray  # optional extra: reasonnav[ray]

        if address is None:  # a local Ray instance on this machine, sized like the local executor
            ray.init(num_cpus=max(1, workers), include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
        else:
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(_run_one_args)
        pending = [remote.remote(j) for j in jobs]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            _report(ray.get(ready[0]))
    elif workers > 1 and len(jobs) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
            futures = [pool.submit(_run_one_args, j) for j in jobs]
            for fut in as_completed(futures):
                _report(fut.result())
    else:
        for j in jobs:
            _report(_run_one_args(j))
    return [records[(t.id, a)] for t in suite.tasks for a in ablations if (t.id, a) in records]


# -- metrics ---------------------------------------------------------------------------------
def shortest_path_length(world: str, task: Task) -> float | None:
    """Length in metres of the true shortest path from the start to where the goal label is read.

    Computed on the floor plan's true free space (doors open) with the same planner the robot
    uses, to the goal door's corridor-side point. None when the goal is not a room of the plan
    (or is on another floor).
    """
    from reasonnav.navigation.planner import path_length, plan_path
    from reasonnav.sim.directory import StaffDirectory
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.layout import free_space, room_door_outside
    from reasonnav.types import OccupancyGrid, Pose2D

    plan = load_floorplan(world)
    goal = task.goal
    try:
        floor, room = plan.room(goal)
    except KeyError:
        number = StaffDirectory(plan).lookup(goal)
        if number is None:
            return None
        try:
            floor, room = plan.room(number)
        except KeyError:
            return None
    start = task.start or plan.start.model_dump()
    if int(start["floor"]) != floor.level:
        return None
    mask, origin = free_space(plan, floor.level, resolution=0.1)
    data = (~mask).astype("int8") * 100
    grid = OccupancyGrid(data=data, resolution=0.1, origin=origin)
    gx, gy, _ = room_door_outside(room, plan.wall_thickness)
    path = plan_path(grid, Pose2D(float(start["x"]), float(start["y"])), (gx, gy))
    return None if path is None else float(path_length(path))


def classify_failure(log_path: Path, world: str, task: Task) -> list[str]:
    """Top-3 failure causes of a failed episode, read from its JSONL log (paper Table 3).

    Evidence used (the simulator's ground truth is consulted here, never by the agent):

    - *incorrect detection*: a chosen door/sign landmark with no true door/sign within 1 m (a
      poster or a phantom), or a label read that is not the true number of the nearest door;
    - *detection missed*: the robot passed within 3 m of the goal door yet never read its label;
    - *incorrect human info*: a person's answer that the simulator marked untrue;
    - *reasoning failure*: the memory held the target (a sign range or a person's note that named
      it) and the episode still failed;
    - *mapping failure*: odometry drift above 0.5 m, or a plan into space that was not free;
    - *planner/controller failure*: three or more navigation goals that failed (no path, stuck);
    - *timeout*: the episode ran out of time.
    """
    from reasonnav.sim.directory import StaffDirectory
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.layout import room_door_outside

    plan = load_floorplan(world)
    goal = task.goal
    if not any(r.number == goal for f in plan.floors for r in f.rooms):
        goal = StaffDirectory(plan).lookup(goal) or goal
    records = []
    with open(log_path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if line:
                try:
                    records.append(json.loads(line))
                except json.JSONDecodeError:
                    continue
    scores: Counter[str] = Counter()
    doors, signs = [], []
    goal_room = None
    for fl in plan.floors:
        for r in fl.rooms:
            x, y, _ = room_door_outside(r, plan.wall_thickness)
            doors.append((fl.level, x, y, r.number))
            if r.number == goal:
                goal_room = (fl.level, x, y)
        for s in fl.signs:
            signs.append((fl.level, s.pos[0], s.pos[1]))
    nav_failures = 0
    drift = 0.0
    target_known = False
    near_goal = False
    read_goal = False
    positions: dict[str, list[float]] = {}
    for rec in records:
        kind = rec.get("kind", "")
        if kind in ("decision", "skill_start") and rec.get("landmark") and rec.get("position"):
            positions[rec["landmark"]] = rec["position"]
        if kind == "decision":
            cat, pos = rec.get("category"), rec.get("position")
            if pos and cat == "door" and not any(math.dist(pos[:2], d[1:3]) < 1.5 for d in doors):
                scores["incorrect detection"] += 1
            if pos and cat == "sign" and not any(math.dist(pos[:2], s[1:3]) < 1.0 for s in signs):
                scores["incorrect detection"] += 1
            if _mentions_target(json.dumps(rec.get("snapshot", "")), goal):
                target_known = True
        elif kind == "attach" and "label" in rec:
            value, pos = rec.get("label"), positions.get(rec.get("landmark", ""))
            if str(value) == goal:
                read_goal = True
            if pos and value not in (None, -1, -2, "-1", "-2"):
                near = min(doors, key=lambda d: math.dist(pos[:2], d[1:3]), default=None)
                if near is not None and str(value) != near[3] and math.dist(pos[:2], near[1:3]) < 2.0:
                    scores["incorrect detection"] += 1
        elif kind == "attach" and "note" in rec:
            if _mentions_target(str(rec.get("note", "")), goal):
                target_known = True
        elif kind == "sim_truth":
            for e in rec.get("people", []):
                if e.get("responded") and e.get("true") is False:
                    scores["incorrect human info"] += 2
        elif kind in ("skill", "leaf_failure", "recovery"):
            reason = str(rec.get("reason", ""))
            if any(w in reason for w in ("no path", "stuck", "blocked")):
                nav_failures += 1
        elif kind == "pose":
            ep, tp = (rec.get("x"), rec.get("y")), rec.get("truth")
            if tp and ep[0] is not None:
                drift = max(drift, math.dist(tp[:2], ep))
            if goal_room and ep[0] is not None and math.dist(ep, goal_room[1:3]) < 3.0:
                near_goal = True
        elif kind == "episode_end" and "time" in str(rec.get("failure_reason", "")):
            scores["timeout"] += 1
    if near_goal and not read_goal:
        scores["detection missed"] += 3
    if target_known:
        scores["reasoning failure"] += 1
    if drift > 0.5:
        scores["mapping failure"] += 2
    if nav_failures >= 3:
        scores["planner/controller failure"] += nav_failures
    if not scores:
        scores["timeout"] += 1
    return [c for c, _ in scores.most_common(3)]


def _mentions_target(text: str, goal: str) -> bool:
    import re

    if goal in text:
        return True
    m = re.fullmatch(r"([A-Za-z]*)(\d+)", goal)
    if not m:
        return False
    prefix, num = m.group(1), int(m.group(2))
    for a, b in re.findall(rf"{prefix}(\d+)\s*-\s*{prefix}?(\d+)", text):
        if int(a) <= num <= int(b):
            return True
    return False


def summarise(records: list[EpisodeRecord]) -> list[dict[str, Any]]:
    """One row per ablation: the paper's metrics (failures counted as 900 s and 100 m) and SPL."""
    rows = []
    for ablation in dict.fromkeys(r.ablation for r in records):
        rs = [r for r in records if r.ablation == ablation]
        n = len(rs)
        succ = [r for r in rs if r.success]
        dur = [r.duration if r.success else FAIL_DURATION for r in rs]
        dist = [r.distance if r.success else FAIL_DISTANCE for r in rs]
        spl_terms = []
        for r in rs:
            if r.shortest is None:
                continue
            spl_terms.append((r.shortest / max(r.distance, r.shortest, 1e-6)) if r.success else 0.0)
        rows.append(
            {
                "ablation": ablation,
                "episodes": n,
                "success_rate": 100.0 * len(succ) / n if n else 0.0,
                "avg_duration_s": sum(dur) / n if n else 0.0,
                "avg_distance_m": sum(dist) / n if n else 0.0,
                "spl": sum(spl_terms) / len(spl_terms) if spl_terms else float("nan"),
                "decisions": sum(r.decisions for r in rs) / n if n else 0.0,
                "vlm_calls": sum(r.vlm_calls for r in rs) / n if n else 0.0,
                "tokens": sum(r.tokens for r in rs),
                "cost_usd": sum(r.cost for r in rs),
                "latency": ",".join(sorted({r.latency_model for r in rs})),
            }
        )
    return rows


def failure_table(records: list[EpisodeRecord]) -> list[dict[str, Any]]:
    """Paper Table 3: the share of failed episodes naming each cause among their top 3."""
    failed = [r for r in records if not r.success]
    total = sum(len(r.causes) for r in failed)
    counts = Counter(c for r in failed for c in r.causes)
    return [
        {"cause": c, "count": counts.get(c, 0), "percentage": 100.0 * counts.get(c, 0) / total if total else 0.0}
        for c in FAILURE_CAUSES + (("error",) if counts.get("error") else ())
    ]


def markdown_table(rows: list[dict[str, Any]], columns: list[tuple[str, str, str]]) -> str:
    """Render rows as a markdown table; columns are (key, header, format)."""
    head = "| " + " | ".join(h for _, h, _ in columns) + " |"
    sep = "|" + "|".join("---" for _ in columns) + "|"
    lines = [head, sep]
    for row in rows:
        cells = []
        for key, _, fmt in columns:
            v = row.get(key, "")
            cells.append(format(v, fmt) if fmt and isinstance(v, int | float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


MAIN_COLUMNS = [
    ("ablation", "Ablation", ""),
    ("episodes", "Episodes", "d"),
    ("success_rate", "Success Rate (%)", ".2f"),
    ("avg_duration_s", "Duration (s)", ".2f"),
    ("avg_distance_m", "Distance Traveled (m)", ".2f"),
    ("spl", "SPL", ".3f"),
    ("decisions", "Decisions", ".1f"),
    ("vlm_calls", "Backend calls", ".1f"),
    ("tokens", "Tokens", "d"),
    ("cost_usd", "Cost ($)", ".2f"),
    ("latency", "Latency", ""),
]
FAILURE_COLUMNS = [("cause", "Failure Cause", ""), ("count", "Count", "d"), ("percentage", "Percentage", ".2f")]


def write_outputs(records: list[EpisodeRecord], out_dir: Path, plots: bool = True) -> dict[str, Path]:
    """Write the tables as markdown / CSV / JSONL, and plots (success bars, trajectory overlays)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summarise(records)
    fails = failure_table(records)
    paths = {"markdown": out_dir / "tables.md", "csv": out_dir / "summary.csv", "jsonl": out_dir / "episodes.jsonl"}
    paths["markdown"].write_text(
        "## Navigation results\n\n" + markdown_table(rows, MAIN_COLUMNS) + "\n\n## Failure causes (top 3 per failed "
        "episode)\n\n" + markdown_table(fails, FAILURE_COLUMNS) + "\n",
        encoding="utf-8",
    )
    with paths["csv"].open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["ablation"])
        w.writeheader()
        w.writerows(rows)
    with paths["jsonl"].open("w", encoding="utf-8") as f:
        for r in records:
            f.write(json.dumps(asdict(r)) + "\n")
    if plots and rows:
        paths.update(_plots(records, rows, out_dir))
    return paths


def _plots(records: list[EpisodeRecord], rows: list[dict[str, Any]], out_dir: Path) -> dict[str, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: dict[str, Path] = {}
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.bar([r["ablation"] for r in rows], [r["success_rate"] for r in rows], color="#3b7dd8")
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 100)
    ax.set_title("Success rate per ablation")
    fig.tight_layout()
    out["success_png"] = out_dir / "success_rate.png"
    fig.savefig(out["success_png"], dpi=120)
    plt.close(fig)
    # Trajectory overlays per task (one picture per task, a line per ablation).
    tasks = dict.fromkeys(r.task for r in records)
    traj_dir = out_dir / "trajectories"
    traj_dir.mkdir(exist_ok=True)
    for task in tasks:
        fig, ax = plt.subplots(figsize=(6, 4))
        for r in records:
            if r.task != task:
                continue
            pts = _trajectory_from_log(Path(r.log_path))
            if pts:
                xs, ys = zip(*pts, strict=False)
                ax.plot(xs, ys, label=f"{r.ablation} ({'ok' if r.success else 'fail'})", linewidth=1.2)
        ax.set_aspect("equal")
        ax.set_title(f"task {task}")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(traj_dir / f"{task}.png", dpi=100)
        plt.close(fig)
    out["trajectories"] = traj_dir
    return out


def _trajectory_from_log(path: Path) -> list[tuple[float, float]]:
    pts = []
    try:
        with open(path, encoding="utf-8") as f:
            for line in f:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue
                if rec.get("kind") == "pose" and rec.get("x") is not None:
                    pts.append((rec["x"], rec["y"]))
    except OSError:
        return []
    return pts


def main(argv: list[str] | None = None) -> int:
    """``reasonnav bench episodes``: run suites under ablations and print the paper's tables."""
    p = argparse.ArgumentParser(
        prog="reasonnav bench episodes",
        description="Run every task of a suite under every ablation and print the paper's tables: success rate, "
        "average duration and distance (failures counted as 900 s and 100 m), SPL, decisions, backend calls, tokens, "
        "cost, and failure causes. Resumable: finished episodes in --out are kept.",
    )
    p.add_argument("--suite", default="hospital",
                   help=f"suite name or YAML file (built-in: {', '.join(list_suites())})")
    p.add_argument("--ablations", default="full,no-signs-people,closest,random",
                   help=f"comma-separated, from: {', '.join(ALL_ABLATIONS)} (no-map-image/no-json need a VLM)")
    p.add_argument("--backend", default="offline", choices=["offline", "openai"], help="decision backend")
    p.add_argument("--workers", type=int, default=1, help="parallel episode processes (default 1)")
    p.add_argument("--executor", default="local", choices=["local", "ray"], help="local processes or a Ray cluster")
    p.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--out", help="results folder (default: runs/bench/<suite>-<backend>)")
    p.add_argument("--decision-latency", type=float, help="modelled seconds per backend call (default: episode's)")
    p.add_argument("--tasks", help="comma-separated task ids to run (default: all)")
    p.add_argument("--no-plots", action="store_true", help="skip matplotlib plots")
    args = p.parse_args(argv)
    suite = load_suite(args.suite)
    if args.tasks:
        wanted = set(args.tasks.split(","))
        suite.tasks = [t for t in suite.tasks if t.id in wanted]
        if not suite.tasks:
            raise SuiteError(f"none of the tasks {sorted(wanted)} is in suite {suite.name!r}")
    out = Path(args.out or f"runs/bench/{suite.name}-{args.backend}")
    ablations = [a.strip() for a in args.ablations.split(",") if a.strip()]
    records = run_suite(suite, ablations, args.backend, out, args.workers, args.executor, args.address,
                        args.decision_latency)
    paths = write_outputs(records, out, plots=not args.no_plots)
    print()
    print(f"suite {suite.name} ({len(suite.tasks)} tasks), backend {args.backend}")
    print(markdown_table(summarise(records), MAIN_COLUMNS))
    print()
    print(markdown_table(failure_table(records), FAILURE_COLUMNS))
    print()
    for k, v in paths.items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
