"""reasonnav bench sim: its cases and its report (the episodes themselves are measured, not tested)."""

from __future__ import annotations

import argparse
import io

import pytest

from reasonnav.simbench import _cases, main, print_report


def _args(**kw: object) -> argparse.Namespace:
    base = {"stream": None, "time_limit": 900.0, "skip_hospital": False, "baseline": ["no-reuse", "320x240"],
            "rooms": 800, "building_seed": 1, "big_time_limit": 240.0}
    base.update(kw)
    return argparse.Namespace(**base)


def test_default_cases_measure_the_defaults_against_both_same_run_baselines() -> None:
    cases = _cases(_args())
    names = [c["name"] for c in cases]
    assert names == ["hospital h01 default", "hospital h01 no frame re-use", "hospital h01 stream 320x240@5",
                     "generated 800-room building"]
    assert cases[0]["sim"] == {}  # the simulator's own defaults
    assert cases[1]["sim"] == {"reuse_frames": False}
    assert cases[2]["sim"] == {"camera_width": 320, "camera_height": 240, "camera_rate": 5.0}
    assert cases[3]["generate"] == {"seed": 1, "rooms": 800, "floors": 1}


def test_stream_setting_applies_to_the_measured_cases() -> None:
    cases = _cases(_args(stream="240x180@5", baseline=[], rooms=0))
    assert [c["name"] for c in cases] == ["hospital h01 default 240x180@5"]
    assert cases[0]["sim"] == {"camera_width": 240, "camera_height": 180, "camera_rate": 5.0}


def test_bad_stream_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--stream", "huge"])
    assert exc.value.code == 2
    assert "WxH@HZ" in capsys.readouterr().err


def _result(name: str, sim_cpu: float, rss: float, cpu: float = 40.0) -> dict[str, object]:
    return {"name": name, "success": True, "sim_time": sim_cpu * cpu, "cpu": cpu, "sim_cpu": sim_cpu,
            "peak_rss_mb": rss, "render": {"rendered": 900, "reused": 300, "scans_cast": 2500, "scans_reused": 700},
            "components": {"camera render": 15.0, "lidar ray casting": 3.0}, "missing": []}


def test_report_prints_ratios_re_use_and_the_targets_it_misses() -> None:
    out = io.StringIO()
    missed = print_report([_result("hospital h01 default", 10.5, 450.0), _result("hospital h01 no frame re-use", 7.0,
                                                                                   460.0),
                           _result("generated 800-room building", 7.0, 700.0)], out)
    text = out.getvalue()
    assert "0.67" in text  # the baseline's sim/CPU against the first case
    assert "3200" in text and " 700" in text  # scans cast + re-used, and re-used
    assert "hospital h01 sim/CPU 10.50x (target >= 10x): meets" in text
    assert "peak RSS 450 MB (target <= 500 MB): meets" in text
    assert missed == ["size growth"]  # 10.5 / 7.0 = 1.5 > 1.3
    assert "camera render" in text and "other (tree, physics, glue)" in text


def test_report_lists_an_errored_case_as_missed() -> None:
    out = io.StringIO()
    missed = print_report([{"name": "hospital h01 default", "error": "RuntimeError: boom"}], out)
    assert missed == ["hospital h01 default: RuntimeError: boom"]
    assert "ERROR RuntimeError: boom" in out.getvalue()


def test_the_world_build_is_charged_to_its_own_component() -> None:
    from pathlib import Path

    import reasonnav.sim
    from reasonnav.sim.floorplan import load_floorplan
    from reasonnav.sim.robot import SimRobot
    from reasonnav.sim.world import SimWorld
    from reasonnav.simbench import COMPONENTS, CpuAccountant

    build = dict(COMPONENTS)["world build (once)"]
    assert "reasonnav.sim.floorplan.load_floorplan" in build  # reading and checking the plan is a one-time cost
    acct = CpuAccountant()
    orig_world, orig_robot = SimWorld.__init__, SimRobot.__init__
    try:
        acct.install([("world build (once)", ("reasonnav.sim.robot.SimRobot.__init__",
                                              "reasonnav.sim.world.SimWorld.__init__"))])
        robot = SimRobot(load_floorplan(Path(reasonnav.sim.__file__).parent / "worlds" / "small.yaml"))
        robot.close()
    finally:
        SimWorld.__init__, SimRobot.__init__ = orig_world, orig_robot
    # The world's build nests inside the robot's: both charged once, to the same component.
    assert acct.calls["world build (once)"] == 2 and acct.seconds["world build (once)"] > 0


def test_a_case_process_that_dies_without_a_result_is_reported_at_once() -> None:
    import multiprocessing as mp
    import os

    from reasonnav.simbench import await_result

    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=os._exit, args=(3,), daemon=True)
    proc.start()
    out = await_result(proc, queue, "dies", timeout=600.0)  # returns within seconds, not 600 s
    proc.join(timeout=10)
    assert out["name"] == "dies" and "exited with code 3" in out["error"]
