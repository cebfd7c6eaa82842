"""``reasonnav bench sim``: simulated seconds per CPU second, and where the CPU goes.

Each case runs one delivery episode in a fresh child process. Speed is the episode's robot time
over the CPU time of that process (``getrusage``: user + system, every thread), so a loaded machine
does not skew it the way wall time does. The per-component table comes from wrapping the
components' entry points with a thread-CPU accountant (``time.thread_time``, exclusive of nested
components); what no wrapper covers (the tree, physics queries, Python glue) is "other".

Cases: the hospital's h01 task with the default settings, the same with a setting turned off where
one exists (``--baseline no-reuse``: every camera frame rendered), and a delivery in a generated
800-room building with a bounded time limit (its figure is the ratio, not success).
"""

from __future__ import annotations

import argparse
import functools
import importlib
import multiprocessing as mp
import queue as queue_mod
import resource
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

#: (component name, dotted paths of the functions or methods that make it up).
COMPONENTS: list[tuple[str, tuple[str, ...]]] = [
    # Reading and checking the plan file, building the world and the robot (mapper, people, lifts).
    ("world build (once)", ("reasonnav.sim.floorplan.load_floorplan", "reasonnav.sim.robot.SimRobot.__init__",
                            "reasonnav.sim.world.SimWorld.__init__")),
    ("camera render", ("reasonnav.sim.world.SimWorld.render",)),
    ("lidar ray casting", ("reasonnav.sim.robot.SimRobot._lidar",)),
    ("detector", ("reasonnav.perception.sim_detector.SimDetector.detect",
                  "reasonnav.perception.hog.HogPersonDetector.detect")),
    ("filters (3D placement)", ("reasonnav.perception.filters.filter_detection",)),
    ("tracker + memory bank", ("reasonnav.perception.tracker.Tracker.update",)),
    ("mapping: scan integration", ("reasonnav.navigation.mapping.OccupancyMapper.integrate",)),
    ("mapping: grid snapshot", ("reasonnav.navigation.mapping.OccupancyMapper.grid",)),
    # Only with SimConfig.slam (0 otherwise); its scan integration is counted under "mapping" above.
    ("SLAM (matching, pose graph)", ("reasonnav.navigation.slam.Slam2D.update",)),
    ("inflation", ("reasonnav.navigation.costmap.inflate",)),
    ("planner", ("reasonnav.navigation.planner.plan_path",)),
    ("frontiers", ("reasonnav.perception.frontiers.extract_frontiers",)),
    ("OCR (labels, signs)", ("reasonnav.vlm.ocr.read_label", "reasonnav.vlm.ocr.read_sign")),
    ("reasoner", ("reasonnav.vlm.reasoner.SymbolicReasoner.choose",)),
    ("map pictures", ("reasonnav.perception.map_image.render_decision_map",
                      "reasonnav.perception.map_image.render_facing_map", "reasonnav.perception.map_image.save_png")),
    ("episode log", ("reasonnav.eplog.EpisodeLog.write",)),
]

#: Targets of issue 11 (per core: one process on one core).
TARGET_HOSPITAL_SIM_CPU = 10.0
TARGET_SIZE_RATIO = 1.3
TARGET_RSS_MB = 500.0


class CpuAccountant:
    """Exclusive thread-CPU seconds per component.

    A wrapped call's CPU time (``time.thread_time`` of the calling thread) minus that of wrapped
    calls nested inside it is added to its component, so the components never overlap.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._local = threading.local()
        self._lock = threading.Lock()
        self.instrumented: list[str] = []
        self.missing: list[str] = []

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` with its CPU time charged to ``name``."""

        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            stack = getattr(self._local, "stack", None)
            if stack is None:
                stack = self._local.stack = []
            t0 = time.thread_time()
            stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                children = stack.pop()
                elapsed = time.thread_time() - t0
                if stack:
                    stack[-1] += elapsed
                with self._lock:
                    self.seconds[name] = self.seconds.get(name, 0.0) + elapsed - children
                    self.calls[name] = self.calls.get(name, 0) + 1

        timed.__reasonnav_timed__ = True  # type: ignore[attr-defined]
        return timed

    def install(self, components: list[tuple[str, tuple[str, ...]]] = COMPONENTS) -> None:
        """Wrap every listed function or method (module functions also where they were imported by name)."""
        for name, paths in components:
            for path in paths:
                if self._install_one(name, path):
                    self.instrumented.append(path)
                else:
                    self.missing.append(path)

    def _install_one(self, name: str, path: str) -> bool:
        parts = path.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            try:
                owner: Any = importlib.import_module(".".join(parts[:cut]))
            except ImportError:
                continue
            try:
                for attr in parts[cut:-1]:
                    owner = getattr(owner, attr)
                orig = getattr(owner, parts[-1])
            except AttributeError:
                return False
            if getattr(orig, "__reasonnav_timed__", False):
                return True
            timed = self.wrap(name, orig)
            setattr(owner, parts[-1], timed)
            if isinstance(owner, type):
                return True
            # A module function: also replace the references other modules took with ``from x import f``.
            for mod in list(sys.modules.values()):
                if mod is None or mod is owner or not getattr(mod, "__name__", "").startswith("reasonnav"):
                    continue
                for key, value in list(vars(mod).items()):
                    if value is orig:
                        setattr(mod, key, timed)
            return True
        return False


