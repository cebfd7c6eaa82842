"""Evaluation: task suites, ablations, the paper's tables, failure causes and SPL.

``reasonnav bench episodes --suite hospital --ablations full,no-signs-people,closest,random``
runs every task of a suite under every ablation, each episode in its own process (or Ray task),
resumably, and prints the paper's tables (Sec. 4, Tables 2-4): success rate, average duration and distance with failures
counted as 900 s and 100 m, SPL against the simulator's shortest path, decisions, backend calls,
tokens and cost, and the top-3 failure causes per failed episode.

Reliability (docs/benchmark.md, "Resume and crashes"): a worker that dies is an episode recorded
as failed (``error: worker died``, retried on the next run) and the suite goes on; workers die with
the parent (``PR_SET_PDEATHSIG`` plus a parent-watch thread). Each ``result.json`` carries a
fingerprint of what determines it (task, world file content, ablation, backend settings, code);
resume reuses only matching results and says how many it reruns and why; unreadable results are
set aside as ``result.json.corrupt-*``. Files are written atomically; one run at a time holds
``<out>/.lock``; every attempt of an episode logs into its own ``attempt-N/`` folder.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import re
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from reasonnav.failures import FAILURE_CAUSES  # the paper's failure categories (Table 3) plus timeout

#: The paper's penalties for failed episodes (Sec. 4, "Metrics").
FAIL_DURATION = 900.0
FAIL_DISTANCE = 100.0
PAPER_TIME_LIMIT = 900.0
"""The paper's 15-minute limit: ``Success in 900 s`` counts the successes within it whatever a task's limit."""


def scaled_time_limit(base: float, shortest: float | None, scale_m: float | None) -> float:
    """A suite's time-limit rule: ``base`` seconds for every ``scale_m`` metres of shortest path, never less.

    The paper budgets 900 s for a delivery and counts a failure as 900 s and 100 m; a suite with
    ``time_limit_scale_m: 100`` gives a task whose shortest path is longer than 100 m the same time per
    metre (a 300 m task 2700 s), as benchmarks whose episodes' budgets grow with the geodesic
    distance do. Applied by rule to every task of the suite, never per task; ``None`` keeps ``base``.
    """
    if scale_m is None or shortest is None or shortest <= scale_m:
        return float(base)
    return round(float(base) * shortest / scale_m, 1)

#: Ablations that only make sense with a real VLM (they remove parts of the VLM's input).
VLM_ONLY_ABLATIONS = ("no-map-image", "no-json")
ALL_ABLATIONS = ("full", "no-signs-people", "no-map-image", "no-json", "closest", "random")



class SuiteError(ValueError):
    """A malformed or unknown task suite."""


#: A task id is a plain name: it becomes a folder under ``--out``.
TASK_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")
#: Largest suite file, bytes.
MAX_SUITE_BYTES = 1024 * 1024
#: Most tasks in a suite.
MAX_TASKS = 10_000
#: Seconds ``--executor ray --address`` waits for the cluster before giving up.
RAY_CONNECT_TIMEOUT = 30.0


def check_task_id(value: Any, where: str = "task id") -> str:
    """A task id as a folder name: letters, digits, ``_ . -``, no separators, no ``..``, <= 64 chars.

    Raises:
        TaskIdError: naming the id (capped) and what is accepted.
    """
    from reasonnav.errors import TaskIdError, brief

    text = str(value) if isinstance(value, str | int) and not isinstance(value, bool) else None
    if text is None or not TASK_ID_RE.match(text) or ".." in text:
        raise TaskIdError(
            f"{where} {brief(value)} is not a plain name: use up to 64 letters, digits, '_', '.', '-' "
            "(no '/', no '..'), it becomes a folder under --out"
        )
    return text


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
        realism: ``easy`` or ``paper`` (:mod:`reasonnav.realism`); a task's own ``realism:`` wins over
            the suite's top-level ``realism:``.
        slam: the robot's own SLAM estimates pose and map (``SimConfig.slam``; ``bench episodes --slam``).
        odometry_noise: the simulated odometry preset (``SimConfig.odometry_noise``; ``--odometry-noise``).
    """

    id: str
    world: str
    goal: str
    start: dict[str, float] | None = None
    time_limit: float = 900.0
    seed: int = 0
    realism: str = "easy"
    slam: bool = False
    odometry_noise: str = "default"


@dataclass
class Suite:
    """A named list of tasks.

    Attributes:
        time_limit_scale_m: the suite's time-limit rule (:func:`scaled_time_limit`): a task whose
            shortest path is longer than this many metres gets its time limit times shortest / this.
    """

    name: str
    tasks: list[Task]
    base_dir: Path = field(default_factory=Path.cwd)
    time_limit_scale_m: float | None = None


