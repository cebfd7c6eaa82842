"""The JSONL episode log: one JSON object per line, appended and flushed as things happen.

Record kinds written by the tree and the episode runner: ``episode_start``, ``decision`` (prompt,
snapshot JSON, map image path, answer, reasoning), ``backend_call``, ``recovery`` (a decision's re-ask
or fallback), ``retry`` (a skill's recovery round, :func:`reasonnav.behaviors.recovery.create_recovery`),
``approach_moved``, ``skill`` (outcome),
``pose`` (~1 Hz), ``dialogue``, ``attach``, ``leaf_failure``, ``error``, ``floor_change``, ``process``
(malloc and BLAS thread settings), ``episode_end``. Each record carries ``t`` (robot clock, seconds) and ``kind``.
"""

from __future__ import annotations

import json
import math
import threading
from collections.abc import Callable
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np


def _jsonable(value: Any) -> Any:
    """Convert dataclasses, numpy values, tuples, sets and paths to JSON-able values."""
    if is_dataclass(value) and not isinstance(value, type):
        return _jsonable(asdict(value))
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return f"<array shape={list(value.shape)} dtype={value.dtype}>"
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return repr(value)


class EpisodeLog:
    """Append-only JSONL log, also kept in memory (``records``) for tests and summaries.

    Args:
        path: the ``.jsonl`` file; None keeps records in memory only.
        clock: returns the robot clock (seconds) to stamp records; 0.0 when None.
    """

    def __init__(self, path: str | Path | None, clock: Callable[[], float] | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self.clock = clock
        self.records: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        self._fh: TextIO | None = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fh = self.path.open("a", encoding="utf-8")

    @property
    def folder(self) -> Path | None:
        """The folder the log lives in (map images go there), or None for an in-memory log."""
        return None if self.path is None else self.path.parent

    def write(self, kind: str, **data: Any) -> dict[str, Any]:
        """Append one record and flush it to disk.

        Args:
            kind: record kind (see the module docstring).
            **data: fields; converted to JSON-able values.

        Returns:
            The record as written.
        """
        t = float(self.clock()) if self.clock is not None else 0.0
        rec = {"t": round(t, 3), "kind": kind, **{k: _jsonable(v) for k, v in data.items()}}
        with self._lock:
            self.records.append(rec)
            if self._fh is not None:
                self._fh.write(json.dumps(rec) + "\n")
                self._fh.flush()
        return rec

    def of_kind(self, kind: str) -> list[dict[str, Any]]:
        """Records of one kind, in order."""
        return [r for r in self.records if r["kind"] == kind]

    def close(self) -> None:
        """Close the file (records stay in memory)."""
        with self._lock:
            if self._fh is not None:
                self._fh.close()
                self._fh = None


def read_log(path: str | Path) -> list[dict[str, Any]]:
    """Read a JSONL episode log back (a partial last line from a crash is skipped)."""
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def recovery_counts(records: list[dict[str, Any]]) -> dict[str, int]:
    """How often each skill recovery ran in an episode: ``{subtree: retries}``, by the log's records.

    Every ``retry`` record counts for its subtree (``Press call (recovery)``, ``Approach (recovery)``
    ...); approach poses moved into seen free space count as ``approach moved``. A decision's
    re-asks and fallbacks are the backend's own counts, not these.
    """
    out: dict[str, int] = {}
    for r in records:
        if r.get("kind") == "retry":
            key = str(r.get("subtree") or r.get("failed") or "retry")
        elif r.get("kind") == "approach_moved":
            key = "approach moved"
        else:
            continue
        out[key] = out.get(key, 0) + 1
    return out


def format_recoveries(counts: dict[str, int], episodes: int | None = None) -> str:
    """``3 (Press call (recovery) 1, approach moved 2)``, or ``0``.

    With ``episodes`` (how many episodes had any), ``3 in 2 episodes (...)``: the bench tables' form.
    """
    total = sum(counts.values())
    if not total:
        return "0"
    where = "" if episodes is None else f" in {episodes} episode{'s' if episodes != 1 else ''}"
    return f"{total}{where} (" + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ")"