def _import_everything() -> None:
    """Load the modules whose functions are imported by name, so every reference gets wrapped."""
    for mod in ("reasonnav.episode", "reasonnav.trees.root", "reasonnav.behaviors.choose_landmark",
                "reasonnav.perception.stream", "reasonnav.navigation.navigator", "reasonnav.vlm.offline",
                "reasonnav.skills.registry"):
        try:
            importlib.import_module(mod)
        except ImportError:
            pass


def _cpu() -> float:
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def _probe(case: dict[str, Any], queue: Any) -> None:
    """Child process: one instrumented episode; puts its figures on ``queue``."""
    try:
        _import_everything()
        acct = CpuAccountant()
        acct.install()
        from reasonnav.episode import EpisodeConfig, run_episode

        if case.get("warmup"):  # compile (or load) the planner's kernels too: a 3 s episode may not plan
            from reasonnav.navigation import planner

            planner.warmup()

        with tempfile.TemporaryDirectory(prefix="reasonnav_bench_sim_") as tmp:
            world = case["world"]
            if case.get("generate"):
                from reasonnav.sim.floorplan import dump_floorplan
                from reasonnav.sim.generator import generate

                plan = generate(**case["generate"])
                world = str(Path(tmp) / "building.yaml")
                dump_floorplan(plan, world)
            cfg = EpisodeConfig(world=world, goal=case["goal"], start=case.get("start"), seed=case.get("seed", 0),
                                time_limit=case["time_limit"], out_dir=Path(tmp) / "episode", progress=False,
                                sim=dict(case.get("sim", {})))
            cpu0, wall0 = _cpu(), time.perf_counter()
            res = run_episode(cfg)
            cpu, wall = _cpu() - cpu0, time.perf_counter() - wall0
        sim_time = res.duration  # robot-clock seconds, every one of them simulated (decision latency included)
        queue.put({
            "name": case["name"], "success": res.success, "failure": res.failure_reason,
            "duration": res.duration, "sim_time": sim_time, "cpu": cpu, "wall": wall,
            "sim_cpu": sim_time / cpu if cpu > 0 else 0.0,
            "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "render": res.render_stats, "components": dict(acct.seconds), "calls": dict(acct.calls),
            "missing": acct.missing, "distance": res.distance, "decisions": res.decisions,
        })
    except Exception as exc:  # noqa: BLE001 - reported by the parent as this case's error
        queue.put({"name": case["name"], "error": f"{type(exc).__name__}: {exc}"[:400]})


def await_result(proc: Any, queue: Any, name: str, timeout: float) -> dict[str, Any]:
    """The result a case's process puts on ``queue``, or an error as soon as it has died without one.

    Polled once a second, so a child killed or crashed before posting is reported at once instead of
    after the whole ``timeout``.
    """
    waited = 0.0
    while True:
        try:
            return queue.get(timeout=1.0)
        except queue_mod.Empty:
            waited += 1.0
        if not proc.is_alive():
            try:
                return queue.get(timeout=1.0)  # posted just before it exited
            except queue_mod.Empty:
                return {"name": name, "error": f"no result (the case's process exited with code {proc.exitcode})"}
        if waited >= timeout:
            return {"name": name, "error": f"no result within {timeout:.0f} s"}