def list_suites() -> list[str]:
    """Names of the built-in suites."""
    folder = resources.files("reasonnav") / "suites"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_suite(source: str | Path) -> Suite:
    """Load a suite from a YAML file or by built-in name (``hospital``, ``generated``, ...).

    Raises:
        SuiteError: unknown name, unreadable file or malformed content (the message says which).
    """
    from reasonnav.errors import InputLimitError, brief
    from reasonnav.sim.floorplan import load_yaml_bounded

    path = Path(source)
    if not path.exists():
        ref = resources.files("reasonnav") / "suites" / f"{source}.yaml"
        if not ref.is_file():
            raise SuiteError(f"unknown suite {brief(str(source))}: not a file, and not one of {list_suites()}")
        path = Path(str(ref))
    try:
        if path.stat().st_size > MAX_SUITE_BYTES:
            raise SuiteError(f"{path}: suite file is {path.stat().st_size} bytes, more than {MAX_SUITE_BYTES}")
        data = load_yaml_bounded(path.read_text(encoding="utf-8"))  # no aliases: nothing expands
    except InputLimitError as exc:
        raise SuiteError(f"{path}: {exc}") from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise SuiteError(f"{path}: cannot read suite: {brief(str(exc))}") from None
    if not isinstance(data, dict) or not isinstance(data.get("tasks"), list) or not data["tasks"]:
        raise SuiteError(f"{path}: a suite needs 'name' and a non-empty 'tasks' list")
    if len(data["tasks"]) > MAX_TASKS:
        raise SuiteError(f"{path}: {len(data['tasks'])} tasks, more than the limit of {MAX_TASKS}")
    unknown_top = set(data) - {"name", "description", "tasks", "realism", "time_limit_scale_m"}
    if unknown_top:
        raise SuiteError(f"{path}: unknown top-level key(s) {brief(sorted(map(str, unknown_top)))}")
    tasks, seen = [], set()
    for i, t in enumerate(data["tasks"]):
        where = f"{path}: tasks[{i}]"
        if not isinstance(t, dict):
            raise SuiteError(f"{where} must be a mapping")
        unknown = set(t) - {"id", "world", "goal", "start", "time_limit", "seed", "realism"}
        if unknown:
            raise SuiteError(f"{where}: unknown key(s) {brief(sorted(map(str, unknown)))}")
        for key in ("id", "world", "goal"):
            if key not in t:
                raise SuiteError(f"{where}: missing '{key}'")
        tid = check_task_id(t["id"], f"{where}: id")
        if tid in seen:
            raise SuiteError(f"{where}: duplicate id {tid!r}")
        seen.add(tid)
        for key in ("world", "goal"):
            if not isinstance(t[key], str | int) or isinstance(t[key], bool) or not 0 < len(str(t[key])) <= 200:
                raise SuiteError(f"{where}: '{key}' must be a non-empty text of at most 200 characters, "
                                 f"got {brief(t[key])}")
        tasks.append(
            Task(
                id=tid,
                world=str(t["world"]),
                goal=str(t["goal"]),
                start=_suite_start(t.get("start"), where),
                time_limit=_suite_number(t.get("time_limit", 900.0), f"{where}: time_limit", 0.0, 86400.0),
                seed=int(_suite_number(t.get("seed", 0), f"{where}: seed", -(2**31), 2**31, integer=True)),
                realism=_suite_realism(t.get("realism", data.get("realism", "easy")), where),
            )
        )
    scale = data.get("time_limit_scale_m")
    if scale is not None:
        scale = _suite_number(scale, f"{path}: time_limit_scale_m", 1.0, 100000.0)
    return Suite(name=str(data.get("name", path.stem)), tasks=tasks, base_dir=path.parent, time_limit_scale_m=scale)


def _suite_realism(value: Any, where: str) -> str:
    """A suite's or task's ``realism:`` (``easy`` or ``paper``)."""
    from reasonnav.errors import brief
    from reasonnav.realism import REALISMS

    if not isinstance(value, str) or value not in REALISMS:
        raise SuiteError(f"{where}: realism must be one of {', '.join(REALISMS)}, got {brief(value)}")
    return value


def _suite_number(value: Any, where: str, lo: float, hi: float, integer: bool = False) -> float:
    """A suite number: int or float (not a boolean or text), finite, within (lo, hi]."""
    from reasonnav.errors import brief

    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if ok and integer and not float(value).is_integer():
        ok = False
    if not ok or not lo < float(value) <= hi:
        kind = "a whole number" if integer else "a number"
        raise SuiteError(f"{where} must be {kind} in ({lo:g}, {hi:g}], got {brief(value)}")
    return float(value)


def _suite_start(value: Any, where: str) -> dict[str, float] | None:
    """A task's ``start``: None or ``{x, y[, yaw, floor]}`` of finite numbers."""
    from reasonnav.errors import brief

    if value is None:
        return None
    if not isinstance(value, dict) or not {"x", "y"} <= set(value) or not set(value) <= {"x", "y", "yaw", "floor"}:
        raise SuiteError(f"{where}: start must be a mapping with x, y and optionally yaw, floor; got {brief(value)}")
    out: dict[str, float] = {}
    for k, v in value.items():
        out[k] = _suite_number(v, f"{where}: start.{k}", -1e4 if k != "floor" else -1001, 1e4, integer=k == "floor")
    if "floor" in out:
        out["floor"] = int(out["floor"])
    return out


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
            fd, tmp = tempfile.mkstemp(dir=cache_dir, prefix=f".{name}.", suffix=".yaml")
            os.close(fd)
            try:  # generated under a unique name, then renamed: a concurrent reader never sees half a file
                dump_floorplan(generate(**kw), tmp)
                os.replace(tmp, out)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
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
    cost: float | None
    failure_reason: str
    causes: list[str]
    wall_time: float
    latency_model: str
    log_path: str
    fingerprint: dict[str, str] = field(default_factory=dict)
    attempt: int = 1
    # Backend accounting (reasonnav.vlm.policy): cost None = unknown price; fallbacks > 0 flags the episode.
    tokens_in: int = 0
    tokens_out: int = 0
    retries: int = 0
    reasks: int = 0
    fallbacks: int = 0
    decision_sources: dict[str, int] = field(default_factory=dict)
    backend_error: str = ""
    realism: str = "easy"
    # Simulator speed (getrusage CPU of the episode) and exact camera-frame re-use, never hidden.
    cpu_time: float = 0.0
    sim_cpu: float = 0.0
    frames_rendered: int = 0
    frames_reused: int = 0
    # Pose estimate: the robot's own SLAM or raw odometry, and the odometry noise preset.
    slam: bool = False
    odometry_noise: str = "default"
    # The episode's time limit (a suite's rule may scale it with the shortest path: scaled_time_limit).
    time_limit: float = PAPER_TIME_LIMIT
    # Skill recoveries by subtree (reasonnav.eplog.recovery_counts): retries and moved approach poses.
    recoveries: dict[str, int] = field(default_factory=dict)


def _backend_for(ablation: str, backend: str) -> str:
    return ablation if ablation in ("closest", "random") else backend


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a temp file with a unique name beside it, then a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


_CODE_VERSION: str | None = None


def code_version() -> str:
    """The package version and a hash of its Python sources (a result of other code is stale)."""
    global _CODE_VERSION
    if _CODE_VERSION is None:
        from reasonnav import __version__

        root = Path(__file__).resolve().parent.parent
        h = hashlib.sha256()
        folders = ("reasonnav", "trees", "behaviors", "skills", "perception", "navigation", "vlm", "prompts", "sim")
        for folder in folders:
            for f in sorted((root / folder).rglob("*")):
                if f.suffix in (".py", ".txt", ".yaml") and f.is_file() and "tests" not in f.parts:
                    h.update(str(f.relative_to(root)).encode())
                    h.update(f.read_bytes())
        _CODE_VERSION = f"{__version__}+{h.hexdigest()[:12]}"
    return _CODE_VERSION


