"""The ``reasonnav`` command line.

Every subcommand imports what it needs lazily, so ``reasonnav --help`` is instant.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

EPILOG = """examples:
  reasonnav run --world hospital --goal 3027          deliver to room 3027 (offline, no key)
  reasonnav run --world hospital --goal "Dr. Lee"     find a staff member's office
  reasonnav explore --world hospital --seed 1         map a floor by closest-frontier exploration
  reasonnav world show hospital --out out/hospital    floor-plan picture and a camera frame
  reasonnav world validate my_building.yaml         every authoring check, each problem with a fix
  reasonnav suite validate my_suite.yaml            check every task before running it
  reasonnav world generate --seed 3 --rooms 200 --floors 2 --out big.yaml
  reasonnav tree --out out/tree                       print the behaviour tree, write dot/svg/png
  reasonnav run --goal 3027 --record bag --view       record a ROS 2 bag and watch live in Foxglove
  reasonnav report runs/hospital-3027-full-s0         one HTML page: map, decisions, what was read
  reasonnav bench nav                                 planner / frontier / sim speed ratios
  reasonnav bench episodes --suite hospital           the paper's tables
"""


class CliError(Exception):
    """A user error: printed as one line, exit code 2."""


def _progress(line: str) -> None:
    print(line, flush=True)


# -- world -----------------------------------------------------------------------------------
def _cmd_world_show(args: argparse.Namespace) -> int:
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.show import show_world

    plan = load_floorplan(args.world)
    paths = show_world(plan, Path(args.out))
    for p in paths:
        print(p)
    return 0


def _cmd_world_list(args: argparse.Namespace) -> int:
    from reasonnav.sim.floorplan import list_worlds

    for name in list_worlds():
        print(name)
    return 0


def _cmd_world_validate(args: argparse.Namespace) -> int:
    from reasonnav.sim.goalcheck import check_goal
    from reasonnav.sim.validate import print_findings, validate_world

    report = validate_world(args.world)
    strict = bool(getattr(args, "strict", False))
    errors, warnings = report.errors(strict), report.warnings()
    plan = report.plan
    if plan is None or errors:
        what = f"{len(errors)} error(s)" + (f", {len(warnings)} warning(s) counted as errors" if strict else "")
        print(f"{args.world}: INVALID, {what}", file=sys.stderr)
        print_findings(report.findings, strict, file=sys.stderr)
        return 2
    rooms = sum(len(f.rooms) for f in plan.floors)
    found = check_goal(plan, args.goal) if getattr(args, "goal", None) else None  # UnreachableGoalError: exit 2
    print(f"{args.world}: valid ({len(plan.floors)} floor(s), {rooms} rooms, {len(plan.elevators)} elevator(s)), "
          f"{len(warnings)} warning(s)")
    print_findings(warnings)
    if found is not None:
        print(f"goal {args.goal!r}: room {found.room} on floor {found.floor}"
              + (f", via floors {list(found.floors_path)}" if len(found.floors_path) > 1 else ""))
    return 0


def _cmd_suite_validate(args: argparse.Namespace) -> int:
    from reasonnav.evaluation import load_suite
    from reasonnav.sim.validate import check_suite, print_findings

    suite = load_suite(args.suite)
    findings = check_suite(suite)
    errors = [f for f in findings if args.strict or f.severity == "error"]
    verdict = "INVALID" if errors else "valid"
    out = sys.stderr if errors else sys.stdout
    print(f"{args.suite}: {verdict} ({len(suite.tasks)} task(s)), {len(errors)} error(s), "
          f"{len(findings) - len(errors)} warning(s)", file=out)
    print_findings(findings, args.strict, file=out)
    return 2 if errors else 0


def _cmd_world_generate(args: argparse.Namespace, rest: list[str]) -> int:
    from reasonnav.sim.generator import main as generate_main

    return int(generate_main(rest))


# -- explore ---------------------------------------------------------------------------------
def _cmd_explore(args: argparse.Namespace) -> int:
    from reasonnav.explore import ExploreConfig, run_explore

    out = Path(args.out or f"runs/explore-{Path(args.world).stem}-s{args.seed}")
    cfg = ExploreConfig(world=args.world, seed=args.seed, time_limit=args.time_limit, out_dir=out,
                        camera=not args.no_camera)
    res = run_explore(cfg, on_progress=None if args.quiet else _progress)
    print(
        f"explored {res.explored_area:.1f} m2 in {res.sim_time:.1f} s sim ({res.wall_time:.1f} s wall, "
        f"{res.sim_wall_ratio:.1f}x), distance {res.distance:.1f} m, {res.goals} frontier goals "
        f"({res.failed_goals} failed), {'finished' if res.finished else 'time limit'}"
    )
    print(f"log: {res.log_path}\nmap: {res.map_png}")
    return 0


# -- run -------------------------------------------------------------------------------------
def check_out_dir(out: Path, flag: str = "--out") -> Path:
    """An output folder that can be one: not an existing file, nor under one.

    Raises:
        OutputPathError: naming the file in the way.
    """
    from reasonnav.errors import OutputPathError

    for p in (out, *out.parents):
        if p.exists() and not p.is_dir():
            raise OutputPathError(f"{flag} {str(out)!r}: {str(p)!r} is a file, not a folder")
        if p.exists():
            break
    return out


def check_base_url(url: str, allow_insecure: bool = False) -> str:
    """An OpenAI-compatible server URL: http(s) only, plain http only to this machine unless opted in.

    The API key travels as a bearer token: over plain http to another host anyone on the way reads it.

    Raises:
        UrlError: another scheme, no host, or plain http to a non-loopback host without ``allow_insecure``.
    """
    import ipaddress
    from urllib.parse import urlsplit

    from reasonnav.errors import UrlError, redact

    try:
        parts = urlsplit(url)
        host = parts.hostname or ""
    except ValueError as exc:
        raise UrlError(f"--base-url {redact(url)!r} is not a URL: {exc}") from None
    if parts.scheme not in ("http", "https") or not host:
        raise UrlError(f"--base-url {redact(url)!r} must be an http:// or https:// URL with a host, "
                       "e.g. http://localhost:8000/v1")
    if parts.scheme == "http" and not allow_insecure:
        try:
            loopback = ipaddress.ip_address(host).is_loopback
        except ValueError:
            loopback = host == "localhost" or host.endswith(".localhost")
        if not loopback:
            raise UrlError(f"--base-url {redact(url)!r} is plain http to another host: the API key would travel "
                           "unencrypted; use https, a loopback address, or pass --allow-insecure-http")
    return url


def parse_stream(text: str) -> tuple[int, int, float]:
    """``WxH@HZ`` (or ``WxH``) -> (width, height, rate); argparse turns the ValueError into exit 2."""
    m = re.fullmatch(r"\s*(\d{2,4})\s*[xX]\s*(\d{2,4})\s*(?:@\s*(\d+(?:\.\d+)?)\s*)?", text)
    if not m:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not WxH@HZ, e.g. 320x240@5 or 160x120@5")
    w, h, rate = int(m.group(1)), int(m.group(2)), float(m.group(3) or 5.0)
    if not (32 <= w <= 4096 and 24 <= h <= 4096 and 0 < rate <= 60):
        raise argparse.ArgumentTypeError(f"stream {w}x{h}@{rate:g}: width 32-4096, height 24-4096, rate 0-60 Hz")
    return w, h, rate


def sim_overrides(stream: tuple[int, int, float] | None, reuse_frames: bool = True) -> dict[str, object]:
    """SimConfig overrides for a ``--stream`` setting and frame re-use."""
    out: dict[str, object] = {} if reuse_frames else {"reuse_frames": False}
    if stream is not None:
        out.update(camera_width=stream[0], camera_height=stream[1], camera_rate=stream[2])
    return out


def _cmd_run(args: argparse.Namespace) -> int:
    from reasonnav.episode import EpisodeConfig, parse_goal, run_episode
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.goalcheck import check_goal

    goal = None if args.goal in (None, "", "none", "None") else args.goal
    parse_goal(goal)  # GoalError (exit 2) for a malformed goal, before the file names use it
    tag = (goal or "ask").replace(" ", "_").replace(".", "")
    out = check_out_dir(Path(args.out or f"runs/{Path(args.world).stem}-{tag}-{args.ablation}-s{args.seed}"))
    plan = load_floorplan(args.world)
    kwargs = dict(
        world=args.world,
        goal=goal,
        backend=args.backend,
        ablation=args.ablation,
        seed=args.seed,
        time_limit=args.time_limit,
        out_dir=out,
        detector=args.detector,
        realism=args.realism,
        speech=args.speech,
        progress=not args.quiet,
    )
    if args.start:
        kwargs["start"] = _parse_start(args.start, args.world, plan)
    start_floor = kwargs["start"].floor if args.start else None
    if args.backend == "openai":  # the server and key first: a missing key is the first thing to fix
        kwargs["backend_config"] = _openai_config(args)
    check_goal(plan, goal, start_floor)  # an impossible task is refused before the clock starts
    if args.detector == "owl":
        kwargs["owl_model"] = _owl_model(args.owl_model)
    kwargs["record"] = args.record  # ROS 2 bag / live Foxglove view (reasonnav.record, reasonnav.live)
    kwargs["view_port"] = args.view_port if args.view else None
    kwargs["sim"] = sim_overrides(args.stream, not args.no_frame_reuse)
    if args.odometry_noise != "default":
        kwargs["sim"]["odometry_noise"] = args.odometry_noise  # SimConfig preset (sim/robot.py ODOMETRY_PRESETS)
    if args.slam:
        kwargs["sim"]["slam"] = True  # the robot's own SLAM estimates pose and map (navigation/slam.py)
    cfg = EpisodeConfig(**kwargs)
    if args.view:
        print(f"live view: open Foxglove, Open connection -> Foxglove WebSocket -> ws://127.0.0.1:{args.view_port}",
              flush=True)
    res = run_episode(cfg, on_progress=None if args.quiet else _progress, on_warning=_warning)
    from reasonnav.errors import redact

    verdict = "SUCCESS" if res.success else f"FAILURE ({redact(str(res.failure_reason))})"  # no credentials
    print(
        f"{verdict}: duration {res.duration:.1f} s, distance {res.distance:.1f} m, {res.decisions} decisions, "
        f"{res.vlm_calls} backend calls, wall {res.wall_time:.1f} s (sim/wall {res.sim_wall_ratio:.1f}x)"
    )
    rs = res.render_stats
    if rs:
        print(f"sim: CPU {res.cpu_time:.1f} s (sim/CPU {res.sim_cpu_ratio:.1f}x); camera frames "
              f"{int(rs.get('rendered', 0))} rendered + {int(rs.get('reused', 0))} re-used exactly (still scene), "
              f"full resolution {int(rs.get('full_rendered', 0))} + {int(rs.get('full_reused', 0))} re-used; "
              f"lidar casts {int(rs.get('scans_cast', 0))} + {int(rs.get('scans_reused', 0))} re-used")
    ss = res.slam_stats
    if ss:
        print(f"slam: {ss['scans']} scans, {ss['keyframes']} keyframes, {ss['loop_closures']} loop closures, "
              f"{ss['map_rebuilds']} map rebuilds, {ss['weak_matches']} weak matches (odometry kept), "
              f"{ss.get('still_scans', 0)} standing still (estimate kept, not matched), CPU "
              f"{ss['cpu_per_scan_ms']:.2f} ms/scan = {100 * ss['cpu_s'] / max(res.cpu_time, 1e-9):.1f} % "
              "of the episode's CPU")
    from reasonnav.eplog import format_recoveries

    print(f"recoveries: {format_recoveries(res.recoveries)}")  # skill retries: never hidden
    _recording_lines(res.recording)
    return _backend_verdict(res)


def _recording_lines(rec: dict[str, object]) -> None:
    """Say where the bag is, what it cost, and any recording error (never silently degraded)."""
    if not rec:
        return
    if rec.get("bag"):
        print(f"bag: {rec['bag']} ({rec['messages']} messages, recording {rec['cpu_s']} s CPU; "
              f"reasonnav report {Path(str(rec['bag'])).parent} for the page)")
    for err in rec.get("errors") or []:  # type: ignore[attr-defined]
        print(f"reasonnav: warning: recording: {err}", file=sys.stderr)


def _cmd_report(args: argparse.Namespace, rest: list[str]) -> int:
    from reasonnav.report import main as report_main

    return int(report_main(rest))


def _warning(line: str) -> None:
    print(f"reasonnav: warning: {line}", file=sys.stderr, flush=True)


def _backend_verdict(res: object) -> int:
    """Print the backend summary and the log paths; the exit code (3: the backend stopped the episode)."""
    from reasonnav.vlm.policy import EXIT_BACKEND, format_stats

    stats = dict(getattr(res, "backend_stats", {}) or {})
    if stats:
        print(format_stats(stats, stats.get("decision_sources")))
    print(f"log: {res.log_path}\nmap: {res.map_png}")  # type: ignore[attr-defined]
    if stats.get("stopped"):
        print(f"reasonnav: error: {stats['stopped']}", file=sys.stderr)
        return EXIT_BACKEND
    return 0 if res.success else 1  # type: ignore[attr-defined]


def _openai_config(args: argparse.Namespace) -> dict[str, object]:
    """Server, model and record/replay settings for the OpenAI-compatible backend (key from the env)."""
    import os

    file_cfg: dict[str, object] = {}
    if getattr(args, "vlm_config", None):
        from reasonnav.vlm.openai_backend import load_vlm_config

        try:
            file_cfg = load_vlm_config(args.vlm_config)
        except ValueError as exc:
            raise CliError(str(exc)) from None
    base_url = (args.base_url or os.environ.get("REASONNAV_BASE_URL") or str(file_cfg.get("base_url") or "")
                or "https://api.openai.com/v1")
    check_base_url(base_url, allow_insecure=bool(getattr(args, "allow_insecure_http", False)))
    has_key = bool(os.environ.get("OPENAI_API_KEY") or os.environ.get("REASONNAV_API_KEY"))
    replaying = args.vlm_cache and args.vlm_cache_mode == "replay"
    if "api.openai.com" in base_url and not has_key and not replaying:
        raise CliError(
            "--backend openai needs an API key: set OPENAI_API_KEY (or REASONNAV_API_KEY), or point --base-url "
            "at a local OpenAI-compatible server (vLLM, Ollama, llama.cpp), or replay a recording with "
            "--vlm-cache FILE --vlm-cache-mode replay"
        )
    cfg: dict[str, object] = dict(file_cfg)
    cfg["base_url"] = base_url
    cfg["model"] = args.model or file_cfg.get("model") or os.environ.get("REASONNAV_MODEL", "gpt-4.1")
    if args.vlm_cache:
        cfg["cache_path"] = args.vlm_cache
        cfg["cache_mode"] = args.vlm_cache_mode
    for flag, key in (("vlm_timeout", "timeout"), ("vlm_retries", "max_retries"), ("temperature", "temperature"),
                      ("max_consecutive_failures", "max_consecutive_failures")):
        value = getattr(args, flag, None)
        if value is not None:
            cfg[key] = None if flag == "temperature" and value == "default" else value
    if isinstance(cfg.get("temperature"), str) and cfg["temperature"] not in ("auto", "default"):
        try:
            cfg["temperature"] = float(str(cfg["temperature"]))
        except ValueError:
            raise CliError(f"--temperature must be a number, 'auto' or 'default', got {cfg['temperature']!r}") from None
    if cfg.get("temperature") == "default":
        cfg["temperature"] = None
    if "timeout" in cfg and not float(cfg["timeout"]) > 0:  # type: ignore[arg-type]
        raise CliError(f"--vlm-timeout must be > 0 seconds, got {cfg['timeout']!r}")
    if "max_retries" in cfg and int(cfg["max_retries"]) < 0:  # type: ignore[call-overload]
        raise CliError(f"--vlm-retries must be >= 0, got {cfg['max_retries']!r}")
    return cfg


def _parse_start(text: str, world: str, plan: object | None = None) -> object:
    """``--start x,y[,yaw_deg[,floor]]``, checked against the plan (StartPoseError: exit 2)."""
    import math

    from reasonnav.errors import StartPoseError
    from reasonnav.sim.floorplan import Start, load_floorplan
    from reasonnav.sim.goalcheck import check_start

    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        vals = [float(p) for p in parts]
    except ValueError as exc:
        raise CliError(f"--start must be 'x,y[,yaw_deg[,floor]]' in metres/degrees, got {text[:80]!r}") from exc
    if len(vals) < 2 or len(vals) > 4:
        raise CliError(f"--start must be 'x,y[,yaw_deg[,floor]]', got {text[:80]!r}")
    if not all(math.isfinite(v) for v in vals):
        raise StartPoseError(f"--start {text[:80]!r}: every value must be a finite number")
    x, y = vals[0], vals[1]
    yaw = vals[2] if len(vals) > 2 else 0.0
    plan = plan if plan is not None else load_floorplan(world)
    if len(vals) > 3 and vals[3] != int(vals[3]):
        raise StartPoseError(f"--start {text[:80]!r}: the floor must be a whole number")
    floor = int(vals[3]) if len(vals) > 3 else plan.start.floor  # type: ignore[attr-defined]
    check_start(plan, x, y, floor, yaw)  # type: ignore[arg-type]
    return Start(floor=floor, x=x, y=y, yaw=yaw)


def _owl_model(path: str | None) -> str:
    """``--owl-model DIR`` for ``--detector owl``: a folder that exists (DetectorUnavailable: exit 2)."""
    from reasonnav.perception.detector import DetectorUnavailable

    if not path:
        raise DetectorUnavailable("--detector owl needs --owl-model DIR: a local OWL-ViT/OWLv2 checkpoint folder "
                                  "(nothing is downloaded)")
    if not Path(path).is_dir():
        raise DetectorUnavailable(f"--owl-model {path!r}: no such folder (a local OWL-ViT/OWLv2 checkpoint "
                                  "folder with config.json and weights)")
    return path


# -- tree ------------------------------------------------------------------------------------
def _cmd_tree(args: argparse.Namespace) -> int:
    from reasonnav.trees.display import show_tree

    show_tree(out_dir=Path(args.out) if args.out else None, ablation=args.ablation)
    return 0


# -- bench -----------------------------------------------------------------------------------
def _cmd_bench(args: argparse.Namespace, rest: list[str]) -> int:
    from reasonnav.bench import main as bench_main

    return int(bench_main([args.what, *rest]))


# -- ros -------------------------------------------------------------------------------------
def _cmd_ros(args: argparse.Namespace, rest: list[str]) -> int:
    from reasonnav.ros.agent_node import main_ros

    return int(main_ros(rest))


def _cmd_sim(args: argparse.Namespace, rest: list[str]) -> int:
    from reasonnav.ros.sim_node import main_sim

    return int(main_sim(rest))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``reasonnav`` command (exposed for docs and tests)."""
    p = argparse.ArgumentParser(
        prog="reasonnav",
        description=(
            "Human-like robot navigation in buildings made for humans: the robot reads room labels and "
            "signs, asks people, and rides elevators, choosing landmarks with a VLM or the embedded "
            "offline reasoner (ReasonNav, CoRL 2025). Runs in a pybullet building or on a ROS 2 robot."
        ),
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    r = sub.add_parser("run", help="run one delivery episode in the simulator (the main job)",
                       description="Run one delivery episode: the robot is placed in an unseen simulated building and "
                       "must read the goal room's label within the time limit.")
    r.add_argument("--world", default="hospital", help="built-in world name or floor-plan YAML (default: hospital)")
    r.add_argument("--goal", default="3027", help="room number (3027) or staff name ('Dr. Lee'); 'none' to ask a "
                   "person for the task (default: 3027)")
    r.add_argument("--start", help="start pose 'x,y[,yaw_deg[,floor]]' in metres (default: the plan's start)")
    r.add_argument("--backend", default="offline", choices=["offline", "openai", "closest", "random"],
                   help="decision/reading backend (default: offline, no key or network needed)")
    r.add_argument("--ablation", default="full",
                   choices=["full", "no-signs-people", "no-map-image", "no-json", "closest", "random"],
                   help="the paper's ablations (default: full)")
    r.add_argument("--base-url", help="OpenAI-compatible server, e.g. http://localhost:8000/v1 (default: "
                   "$REASONNAV_BASE_URL or OpenAI); the key comes from $OPENAI_API_KEY / $REASONNAV_API_KEY")
    r.add_argument("--model", help="model name for --backend openai (default: $REASONNAV_MODEL or gpt-4.1)")
    r.add_argument("--vlm-cache", help="JSONL file recording the VLM's answers (replay it offline later)")
    r.add_argument("--vlm-cache-mode", default="record", choices=["record", "replay"],
                   help="record answers to --vlm-cache, or replay them without a server (default: record)")
    r.add_argument("--vlm-config", metavar="FILE", help="YAML/JSON settings for --backend openai: base_url, model, "
                   "timeout, retries, temperature, max_tokens, token_param, prices, free, max_consecutive_failures "
                   "(docs/vlm.md); flags override it")
    r.add_argument("--vlm-timeout", type=float, metavar="S", help="seconds per HTTP request (default 60)")
    r.add_argument("--vlm-retries", type=int, metavar="N", help="retries per request on 429/5xx/timeouts (default 4)")
    r.add_argument("--temperature", metavar="T", help="sampling temperature, or 'default' to send none (default: 0, "
                   "none for reasoning models)")
    r.add_argument("--max-consecutive-failures", type=int, metavar="N", help="failed backend calls in a row that end "
                   "the episode as 'backend unavailable' (default 3; 0: never)")
    r.add_argument("--seed", type=int, default=0, help="seed for noise, detector errors and NPC wording")
    r.add_argument("--time-limit", type=float, default=900.0, help="simulated seconds (default: 900, the paper's)")
    r.add_argument("--detector", default="default", choices=["default", "ideal", "owl"],
                   help="default / ideal: the sim detector's error model (default: realistic); owl: OWL-ViT on the "
                   "rendered frames (needs --owl-model)")
    r.add_argument("--owl-model", help="with --detector owl: local OWL-ViT/OWLv2 checkpoint folder")
    r.add_argument("--realism", default="easy", choices=["easy", "paper"],
                   help="how hard the world is: easy (default; masks, exact depth, exact-route answers) or paper "
                   "(box-only detections with noisy depth and confusions, vague and busy people, 1280x720 "
                   "full-resolution frames; see docs/benchmark.md)")
    r.add_argument("--allow-insecure-http", action="store_true",
                   help="allow a plain http:// --base-url on another host (the API key travels unencrypted)")
    r.add_argument("--speech", default="text", choices=["text", "audio"],
                   help="dialogue channel: text, or real TTS + STT (needs a vosk model)")
    r.add_argument("--out", help="episode folder (JSONL log, map pictures)")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    r.add_argument("--record", default="none", choices=["none", "bag", "failures"],
                   help="record a ROS 2 bag (MCAP) of the episode in OUT/bag: camera, scan, map, odom, landmarks, "
                   "decisions, speech, tree state; 'failures' keeps it only when the episode fails (default: none)")
    r.add_argument("--view", action="store_true", help="serve the same streams live to Foxglove (WebSocket on "
                   "127.0.0.1, see docs/recording.md)")
    r.add_argument("--view-port", type=int, default=8765, help="port of the --view server (default: 8765)")
    r.add_argument("--odometry-noise", default="default", choices=["default", "harsh"],
                   help="simulated odometry noise model: 'harsh' has 4x the heading drift, 3x the rest and wheel "
                   "slip (default: default)")
    r.add_argument("--slam", action="store_true", help="estimate pose and map with the robot's own SLAM (scan "
                   "matching, pose graph, loop closures) instead of raw odometry (`reasonnav bench slam`)")
    r.add_argument("--stream", type=parse_stream, metavar="WxH@HZ", help="camera detection stream: resolution and "
                   "rate (default 160x120@5; detector pixel thresholds scale with the resolution; see "
                   "`reasonnav bench sim` and `bench perception --stream` for what each costs and sees)")
    r.add_argument("--no-frame-reuse", action="store_true", help="render every camera frame even when nothing in "
                   "the scene moved (re-use is exact; this is the baseline for `bench sim`)")
    r.set_defaults(func=_cmd_run)

    e = sub.add_parser("explore", help="closest-frontier exploration of a simulated floor",
                       description="Map a floor with the lidar by repeatedly driving to the closest frontier.")
    e.add_argument("--world", default="hospital", help="built-in world or floor-plan YAML (default: hospital)")
    e.add_argument("--seed", type=int, default=0, help="simulator seed")
    e.add_argument("--time-limit", type=float, default=900.0, help="simulated seconds (default: 900)")
    e.add_argument("--no-camera", action="store_true", help="do not render the camera stream (faster)")
    e.add_argument("--out", help="output folder (JSONL log and map.png)")
    e.add_argument("--quiet", action="store_true", help="no progress lines")
    e.set_defaults(func=_cmd_explore)

    w = sub.add_parser("world", help="floor plans: show, validate, list, generate")
    wsub = w.add_subparsers(dest="world_command", metavar="ACTION")
    ws = wsub.add_parser("show", help="floor-plan picture and rendered camera frames")
    ws.add_argument("world", help="built-in world name or floor-plan file")
    ws.add_argument("--out", default="out/world", help="output folder (default: out/world)")
    ws.set_defaults(func=_cmd_world_show)
    wv = wsub.add_parser("validate", help="check a floor plan: every problem with its element and a fix",
                         description="Load a floor plan and run every authoring check: schema and consistency, "
                         "walls between rooms and corridors, start and people clear of walls, every room "
                         "reachable, sign arrows checked by route, and warnings for what the agent cannot use "
                         "or may misread. Exit 0 when valid (warnings allowed), 2 on errors.")
    wv.add_argument("--strict", action="store_true", help="treat warnings as errors")
    wv.add_argument("world", help="built-in world name or floor-plan file")
    wv.add_argument("--goal", help="also check that this goal (room number or staff name) is reachable from the "
                    "plan's start")
    wv.set_defaults(func=_cmd_world_validate)
    wl = wsub.add_parser("list", help="list the built-in worlds")
    wl.set_defaults(func=_cmd_world_list)
    wg = wsub.add_parser("generate", help="seeded building generator (see: reasonnav world generate --help)",
                         add_help=False)
    wg.set_defaults(func=_cmd_world_generate, passthrough=True)

    su = sub.add_parser("suite", help="task suites: validate")
    susub = su.add_subparsers(dest="suite_command", metavar="ACTION")
    sv = susub.add_parser("validate", help="check every task of a suite before running it",
                          description="Check every task of a suite file (or built-in suite): its world (all "
                          "of world validate's errors), start pose clear of walls and people, goal present, "
                          "labelled and reachable, time limit. Exit 0 when valid, 2 on errors.")
    sv.add_argument("suite", help="suite YAML file or built-in suite name")
    sv.add_argument("--strict", action="store_true", help="treat warnings as errors")
    sv.set_defaults(func=_cmd_suite_validate)

    rp = sub.add_parser("report", help="one HTML page for an episode folder (see: reasonnav report --help)",
                        add_help=False)
    rp.set_defaults(func=_cmd_report, passthrough=True)

    t = sub.add_parser("tree", help="print the behaviour tree and write dot / svg / png")
    t.add_argument("--out", help="folder for reasonnav_tree.dot/.svg/.png")
    t.add_argument("--ablation", default="full", help="ablation to build the tree for")
    t.set_defaults(func=_cmd_tree)

    b = sub.add_parser("bench", help="benchmarks: nav, perception, vlm, episodes (see: reasonnav bench WHAT --help)",
                       add_help=False)
    b.add_argument("what", nargs="?", default="--help", help="nav | perception | vlm | episodes")
    b.set_defaults(func=_cmd_bench, passthrough=True)

    ro = sub.add_parser("ros", help="the agent as a ROS 2 node on a real robot (see: reasonnav ros --help)",
                        add_help=False)
    ro.set_defaults(func=_cmd_ros, passthrough=True)
    si = sub.add_parser("sim", help="serve the pybullet robot over ROS 2 topics (see: reasonnav sim --help)",
                        add_help=False)
    si.set_defaults(func=_cmd_sim, passthrough=True)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``reasonnav`` command.

    Returns:
        The process exit code: 0 success, 1 an episode that failed, 2 a usage or input error.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 0
    if getattr(args, "world_command", "x") is None or getattr(args, "suite_command", "x") is None:
        parser.parse_args([args.command, "--help"])
    try:
        if getattr(args, "passthrough", False):
            return args.func(args, rest)
        if rest:
            parser.error(f"unrecognized arguments: {' '.join(rest)}")
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except CliError as exc:
        print(f"reasonnav: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - user-facing errors get one clear line
        from reasonnav.errors import is_user_error, user_message

        if is_user_error(exc):
            print(f"reasonnav: error: {user_message(exc)}", file=sys.stderr)  # redacted and capped
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