def run_case(case: dict[str, Any], timeout: float = 3600.0) -> dict[str, Any]:
    """Run one case in a fresh spawned process and return its figures (or ``{"error": ...}``)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_probe, args=(case, queue), daemon=True)
    proc.start()
    try:
        return await_result(proc, queue, case["name"], timeout)
    finally:
        proc.join(timeout=30)
        if proc.is_alive():
            proc.kill()


def _check(ok: bool) -> str:
    return "meets" if ok else "BELOW TARGET"


def print_report(results: list[dict[str, Any]], out: TextIO = sys.stdout) -> list[str]:
    """Print the case table and the per-component CPU table; return the targets missed."""
    missed: list[str] = []
    print(f"{'case':34s} {'ok':>3s} {'sim s':>7s} {'CPU s':>7s} {'sim/CPU':>8s} {'ratio':>6s} {'RSS MB':>7s} "
          f"{'frames':>7s} {'re-used':>8s} {'scans':>6s} {'re-used':>8s}", file=out)
    base = next((r for r in results if "error" not in r), None)
    for r in results:
        if "error" in r:
            print(f"{r['name']:34s} ERROR {r['error']}", file=out)
            missed.append(f"{r['name']}: {r['error']}")
            continue
        rs = r["render"]
        frames = int(rs.get("rendered", 0) + rs.get("reused", 0))
        print(f"{r['name']:34s} {'yes' if r['success'] else 'no':>3s} {r['sim_time']:7.1f} {r['cpu']:7.1f} "
              f"{r['sim_cpu']:8.2f} {r['sim_cpu'] / base['sim_cpu']:6.2f} {r['peak_rss_mb']:7.0f} {frames:7d} "
              f"{int(rs.get('reused', 0)):8d} {int(rs.get('scans_cast', 0) + rs.get('scans_reused', 0)):6d} "
              f"{int(rs.get('scans_reused', 0)):8d}", file=out)
    ok = [r for r in results if "error" not in r]
    if not ok:
        return missed
    names = [n for n, _ in COMPONENTS]
    print("\nCPU by component (exclusive seconds and share of the episode process's CPU)", file=out)
    print(f"{'component':28s} " + " ".join(f"{r['name'][:22]:>22s}" for r in ok), file=out)
    for name in names + ["other (tree, physics, glue)"]:
        cells = []
        for r in ok:
            sec = r["components"].get(name, 0.0) if name in names else r["cpu"] - sum(r["components"].values())
            cells.append(f"{sec:9.1f} s {100 * sec / max(r['cpu'], 1e-9):5.1f} % ")
        print(f"{name:28s} " + " ".join(f"{c:>22s}" for c in cells), file=out)
    missing = sorted({m for r in ok for m in r.get("missing", [])})
    if missing:
        print(f"(not instrumented, not found in this version: {', '.join(missing)})", file=out)
    print("\ntargets (issue 11):", file=out)
    hosp = next((r for r in ok if r["name"].startswith("hospital h01 default")), None)
    big = next((r for r in ok if r["name"].startswith("generated")), None)
    if hosp is not None:
        good = hosp["sim_cpu"] >= TARGET_HOSPITAL_SIM_CPU
        print(f"  hospital h01 sim/CPU {hosp['sim_cpu']:.2f}x (target >= {TARGET_HOSPITAL_SIM_CPU:g}x): {_check(good)}",
              file=out)
        missed += [] if good else ["hospital sim/CPU"]
        good = hosp["peak_rss_mb"] <= TARGET_RSS_MB
        print(f"  hospital h01 peak RSS {hosp['peak_rss_mb']:.0f} MB (target <= {TARGET_RSS_MB:g} MB): {_check(good)}",
              file=out)
        missed += [] if good else ["hospital peak RSS"]
        if big is not None:
            ratio = hosp["sim_cpu"] / max(big["sim_cpu"], 1e-9)
            good = ratio <= TARGET_SIZE_RATIO
            print(f"  {big['name']}: sim/CPU {big['sim_cpu']:.2f}x, the hospital's is {ratio:.2f}x of it "
                  f"(target <= {TARGET_SIZE_RATIO:g}x): {_check(good)}", file=out)
            steady = [r["sim_time"] / max(r["cpu"] - r["components"].get("world build (once)", 0.0), 1e-9)
                      for r in (hosp, big)]
            print(f"  per simulated second once built (world build left out): hospital {steady[0]:.2f}x, "
                  f"{big['name']} {steady[1]:.2f}x, ratio {steady[0] / max(steady[1], 1e-9):.2f}x", file=out)
            missed += [] if good else ["size growth"]
    return missed


def _cases(args: argparse.Namespace) -> list[dict[str, Any]]:
    from reasonnav.cli import parse_stream, sim_overrides

    stream = parse_stream(args.stream) if args.stream else None
    sim = sim_overrides(stream)
    h01 = {"world": "hospital", "goal": "3027", "start": {"floor": 3, "x": 2.5, "y": 1.2, "yaw": 0.0},
           "time_limit": args.time_limit}
    tag = f" {args.stream}" if args.stream else ""
    cases = [] if args.skip_hospital else [dict(h01, name=f"hospital h01 default{tag}", sim=sim)]
    for b in ([] if args.skip_hospital else args.baseline):
        if b == "no-reuse":
            cases.append(dict(h01, name=f"hospital h01 no frame re-use{tag}", sim=dict(sim, reuse_frames=False)))
        elif b == "320x240":
            cases.append(dict(h01, name="hospital h01 stream 320x240@5",
                                  sim={"camera_width": 320, "camera_height": 240, "camera_rate": 5.0}))
    if args.rooms > 0:
        cases.append({"name": f"generated {args.rooms}-room building", "world": "", "goal": None,
                      "generate": {"seed": args.building_seed, "rooms": args.rooms, "floors": 1},
                      "time_limit": args.big_time_limit, "sim": sim})
    return cases


def _big_goal(case: dict[str, Any]) -> dict[str, Any]:
    """Pick the generated building's goal: the middle room of its list (the robot is not told where it is)."""
    from reasonnav.sim.generator import generate

    plan = generate(**case["generate"])
    rooms = [r for f in plan.floors for r in f.rooms]
    case = dict(case)
    case["goal"] = rooms[len(rooms) // 2].number
    return case


def main(argv: list[str] | None = None) -> int:
    """``reasonnav bench sim [options]``."""
    p = argparse.ArgumentParser(
        prog="reasonnav bench sim",
        description="Simulated seconds per CPU second (getrusage of the episode process, not wall time) of the "
        "hospital h01 delivery and of a generated 800-room building, each in a fresh process, with the CPU of "
        "each component (render, lidar, detector, filters, tracker, mapping, inflation, planner, frontiers, OCR, "
        "reasoner, pictures, log) and a same-run baseline with a setting turned off.",
    )
    p.add_argument("--baseline", action="append", choices=["no-reuse", "320x240"],
                   help="same-run baselines: no-reuse (render every frame and cast every scan), 320x240 (the "
                   "stream size before 160x120 became the default); default: both")
    p.add_argument("--no-baseline", action="store_true", help="skip the baseline episode")
    p.add_argument("--stream", metavar="WxH@HZ", help="detection stream for the measured cases (default: the "
                   "simulator's)")
    p.add_argument("--time-limit", type=float, default=900.0, help="h01 time limit, robot seconds (default 900)")
    p.add_argument("--rooms", type=int, default=800, help="rooms of the generated building (0 skips it)")
    p.add_argument("--building-seed", type=int, default=1, help="generator seed (default 1)")
    p.add_argument("--big-time-limit", type=float, default=240.0,
                   help="robot seconds of the generated-building episode (default 240)")
    p.add_argument("--skip-hospital", action="store_true", help="only the generated building")
    p.add_argument("--strict", action="store_true", help="exit 1 when a target is missed")
    p.add_argument("--no-warmup", action="store_true",
                   help="skip the warm-up episode (a 3 s h01 run first, so the numba kernels of the planner and "
                   "mapper are compiled once into their on-disk cache instead of inside the first measured case)")
    args = p.parse_args(argv)
    args.baseline = [] if args.no_baseline else (args.baseline or ["no-reuse", "320x240"])
    try:
        cases = _cases(args)
    except argparse.ArgumentTypeError as exc:
        p.error(str(exc))
    results = []
    t0 = time.perf_counter()
    if not args.no_warmup and cases:
        warm = dict(next((c for c in cases if not c.get("generate")), cases[0]), name="warm-up", time_limit=3.0,
                    warmup=True)
        if warm.get("generate"):
            warm = _big_goal(warm)
        out = run_case(warm)
        print(f"warm-up: {out.get('cpu', 0.0):.1f} s CPU (a 3 s episode: numba kernels compiled or loaded "
              f"from their cache, not counted in any case)" if "error" not in out else
              f"warm-up: {out['error']} (the first case may include compiling the numba kernels)", flush=True)
    for case in cases:
        if case.get("generate"):
            case = _big_goal(case)
        print(f"running: {case['name']} (goal {case['goal']}, limit {case['time_limit']:.0f} s) ...", flush=True)
        results.append(run_case(case))
    print(f"\nbench sim: {len(results)} episodes, {time.perf_counter() - t0:.0f} s wall\n")
    missed = print_report(results)
    return 1 if (args.strict and missed) else 0


if __name__ == "__main__":
    sys.exit(main())