def _world_hash(world: str) -> str:
    """Hash of the world file's content (a built-in world's packaged file)."""
    from reasonnav.sim.floorplan import _read_text

    _, text, _ = _read_text(world)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def episode_fingerprint(task: Task, ablation: str, backend: str, world: str,
                        decision_latency: float | None = None) -> dict[str, str]:
    """What determines one episode's result, in parts (so resume can say which one changed).

    Parts: ``task`` (goal, start, time limit, seed), ``world`` (the file's content hash), ``ablation``,
    ``backend`` (the effective backend and its settings: decision latency, base URL and model for a VLM),
    ``code`` (:func:`code_version`).
    """
    spec = {"goal": task.goal, "start": task.start, "time_limit": float(task.time_limit), "seed": int(task.seed)}
    if task.realism != "easy":  # easy results stored before the field existed stay current
        spec["realism"] = task.realism
    if task.slam:  # likewise: results without SLAM at default noise keep their fingerprint
        spec["slam"] = True
    if task.odometry_noise != "default":
        spec["odometry_noise"] = task.odometry_noise
    eff = _backend_for(ablation, backend)
    settings: dict[str, Any] = {"backend": eff, "decision_latency": decision_latency}
    if eff == "openai":
        settings["base_url"] = os.environ.get("REASONNAV_BASE_URL", "https://api.openai.com/v1")
        settings["model"] = os.environ.get("REASONNAV_MODEL", "gpt-4.1")

    def digest(obj: Any) -> str:
        return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]

    return {"task": digest(spec), "world": _world_hash(world), "ablation": ablation, "backend": digest(settings),
            "code": code_version()}


def stale_parts(stored: dict[str, str] | None, current: dict[str, str]) -> list[str]:
    """Which fingerprint parts differ (all of them, as ``no fingerprint``, for an old result)."""
    if not stored:
        return ["no fingerprint"]
    return [k for k in current if stored.get(k) != current[k]]


def _next_attempt_dir(ep_dir: Path) -> Path:
    """``ep_dir/attempt-N`` with N one more than the attempts already there (created now)."""
    ep_dir.mkdir(parents=True, exist_ok=True)
    n = 1
    for d in ep_dir.glob("attempt-*"):
        tail = d.name.split("-", 1)[1]
        if tail.isdigit():
            n = max(n, int(tail) + 1)
    while True:
        try:
            (ep_dir / f"attempt-{n}").mkdir()
            return ep_dir / f"attempt-{n}"
        except FileExistsError:
            n += 1


def run_one(task: Task, ablation: str, backend: str, out_dir: Path, suite_name: str, world: str,
            decision_latency: float | None = None) -> EpisodeRecord:
    """Run one (task, ablation) episode and write its ``result.json`` (a pure function of its inputs).

    The episode's log goes to a fresh ``<out>/<ablation>/<task>/attempt-N/``; the goal and the start
    are checked against the plan first (an impossible task raises before the clock starts).
    """
    from reasonnav.episode import EpisodeConfig, run_episode
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.goalcheck import check_goal, check_start

    ep_dir = out_dir / ablation / check_task_id(task.id)
    fingerprint = episode_fingerprint(task, ablation, backend, world, decision_latency)
    plan = load_floorplan(world)
    start_floor = None
    if task.start:
        start_floor = check_start(plan, float(task.start["x"]), float(task.start["y"]),
                                  None if task.start.get("floor") is None else int(task.start["floor"]),
                                  float(task.start.get("yaw", 0.0)))
    check_goal(plan, task.goal, start_floor)
    attempt_dir = _next_attempt_dir(ep_dir)
    kwargs: dict[str, Any] = dict(
        world=world,
        goal=task.goal,
        backend=_backend_for(ablation, backend),
        ablation=ablation,
        seed=task.seed,
        time_limit=task.time_limit,
        out_dir=attempt_dir,
        progress=False,
        record="failures",  # a ROS 2 bag of every failed episode (reasonnav.record)
        realism=task.realism,
    )
    sim: dict[str, Any] = {}
    if task.slam:
        sim["slam"] = True
    if task.odometry_noise != "default":
        sim["odometry_noise"] = task.odometry_noise
    if sim:
        kwargs["sim"] = sim
    if task.start:
        from reasonnav.sim.floorplan import Start

        kwargs["start"] = Start(**{**task.start, "floor": start_floor})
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
        cost=None if getattr(res, "cost", 0.0) is None else float(res.cost),
        failure_reason=str(res.failure_reason or ""),
        causes=causes,
        wall_time=float(res.wall_time),
        latency_model="measured" if backend == "openai" and ablation not in ("closest", "random") else "modelled",
        log_path=str(res.log_path),
        fingerprint=fingerprint,
        realism=task.realism,
        attempt=int(attempt_dir.name.split("-", 1)[1]),
        **_backend_fields(getattr(res, "backend_stats", {}) or {}),
        cpu_time=float(getattr(res, "cpu_time", 0.0) or 0.0),
        sim_cpu=float(getattr(res, "sim_cpu_ratio", 0.0) or 0.0),
        frames_rendered=int((getattr(res, "render_stats", {}) or {}).get("rendered", 0)),
        frames_reused=int((getattr(res, "render_stats", {}) or {}).get("reused", 0)),
        slam=task.slam,
        odometry_noise=task.odometry_noise,
        time_limit=float(task.time_limit),
        recoveries=dict(getattr(res, "recoveries", {}) or {}),
    )
    atomic_write(ep_dir / "result.json", json.dumps(asdict(rec), indent=1))
    error = ep_dir / "error.txt"
    if error.exists():  # an earlier attempt's error is history now (its attempt folder keeps its log)
        error.unlink()
    return rec


