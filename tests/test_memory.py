"""reasonnav.memory: the allocator setting applied before an episode."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

CHILD = "from reasonnav.memory import tune_malloc; print(tune_malloc()); print(tune_malloc())"


def _run(env_extra: dict[str, str]) -> list[str]:
    env = dict(os.environ, **env_extra)
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return out.stdout.split("\n")[:2]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc only")
def test_tune_malloc_sets_the_thresholds_once_on_glibc() -> None:
    first, second = _run({"REASONNAV_MALLOC": ""})
    assert first == second == "glibc mmap threshold 1048576, trim threshold 131072"


def test_tune_malloc_can_be_turned_off_and_says_so() -> None:
    first, second = _run({"REASONNAV_MALLOC": "default"})
    assert first == second == "off (REASONNAV_MALLOC=default)"
