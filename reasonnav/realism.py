"""Realism presets: how hard the simulated world is (``--realism easy`` or ``--realism paper``).

``easy`` is the world the project's figures were measured in: instance masks reach the paper's
filters, depth is the renderer's exact z-buffer and people answer with exact routes. ``paper``
makes the world as hard as the paper's (CoRL 2025, Sec. 4 and appendix):

* the detector returns a box, a label and a score, like OWL-ViT (no mask), with OWL-ViT's
  confusions, grazing-angle and occlusion misses (:meth:`SimDetectorConfig.paper`);
* depth has a RealSense-like error model (:mod:`reasonnav.sim.depth_noise`);
* people answer in relative, partial, spoken form, some give wrong directions, some walk about or
  walk away mid-conversation, and passers-by know nothing (``People(style="paper")``);
* on-demand full-resolution frames are the paper's 1280x720.
"""

from __future__ import annotations

from typing import Any

REALISMS: tuple[str, ...] = ("easy", "paper")
"""Known presets; ``easy`` is the default."""


class RealismError(ValueError):
    """An unknown realism preset."""


def check_realism(name: Any) -> str:
    """``name`` when it is a known preset.

    Raises:
        RealismError: anything else (the message lists the presets).
    """
    if not isinstance(name, str) or name not in REALISMS:
        raise RealismError(f"unknown realism {name!r}; choose one of {', '.join(REALISMS)}")
    return name


def sim_overrides(name: str) -> dict[str, Any]:
    """:class:`reasonnav.sim.robot.SimConfig` fields the preset sets (explicit ``sim`` overrides win)."""
    if check_realism(name) == "easy":
        return {}
    return {"depth_noise": True, "full_width": 1280, "full_height": 720, "people_style": "paper"}


def detector_config(name: str, detector: str = "default") -> Any:
    """The :class:`SimDetectorConfig` for a preset and ``--detector`` choice (``ideal`` stays ideal)."""
    from reasonnav.perception.sim_detector import SimDetectorConfig

    check_realism(name)
    if detector == "ideal":
        return SimDetectorConfig.ideal()
    return SimDetectorConfig.paper() if name == "paper" else SimDetectorConfig.default()


#: Seconds the tracker's hit window spans in the paper (3 hits in the last 20 frames at 15 FPS).
PAPER_TRACKER_WINDOW_S = 20 / 15.0


def tune_tracker(config: Any, name: str, camera_rate: float) -> Any:
    """Set a :class:`~reasonnav.perception.tracker.TrackerConfig` for a preset (in place; returned).

    ``paper``: doors merge on their plane and opening (one landmark per door from either side),
    and the hit window is the paper's 1.33 s in robot-clock seconds (``window_s``), so it spans
    the same time at any stream rate and when the tree's tick skips frames (a 15 Hz stream read
    by a 10 Hz tick gives the tracker 10 frames a second). ``window`` is set to the frames that
    time holds at ``camera_rate`` (7 at 5 Hz, 20 at 15 FPS, never fewer than the hits needed)
    for the frame-count fallback and for reports. ``easy`` leaves it as it is.
    """
    if check_realism(name) == "paper":
        config.door_plane_merge = True
        config.window_s = PAPER_TRACKER_WINDOW_S
        if camera_rate > 0:
            config.window = max(config.min_hits, round(PAPER_TRACKER_WINDOW_S * camera_rate))
    return config