def _error_record(task: Task, ablation: str, backend: str, out_dir: Path, suite_name: str, message: str,
                  causes: tuple[str, ...] = ("error",)) -> EpisodeRecord:
    """A failed record for an episode that could not run or whose worker died; ``error.txt`` says why.

    No ``result.json`` is written, so the next run retries the episode.
    """
    from reasonnav.errors import shorten

    message = shorten(message, 2000)  # a huge exception text must not become a huge file
    ep_dir = out_dir / ablation / task.id
    try:
        atomic_write(ep_dir / "error.txt", message + "\n")
        log_path = str(ep_dir / "error.txt")
    except OSError:
        log_path = ""
    return EpisodeRecord(
        suite=suite_name, task=task.id, ablation=ablation, backend=_backend_for(ablation, backend),
        success=False, duration=float(task.time_limit), distance=0.0, shortest=None, decisions=0,
        vlm_calls=0, tokens=0, cost=0.0, failure_reason=f"error: {message}", causes=list(causes),
        wall_time=0.0, latency_model="modelled", log_path=log_path, time_limit=float(task.time_limit),
    )


def _run_one_args(args: tuple[Any, ...]) -> EpisodeRecord:
    """Run one episode; an error becomes a failed record (no ``result.json``, so a rerun retries it)."""
    try:
        return run_one(*args)
    except Exception as exc:  # noqa: BLE001 - one broken episode must not stop the suite
        from reasonnav.errors import shorten

        task, ablation, backend, out_dir, suite_name = args[0], args[1], args[2], Path(args[3]), args[4]
        text = shorten(str(exc), 500)
        return _error_record(task, ablation, backend, out_dir, suite_name, f"{type(exc).__name__}: {text}")


# -- dying with the parent ---------------------------------------------------------------------
def die_with_parent(parent_pid: int | None = None, poll: float = 0.5) -> None:
    """Make this process end when its parent does (call first thing in a worker).

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ctypes; everywhere: a daemon thread that
    exits the process when the followed pid is gone (or, for the real parent, when re-parented).

    Args:
        parent_pid: the process to follow (default: the current parent); another process than the
            parent (a Ray driver) is followed by the watch thread alone.
        poll: seconds between checks of the watch thread.
    """
    import signal

    parent_pid = os.getppid() if parent_pid is None else parent_pid
    is_parent = parent_pid == os.getppid()
    if is_parent and sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl
            pass

    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    def gone() -> bool:
        return (is_parent and os.getppid() != parent_pid) or not alive(parent_pid)

    def watch() -> None:
        while True:
            if gone():
                os._exit(70)  # the parent is gone: nobody will read this episode
            time.sleep(poll)

    if gone():
        os._exit(70)  # died before the prctl above took effect
    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _worker_process(conn: Any, parent_pid: int) -> None:
    """Entry point of an episode worker process: run the jobs it is sent, one at a time, until told to stop.

    Each job's record goes back on ``conn``; ``None`` received means stop. Imports and the OCR
    models are loaded once per process instead of once per episode.
    """
    die_with_parent(parent_pid)
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        conn.send(asdict(_run_one_args(job)))


def _ray_episode(job: tuple[Any, ...], driver_pid: int | None) -> EpisodeRecord:
    """A Ray task: the episode in a child process of the Ray worker (it dies with the worker).

    On a local Ray instance (``driver_pid`` set) the task also ends when the driver is gone.
    """
    if driver_pid is not None:
        die_with_parent(driver_pid)
    records = _run_isolated([job], workers=1, on_record=None)
    return records[0]


def _signal_name(code: int | None) -> str:
    import signal

    if code is None or code >= 0:
        return f"exit code {code}"
    try:
        return f"signal {signal.Signals(-code).name}"
    except ValueError:
        return f"signal {-code}"


#: Episodes a worker process runs before it is replaced by a fresh one (``run_suite``'s default).
EPISODES_PER_PROCESS = 8


def _run_isolated(jobs: list[tuple[Any, ...]], workers: int, on_record: Any,
                  episodes_per_process: int = 1) -> list[EpisodeRecord]:
    """Run the jobs in spawned worker processes, at most ``workers`` at a time.

    A worker runs up to ``episodes_per_process`` episodes one after another (1: a fresh process per
    episode), then a fresh one takes its place. A worker that exits without sending its record
    (killed, out of memory, a crash in C code) makes that episode a failed record ``error: worker
    died (...)``; a fresh worker runs the rest.
    """
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")
    per = max(1, int(episodes_per_process))
    pending = list(jobs)
    # sentinel -> [process, connection, job it runs, episodes it has been given]
    running: dict[Any, list[Any]] = {}
    done: list[EpisodeRecord] = []

    def start_worker() -> None:
        job = pending.pop(0)
        conn, child = ctx.Pipe(duplex=True)
        proc = ctx.Process(target=_worker_process, args=(child, os.getpid()), daemon=True, name="episode-worker")
        proc.start()
        child.close()
        conn.send(job)
        running[proc.sentinel] = [proc, conn, job, 1]

    def finish(rec: EpisodeRecord) -> None:
        done.append(rec)
        if on_record is not None:
            on_record(rec)

    def read_record(conn: Any) -> dict[str, Any] | None:
        try:
            return conn.recv() if conn.poll() else None
        except (EOFError, OSError):
            return None

    def record_of(data: dict[str, Any] | None, proc: Any, job: tuple[Any, ...]) -> EpisodeRecord:
        if data is not None:  # a worker started after an edit may know more fields: drop them
            return EpisodeRecord(**{k: v for k, v in data.items() if k in EpisodeRecord.__dataclass_fields__})
        task, ablation, backend, out_dir, suite_name = job[0], job[1], job[2], Path(job[3]), job[4]
        proc.join(timeout=5.0)
        return _error_record(task, ablation, backend, out_dir, suite_name,
                             f"worker died ({_signal_name(proc.exitcode)})")

    try:
        while pending or running:
            while pending and len(running) < max(1, workers):
                start_worker()
            by_conn = {entry[1]: key for key, entry in running.items()}
            for ready in wait(list(running) + list(by_conn)):
                key = by_conn.get(ready, ready)
                if key not in running:
                    continue  # both its connection and its sentinel were ready: handled
                proc, conn, job, given = running[key]
                data = read_record(conn)
                if data is None and proc.is_alive():
                    continue  # the connection woke without a whole record yet
                finish(record_of(data, proc, job))
                if data is not None and proc.is_alive() and given < per and pending:
                    nxt = pending.pop(0)
                    try:
                        conn.send(nxt)
                        running[key] = [proc, conn, nxt, given + 1]
                        continue
                    except (BrokenPipeError, OSError):
                        pending.insert(0, nxt)
                running.pop(key)
                try:
                    conn.send(None)  # stop
                except (BrokenPipeError, OSError):
                    pass
                conn.close()
                proc.join(timeout=30.0)
                if proc.is_alive():
                    proc.kill()
                    proc.join()
    finally:
        for proc, conn, _, _ in running.values():  # interrupted: no orphans
            proc.kill()
            proc.join()
            conn.close()
    return done


