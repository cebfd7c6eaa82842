"""The README's demo figures come from a real run of ``make demo``'s episode (slow).

``make demo`` runs ``reasonnav run --world hospital --goal 3027``; this test runs the same episode
(same defaults, seeded) and checks the README's ``SUCCESS: ...`` line against it. When a change
moves the figures, rerun ``make demo`` and paste its SUCCESS line (up to "backend calls") into the
README's "What a run looks like" block; the failure message prints the line to paste.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
_LINE = re.compile(r"SUCCESS: duration ([\d.]+) s, distance ([\d.]+) m, (\d+) decisions, (\d+) backend calls")


def readme_figures() -> tuple[float, float, int, int]:
    """(duration s, distance m, decisions, backend calls) of the README's demo transcript."""
    m = _LINE.search(README.read_text(encoding="utf-8"))
    assert m is not None, "README.md has no 'SUCCESS: duration ... backend calls' demo line"
    return float(m.group(1)), float(m.group(2)), int(m.group(3)), int(m.group(4))


def test_readme_has_a_demo_line():
    duration, distance, decisions, calls = readme_figures()
    assert duration > 0 and distance > 0 and decisions > 0 and calls >= decisions


@pytest.mark.slow
def test_readme_demo_figures_match_a_run(tmp_path: Path):
    from reasonnav.episode import EpisodeConfig, run_episode

    res = run_episode(EpisodeConfig(world="hospital", goal="3027", out_dir=tmp_path / "demo", progress=False))
    line = (f"SUCCESS: duration {res.duration:.1f} s, distance {res.distance:.1f} m, {res.decisions} decisions, "
            f"{res.vlm_calls} backend calls")
    assert res.success, res.failure_reason
    duration, distance, decisions, calls = readme_figures()
    assert (res.decisions, res.vlm_calls) == (decisions, calls), f"README is stale; a run gives: {line}"
    assert res.duration == pytest.approx(duration, abs=0.15), f"README is stale; a run gives: {line}"
    assert res.distance == pytest.approx(distance, abs=0.15), f"README is stale; a run gives: {line}"
