"""One BLAS thread per episode process (``reasonnav.threads``)."""

from __future__ import annotations

import os
import subprocess
import sys

CHILD = (
    "import numpy, scipy.linalg, cv2\n"
    "from threadpoolctl import threadpool_info\n"
    "from reasonnav.threads import limit_blas_threads\n"
    "print(limit_blas_threads())\n"
    "print(sorted({i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}))\n"
)


def _run(env_value: str | None) -> list[str]:
    env = dict(os.environ)
    env.pop("REASONNAV_BLAS_THREADS", None)
    env.pop("OPENBLAS_NUM_THREADS", None)
    env["OPENBLAS_NUM_THREADS"] = "2"  # as on a 2-core machine, whatever this one has
    if env_value is not None:
        env["REASONNAV_BLAS_THREADS"] = env_value
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, env=env, timeout=120,
                         check=True)
    return out.stdout.strip().splitlines()


def test_every_loaded_openblas_gets_one_thread() -> None:
    said, threads = _run(None)
    assert said.startswith("blas threads 1 (") and threads == "[1]"


def test_the_environment_sets_another_count_or_turns_it_off() -> None:
    said, threads = _run("2")
    assert said.startswith("blas threads 2") and threads == "[2]"
    said, threads = _run("default")
    assert said == "off (REASONNAV_BLAS_THREADS=default)" and threads == "[2]"
    said, _ = _run("lots")
    assert said.startswith("off (REASONNAV_BLAS_THREADS='lots'")