# -- one run per --out -------------------------------------------------------------------------
class OutLock:
    """An exclusive ``flock`` on ``<out>/.lock``, released when the process ends (even killed).

    Raises:
        OutputLockedError: another run holds it (its pid is named).
    """

    def __init__(self, out_dir: Path) -> None:
        self.path = Path(out_dir) / ".lock"
        self._fd: int | None = None

    def __enter__(self) -> OutLock:
        import fcntl

        from reasonnav.errors import OutputLockedError

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "?"
            os.close(fd)
            raise OutputLockedError(
                f"another benchmark run (pid {holder}) is writing into {str(self.path.parent)!r}: wait for it, "
                "or use another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


@dataclass
class ResumeReport:
    """What resume found in ``--out``.

    Attributes:
        reused: finished results whose fingerprint matches.
        stale: ``(ablation/task, [changed parts])`` of results rerun because something changed.
        corrupt: results that could not be read, renamed to ``result.json.corrupt-*``.
        retried: episodes whose previous attempt ended in an error (``error.txt``).
        new: episodes never run.
    """

    reused: int = 0
    stale: list[tuple[str, list[str]]] = field(default_factory=list)
    corrupt: list[str] = field(default_factory=list)
    retried: int = 0
    new: int = 0

    def lines(self) -> list[str]:
        """Console lines: counts and reasons (empty when nothing was there before)."""
        if not (self.reused or self.stale or self.corrupt or self.retried):
            return []
        out = [f"resuming: {self.reused} finished episode(s) reused, {len(self.stale)} stale, "
               f"{len(self.corrupt)} corrupt, {self.retried} errored before, {self.new} new"]
        why = Counter(", ".join(parts) for _, parts in self.stale)
        for reason, n in why.most_common():
            out.append(f"  rerun {n} stale result(s): changed {reason}")
        for c in self.corrupt:
            out.append(f"  set aside unreadable {c}")
        return out


def _load_result(path: Path, current: dict[str, str], report: ResumeReport, key: str) -> EpisodeRecord | None:
    """A stored result if it is readable and its fingerprint matches; else None (and why, in ``report``)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        known = set(EpisodeRecord.__dataclass_fields__)
        rec = EpisodeRecord(**{k: v for k, v in data.items() if k in known})  # newer fields: ignored
    except (OSError, UnicodeDecodeError, ValueError, TypeError, AttributeError):
        aside = path.with_name(f"result.json.corrupt-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}")
        os.replace(path, aside)
        report.corrupt.append(str(aside))
        return None
    parts = stale_parts(rec.fingerprint, current)
    if parts:
        report.stale.append((key, parts))
        return None
    report.reused += 1
    return rec


def _ray_init(address: str | None, workers: int, timeout: float = RAY_CONNECT_TIMEOUT) -> Any:
    """``ray.init`` with a connection timeout (a wrong ``--address`` is an error, never a hang)."""
    import socket

    import ray  # optional extra: reasonnav[ray]

    from reasonnav.errors import ClusterConnectError

    if address is None:  # a local Ray instance on this machine, sized like the local executor
        ray.init(num_cpus=max(1, workers), include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
        return ray
    hostport = address.split("://", 1)[-1]
    if address != "auto" and ":" in hostport:
        host, _, port = hostport.rpartition(":")
        try:
            socket.create_connection((host.strip("[]"), int(port)), timeout=min(timeout, 10.0)).close()
        except (OSError, ValueError) as exc:
            raise ClusterConnectError(f"--address {address}: cannot reach the Ray cluster ({exc})") from None
    box: dict[str, BaseException | None] = {}

    def connect() -> None:
        try:
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
            box["error"] = None
        except BaseException as exc:  # noqa: BLE001 - reported to the caller below
            box["error"] = exc

    th = threading.Thread(target=connect, name="ray-connect", daemon=True)
    th.start()
    th.join(timeout)
    if th.is_alive():
        raise ClusterConnectError(f"--address {address}: no answer from the Ray cluster within {timeout:.0f} s")
    if box.get("error") is not None:
        raise ClusterConnectError(f"--address {address}: cannot connect to Ray: {box['error']}") from None
    return ray


def cpu_summary(records: list[EpisodeRecord], wall: float, workers: int) -> str:
    """One line: the episodes' summed process CPU and what it comes to on two fully used cores.

    The episodes' own CPU (``getrusage`` of each episode process) is what a quieter machine would
    also spend; this run's wall time depends on the machine's load and includes episodes kept from
    an earlier run only as zero.
    """
    timed = [r for r in records if r.cpu_time]
    cpu = sum(r.cpu_time for r in timed)
    sim = sum(r.duration for r in timed)
    rate = f", {sim / cpu:.2f} sim s per CPU s" if cpu > 0 else ""
    return (f"CPU: {cpu:.0f} s over {len(timed)} of {len(records)} episodes{rate}; {cpu / 120.0:.1f} min on 2 cores "
            f"fully used; this run took {wall / 60.0:.1f} min of wall on {max(1, workers)} worker(s)")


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
    collected: dict[tuple[str, str], EpisodeRecord] | None = None,
    isolate: bool = True,
    episodes_per_process: int = EPISODES_PER_PROCESS,
) -> list[EpisodeRecord]:
    """Run every task under every ablation; matching finished results in ``out_dir`` are reused.

    Args:
        suite: the tasks.
        ablations: names from :data:`ALL_ABLATIONS`.
        backend: ``offline`` or ``openai`` (``closest`` / ``random`` ablations pick their own).
        out_dir: results folder; ``<out_dir>/<ablation>/<task>/`` per episode (locked while running).
        workers: parallel processes for the local executor.
        executor: ``local`` or ``ray``.
        address: Ray cluster address (``auto``, ``ray://host:10001``); None starts a local Ray.
        decision_latency: modelled seconds per backend call (None: the episode default).
        progress: print a line per finished episode.
        collected: filled with the records as they come (a caller writes tables even if interrupted).
        isolate: run the episodes in worker processes (False: in this process, for debugging).
        episodes_per_process: episodes a worker process runs before a fresh one replaces it (1: a
            process per episode). Reuse saves each episode the imports and the OCR model load.

    Returns:
        One record per (task, ablation), in suite order.

    Raises:
        SuiteError: an unknown or unusable ablation. OutputLockedError: another run holds ``out_dir``.
        ClusterConnectError: the Ray cluster did not answer.
    """
    ablations = list(ablations)
    for a in ablations:
        if a not in ALL_ABLATIONS:
            raise SuiteError(f"unknown ablation {a!r}; choose from {', '.join(ALL_ABLATIONS)}")
        if a in VLM_ONLY_ABLATIONS and backend == "offline":
            raise SuiteError(f"ablation {a!r} removes part of a VLM's input: run it with --backend openai")
    out_dir = Path(out_dir)
    with OutLock(out_dir):
        return _run_locked(suite, ablations, backend, out_dir, workers, executor, address, decision_latency,
                           progress, collected if collected is not None else {}, isolate, episodes_per_process)


def _run_locked(suite: Suite, ablations: list[str], backend: str, out_dir: Path, workers: int, executor: str,
                address: str | None, decision_latency: float | None, progress: bool,
                records: dict[tuple[str, str], EpisodeRecord], isolate: bool,
                episodes_per_process: int = 1) -> list[EpisodeRecord]:
    cache = out_dir / "worlds"
    jobs = []
    report = ResumeReport()
    for task in suite.tasks:
        check_task_id(task.id)
        world = resolve_world(task.world, suite.base_dir, cache)
        if task.goal.startswith("auto-"):
            task = Task(**{**asdict(task), "goal": resolve_goal(task.goal, world, task.start)})
        if suite.time_limit_scale_m is not None:  # the suite's rule, the same for every task
            limit = scaled_time_limit(task.time_limit, shortest_path_length(world, task), suite.time_limit_scale_m)
            task = Task(**{**asdict(task), "time_limit": limit})
        for a in ablations:
            ep_dir = out_dir / a / task.id
            result = ep_dir / "result.json"
            rec = None
            if result.exists():
                current = episode_fingerprint(task, a, backend, world, decision_latency)
                rec = _load_result(result, current, report, f"{a}/{task.id}")
            elif (ep_dir / "error.txt").exists():
                report.retried += 1
            else:
                report.new += 1
            if rec is not None:
                records[(task.id, a)] = rec
            else:
                jobs.append((task, a, backend, out_dir, suite.name, world, decision_latency))
    if progress:
        for line in report.lines():
            print(line, flush=True)
    n_total = len(records) + len(jobs)

    def _report(rec: EpisodeRecord) -> None:
        records[(rec.task, rec.ablation)] = rec
        if progress:
            verdict = "ok  " if rec.success else "FAIL"
            print(
                f"[{len(records):3d}/{n_total}] {verdict} {rec.ablation:16s} {rec.task:10s} "
                f"{rec.duration:6.1f} s {rec.distance:6.1f} m {rec.failure_reason}",
                flush=True,
            )

    if executor == "ray" and jobs:
        ray = _ray_init(address, workers)
        remote = ray.remote(_ray_episode)
        driver = os.getpid() if address is None else None
        pending = [remote.remote(j, driver) for j in jobs]
        by_ref = dict(zip(pending, jobs, strict=True))
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                rec = ray.get(ready[0])
            except Exception as exc:  # noqa: BLE001 - a lost Ray worker is one failed episode
                j = by_ref[ready[0]]
                rec = _error_record(j[0], j[1], j[2], Path(j[3]), j[4], f"worker died (ray: {type(exc).__name__})")
            _report(rec)
    elif isolate:
        _run_isolated(jobs, workers, _report, episodes_per_process)
    else:
        for j in jobs:
            _report(_run_one_args(j))
    return [records[(t.id, a)] for t in suite.tasks for a in ablations if (t.id, a) in records]


# -- metrics ---------------------------------------------------------------------------------
def shortest_path_length(world: str, task: Task) -> float | None:
    """Length in metres of the true shortest path from the start to where the goal label is read.

    Computed on the floor plan's true free space (doors open) with the same planner the robot
    uses, to the goal door's corridor-side point; a goal on another floor adds the walk to an
    elevator serving both floors and from it on the goal floor (the ride itself is no distance).
    None when the goal is not a room of the plan or no elevator joins the two floors.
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

    def leg(level: int, a: tuple[float, float], b: tuple[float, float]) -> float | None:
        mask, origin = free_space(plan, level, resolution=0.1)
        data = (~mask).astype("int8") * 100
        grid = OccupancyGrid(data=data, resolution=0.1, origin=origin)
        path = plan_path(grid, Pose2D(a[0], a[1]), b)
        return None if path is None else float(path_length(path))

    gx, gy, _ = room_door_outside(room, plan.wall_thickness)
    sxy, level0 = (float(start["x"]), float(start["y"])), int(start["floor"])
    if level0 == floor.level:
        return leg(level0, sxy, (gx, gy))
    # Another floor: to an elevator serving both floors, ride (no metres), on to the goal door.
    from reasonnav.sim.layout import door_outside

    best: float | None = None
    for e in plan.elevators:
        if level0 not in e.floors or floor.level not in e.floors:
            continue
        ex, ey, _ = door_outside(e.rect, e.door, plan.wall_thickness)
        a, b = leg(level0, sxy, (ex, ey)), leg(floor.level, (ex, ey), (gx, gy))
        if a is not None and b is not None and (best is None or a + b < best):
            best = a + b
    return best


def classify_failure(log_path: Path, world: str, task: Task) -> list[str]:
    """Top-3 failure causes of a failed episode, from evidence (moved to :mod:`reasonnav.failures`)."""
    from reasonnav.failures import classify_failure as _classify

    return _classify(log_path, world, task)


def _mentions_target(text: str, goal: str) -> bool:
    """Whether a text names the goal by number or range (:func:`reasonnav.failures._mentions_target`)."""
    from reasonnav.failures import _mentions_target as _mentions

    return _mentions(text, goal)


def _backend_fields(stats: dict[str, Any]) -> dict[str, Any]:
    """EpisodeRecord's backend columns from an episode's ``backend_stats``."""
    return {
        "tokens_in": int(stats.get("tokens_in", 0) or 0),
        "tokens_out": int(stats.get("tokens_out", 0) or 0),
        "retries": int(stats.get("retries", 0) or 0),
        "reasks": int(stats.get("reasks", 0) or 0),
        "fallbacks": int(stats.get("fallbacks", 0) or 0),
        "decision_sources": dict(stats.get("decision_sources", {}) or {}),
        "backend_error": str(stats.get("stopped", "") or ""),
    }


def _cost_sum(records: list[EpisodeRecord]) -> float | str:
    """Total cost, or ``unknown`` when any episode's price is unknown."""
    costs = [r.cost for r in records]
    return "unknown" if any(c is None for c in costs) else float(sum(c for c in costs if c is not None))


def _recoveries_text(rs: list[EpisodeRecord]) -> str:
    """Skill recoveries over episodes: ``4 in 3 episodes (Press call (recovery) 1, approach moved 3)``."""
    from reasonnav.eplog import format_recoveries

    total: Counter[str] = Counter()
    for r in rs:
        total.update(r.recoveries)
    return format_recoveries(dict(total), episodes=sum(1 for r in rs if r.recoveries))


def summarise(records: list[EpisodeRecord]) -> list[dict[str, Any]]:
    """One row per ablation: the paper's metrics (failures counted as 900 s and 100 m) and SPL.

    Backend columns: tokens in / out, retries, re-asks, fallbacks and how many episodes had any
    (``fallback_episodes``; such episodes did not run on the backend named alone), cost
    (``unknown`` when a price is unknown). Skill recoveries (``recoveries``, ``recoveries_text``):
    retried subtrees and moved approach poses, by kind.
    """
    from reasonnav.failures import record_metrics

    rows = []
    for ablation in dict.fromkeys(r.ablation for r in records):
        rs = [r for r in records if r.ablation == ablation]
        n = len(rs)
        succ = [r for r in rs if r.success]
        # Pose error and map IoU are their own columns (never folded into a failure cause).
        quality = [record_metrics(r.log_path) for r in rs]
        pose_errs = [m.pose_error_max for m in quality if m.pose_error_max is not None]
        ious = [m.map_iou for m in quality if m.map_iou is not None]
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
                "success_900_rate": (100.0 * sum(1 for r in succ if r.duration <= PAPER_TIME_LIMIT) / n
                                     if n else 0.0),
                "scaled_limits": sum(1 for r in rs if r.time_limit > PAPER_TIME_LIMIT),
                "avg_duration_s": sum(dur) / n if n else 0.0,
                "avg_distance_m": sum(dist) / n if n else 0.0,
                "spl": sum(spl_terms) / len(spl_terms) if spl_terms else float("nan"),
                "decisions": sum(r.decisions for r in rs) / n if n else 0.0,
                "vlm_calls": sum(r.vlm_calls for r in rs) / n if n else 0.0,
                "tokens": sum(r.tokens for r in rs),
                "tokens_in": sum(r.tokens_in for r in rs),
                "tokens_out": sum(r.tokens_out for r in rs),
                "retries": sum(r.retries for r in rs),
                "reasks": sum(r.reasks for r in rs),
                "fallbacks": sum(r.fallbacks for r in rs),
                "fallback_episodes": sum(1 for r in rs if r.fallbacks),
                "fallbacks_text": (f"{sum(r.fallbacks for r in rs)} in {sum(1 for r in rs if r.fallbacks)} of {n} "
                                   "episodes (!)") if any(r.fallbacks for r in rs) else "0",
                "recoveries": sum(sum(r.recoveries.values()) for r in rs),
                "recoveries_text": _recoveries_text(rs),
                "cost_usd": _cost_sum(rs),
                "latency": ",".join(sorted({r.latency_model for r in rs})),
                "pose_error_m": sum(pose_errs) / len(pose_errs) if pose_errs else "-",
                "map_iou": sum(ious) / len(ious) if ious else "-",
                "sim_cpu": (sum(r.duration for r in rs if r.cpu_time) / sum(r.cpu_time for r in rs)
                            if any(r.cpu_time for r in rs) else "-"),
                "frames_reused_pct": (100.0 * sum(r.frames_reused for r in rs)
                                      / max(sum(r.frames_rendered + r.frames_reused for r in rs), 1)
                                      if any(r.frames_rendered for r in rs) else "-"),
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
    ("success_900_rate", "Success in 900 s (%)", ".2f"),
    ("scaled_limits", "Limits > 900 s", "d"),
    ("avg_duration_s", "Duration (s)", ".2f"),
    ("avg_distance_m", "Distance Traveled (m)", ".2f"),
    ("spl", "SPL", ".3f"),
    ("decisions", "Decisions", ".1f"),
    ("vlm_calls", "Backend calls", ".1f"),
    ("tokens_in", "Tokens in", "d"),
    ("tokens_out", "Tokens out", "d"),
    ("retries", "Retries", "d"),
    ("reasks", "Re-asks", "d"),
    ("fallbacks_text", "Fallbacks", ""),
    ("recoveries_text", "Skill recoveries", ""),
    ("cost_usd", "Cost ($)", ".2f"),
    ("latency", "Latency", ""),
    ("pose_error_m", "Max pose error (m)", ".2f"),
    ("map_iou", "Map IoU", ".2f"),
    ("sim_cpu", "Sim s / CPU s", ".2f"),
    ("frames_reused_pct", "Frames re-used (%)", ".1f"),
]
FAILURE_COLUMNS = [("cause", "Failure Cause", ""), ("count", "Count", "d"), ("percentage", "Percentage", ".2f")]


def fallback_section(records: list[EpisodeRecord]) -> str:
    """Markdown naming every episode in which a backend call fell back ("" when none did)."""
    flagged = [r for r in records if r.fallbacks or r.backend_error]
    if not flagged:
        return ""
    lines = ["", "## Episodes with backend fallbacks or a stopped backend", ""]
    for r in flagged:
        sources = ", ".join(f"{k} {v}" for k, v in sorted(r.decision_sources.items())) or "no decisions"
        lines.append(f"- {r.ablation}/{r.task}: {r.fallbacks} fallback(s); decisions: {sources}"
                     + (f"; {r.backend_error}" if r.backend_error else ""))
    return "\n".join(lines) + "\n"


def write_outputs(records: list[EpisodeRecord], out_dir: Path, plots: bool = True) -> dict[str, Path]:
    """Write the tables as markdown / CSV / JSONL, and plots (success bars, trajectory overlays)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summarise(records)
    fails = failure_table(records)
    paths = {"markdown": out_dir / "tables.md", "csv": out_dir / "summary.csv", "jsonl": out_dir / "episodes.jsonl"}
    paths["markdown"].write_text(
        "## Navigation results\n\n" + markdown_table(rows, MAIN_COLUMNS) + "\n\n## Failure causes (top 3 per failed "
        "episode)\n\n" + markdown_table(fails, FAILURE_COLUMNS) + "\n" + fallback_section(records),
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
    from reasonnav.report import write_suite_report

    paths["html"] = write_suite_report(records, out_dir)  # index.html: tables, plots, a page per episode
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
        drawn = 0
        for r in records:
            if r.task != task:
                continue
            pts = _trajectory_from_log(Path(r.log_path))
            if pts:
                xs, ys = zip(*pts, strict=False)
                ax.plot(xs, ys, label=f"{r.ablation} ({'ok' if r.success else 'fail'})", linewidth=1.2)
                drawn += 1
        ax.set_aspect("equal")
        ax.set_title(f"task {task}")
        if drawn:
            ax.legend(fontsize=7)
        else:  # say so rather than draw an empty frame
            ax.text(0.5, 0.5, "no poses in the episode logs", ha="center", va="center", transform=ax.transAxes)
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
    p.add_argument("--realism", choices=["easy", "paper"], help="run every task in this realism preset (default: "
                   "each task's own realism: field, else easy; see docs/benchmark.md)")
    p.add_argument("--slam", action="store_true", help="every task with the robot's own SLAM estimating pose and map "
                   "(`reasonnav run --slam`; part of each result's fingerprint)")
    p.add_argument("--odometry-noise", default="default", choices=["default", "harsh"],
                   help="simulated odometry noise preset for every task (`reasonnav run --odometry-noise`)")
    p.add_argument("--episodes-per-process", type=int, default=EPISODES_PER_PROCESS,
                   help=f"episodes a worker process runs before a fresh one replaces it (default "
                   f"{EPISODES_PER_PROCESS}; 1: a fresh process per episode)")
    p.add_argument("--no-plots", action="store_true", help="skip matplotlib plots")
    args = p.parse_args(argv)
    from reasonnav.errors import ArgumentError, TaskIdError, brief

    if args.workers < 1 or args.workers > 256:
        raise ArgumentError(f"--workers must be in 1..256, got {args.workers}")
    if args.episodes_per_process < 1:
        raise ArgumentError(f"--episodes-per-process must be >= 1, got {args.episodes_per_process}")
    suite = load_suite(args.suite)
    if args.tasks:
        wanted = [w.strip() for w in args.tasks.split(",") if w.strip()]
        known = {t.id for t in suite.tasks}
        unknown = [w for w in wanted if w not in known]
        if unknown or not wanted:
            raise TaskIdError(f"--tasks: {brief(unknown or args.tasks)} not in suite {suite.name!r} "
                              f"(its tasks: {brief(sorted(known))})")
        suite.tasks = [t for t in suite.tasks if t.id in set(wanted)]
    if args.realism:
        for t in suite.tasks:
            t.realism = args.realism
    for t in suite.tasks:
        t.slam, t.odometry_noise = bool(args.slam), args.odometry_noise
    out = Path(args.out or f"runs/bench/{suite.name}-{args.backend}")
    if out.exists() and not out.is_dir():
        from reasonnav.errors import OutputPathError

        raise OutputPathError(f"--out {str(out)!r} is a file, not a folder")
    # Every task is checked before any episode runs (the checks of `reasonnav suite validate`).
    from reasonnav.sim.validate import check_suite

    problems = check_suite(suite, cache_dir=out / "worlds")
    for f in problems:
        print("  " + f.line(), file=sys.stderr if f.severity == "error" else sys.stdout, flush=True)
    if any(f.severity == "error" for f in problems):
        n = sum(1 for f in problems if f.severity == "error")
        raise SuiteError(f"suite {suite.name!r}: {n} problem(s) listed above; nothing was run "
                         f"(check with: reasonnav suite validate {args.suite})")
    ablations = [a.strip() for a in args.ablations.split(",") if a.strip()]
    collected: dict[tuple[str, str], EpisodeRecord] = {}
    t_start = time.perf_counter()
    try:
        records = run_suite(suite, ablations, args.backend, out, args.workers, args.executor, args.address,
                            args.decision_latency, collected=collected,
                            episodes_per_process=args.episodes_per_process)
    except KeyboardInterrupt:
        records = [collected[(t.id, a)] for t in suite.tasks for a in ablations if (t.id, a) in collected]
        if records:  # tables of what finished, then the usual exit code for Ctrl-C
            paths = write_outputs(records, out, plots=False)
            print(f"\ninterrupted: tables of {len(records)} finished episode(s) in {paths['markdown']}", flush=True)
        raise
    paths = write_outputs(records, out, plots=not args.no_plots)
    print()
    print(f"suite {suite.name} ({len(suite.tasks)} tasks), backend {args.backend}")
    print(markdown_table(summarise(records), MAIN_COLUMNS))
    print()
    print(markdown_table(failure_table(records), FAILURE_COLUMNS))
    print()
    print(cpu_summary(records, time.perf_counter() - t_start, args.workers))
    for k, v in paths.items():
        print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
