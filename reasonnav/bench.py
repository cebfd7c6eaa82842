"""``reasonnav bench``: benchmarks that print ratios against a baseline measured in the same run.

Nothing here is asserted in tests: the machines are shared and noisy, so figures are printed with
the command that produced them and judged by people.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import resource
import sys
import time
from typing import Any


def _explore_probe(world: Any, time_limit: float, camera: bool, queue: Any) -> None:
    """Run an exploration episode in a fresh process and report its figures and peak RSS."""
    import tempfile
    from pathlib import Path

    from reasonnav.explore import ExploreConfig, run_explore

    with tempfile.TemporaryDirectory() as tmp:
        res = run_explore(ExploreConfig(world=world, time_limit=time_limit, camera=camera, out_dir=Path(tmp)))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    queue.put(
        {
            "sim_time_s": res.sim_time,
            "wall_time_s": res.wall_time,
            "sim_wall_ratio": res.sim_wall_ratio,
            "explored_m2": res.explored_area,
            "peak_rss_mb": peak_mb,
        }
    )


def explore_episode_figures(world: Any, time_limit: float, camera: bool = True) -> dict[str, float]:
    """Measure one exploration episode in a child process (so its peak memory is its own)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_explore_probe, args=(world, time_limit, camera, queue))
    proc.start()
    try:
        out = queue.get(timeout=max(600.0, time_limit * 2))
    finally:
        proc.join(timeout=30)
        if proc.is_alive():
            proc.kill()
    return out


def _bench_nav(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="reasonnav bench nav",
        description="Low-level stream benchmark: (a) sim time / wall time of an exploration episode with the "
        "camera on, (b) our NavFn-style planner against pyastar2d on the same 1000x1000 grids, (c) frontier "
        "extraction time on a large map, (d) peak memory of an exploration episode in a 200-room building, "
        "(e) the map pipeline (map update, inflation, frontiers, planning) replayed from recorded exploration "
        "scans, incremental against whole-map, CPU ms per simulated second.",
    )
    p.add_argument("--time-limit", type=float, default=120.0, help="simulated seconds per episode (default 120)")
    p.add_argument("--world", default="hospital", help="world for (a) (default: hospital)")
    p.add_argument("--rooms", type=int, default=200, help="rooms of the generated building for (d)")
    p.add_argument("--skip-episodes", action="store_true", help="only (b), (c) and (e)")
    p.add_argument("--map-seconds", type=float, default=60.0,
                   help="simulated seconds of exploration recorded per world for (e); 0 skips (e) (default 60)")
    p.add_argument("--map-rooms", type=int, default=800, help="rooms of the generated building for (e) (default 800)")
    args = p.parse_args(argv)
    if args.map_seconds < 0 or not 2 <= args.map_rooms <= 2000:
        print("reasonnav bench nav: --map-seconds must be >= 0 and --map-rooms within 2..2000", file=sys.stderr)
        return 2
    from reasonnav.navigation.bench import run_nav_bench

    def episode_fn() -> dict[str, Any]:
        from reasonnav.sim.generator import generate

        a = explore_episode_figures(args.world, args.time_limit, camera=True)
        a_off = explore_episode_figures(args.world, args.time_limit, camera=False)
        big = generate(seed=1, rooms=args.rooms, floors=1)
        d = explore_episode_figures(big, args.time_limit, camera=True)
        return {
            "(a) sim/wall, camera 320x240@5Hz + lidar@10Hz (target >= 30x)": round(a["sim_wall_ratio"], 2),
            "(a) sim/wall, camera off, same episode length": round(a_off["sim_wall_ratio"], 2),
            f"(d) peak RSS MB, exploring a {args.rooms}-room building (target < 1024)": round(d["peak_rss_mb"], 1),
        }

    t0 = time.perf_counter()
    run_nav_bench(out=sys.stdout, episode_fn=None if args.skip_episodes else episode_fn,
                  map_seconds=args.map_seconds, map_rooms=args.map_rooms)
    print(f"bench nav took {time.perf_counter() - t0:.1f} s wall")
    return 0


def _bench_perception(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="reasonnav bench perception",
        description="Detection precision / recall per label over a scripted drive through the hospital, with the "
        "default error model and the ideal one, and the tracked landmark position error.",
    )
    p.add_argument("--stream", action="append", metavar="WxH", help="compare detection-stream resolutions "
                   "instead (repeatable; the first is the baseline), e.g. --stream 320x240 --stream 160x120")
    p.add_argument("--world", default="hospital", help="built-in world or floor-plan file (default: hospital)")
    p.add_argument("--rates", metavar="HZ,HZ", help="compare detection-stream rates instead: CPU per simulated "
                   "second of a SimRobot drive in the --realism preset, e.g. --rates 5,15 (the first is the baseline)")
    p.add_argument("--realism", default="paper", choices=("easy", "paper"), help="preset for --rates (default paper)")
    args = p.parse_args(argv)
    from reasonnav.perception.bench import run_perception_bench, run_rate_comparison, run_stream_comparison

    if args.rates:
        try:
            rates = [float(r) for r in args.rates.split(",")]
            if not rates or any(not 0 < r <= 60 for r in rates):
                raise ValueError
        except ValueError:
            p.error(f"--rates must be comma-separated rates in (0, 60] Hz, e.g. 5,15; got {args.rates!r}")
        run_rate_comparison(rates, out=sys.stdout, world_name=args.world, realism=args.realism)
        return 0

    if args.stream:
        from reasonnav.cli import parse_stream

        try:
            streams = [parse_stream(s)[:2] for s in args.stream]
        except argparse.ArgumentTypeError as exc:
            p.error(str(exc))
        run_stream_comparison(streams, out=sys.stdout, world_name=args.world)
        return 0
    run_perception_bench(out=sys.stdout, world_name=args.world)
    return 0


def _bench_vlm(argv: list[str]) -> int:
    from reasonnav.vlm.bench import vlm_main

    return vlm_main(argv)


def _bench_reading(argv: list[str]) -> int:
    from reasonnav.vlm.bench import reading_main

    return reading_main(argv)


def _bench_sim(argv: list[str]) -> int:
    from reasonnav.simbench import main as sim_main

    return sim_main(argv)


def _bench_episodes(argv: list[str]) -> int:
    from reasonnav.evaluation import main as eval_main

    return int(eval_main(argv))


def _bench_slam(argv: list[str]) -> int:
    from reasonnav.navigation.slam_bench import main as slam_main

    return slam_main(argv)


BENCHES = {"nav": _bench_nav, "sim": _bench_sim, "perception": _bench_perception, "reading": _bench_reading,
           "vlm": _bench_vlm, "episodes": _bench_episodes, "slam": _bench_slam}


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``reasonnav bench WHAT [options]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in BENCHES:
        print("usage: reasonnav bench {nav,sim,perception,reading,vlm,episodes} [options]\n")
        print("  nav          planner vs pyastar2d, frontier extraction, sim/wall ratio, peak memory")
        print("  sim          sim seconds per CPU second of h01 and an 800-room building, CPU by component")
        print("  perception   detection precision/recall per label, landmark position error (--stream: per size)")
        print("  reading      offline label/sign reading accuracy, offline decision latency")
        print("  vlm          the OpenAI-compatible backend against a server (--base-url URL or --fault-server RATE)")
        print("  episodes     the paper's tables over task suites and ablations")
        print("\nrun 'reasonnav bench WHAT --help' for the options of each.")
        return 0 if (not argv or argv[0] in ("-h", "--help")) else 2
    return BENCHES[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
