"""The embedded offline backend (the default): no key, no network, no GPU.

It does the jobs of the paper's five prompts locally:

* prompt 1 - :class:`reasonnav.vlm.reasoner.SymbolicReasoner` over the snapshot (signs, door-number
  gradients, people's notes, path distances);
* prompts 2 and 3 - :mod:`reasonnav.vlm.ocr` (RapidOCR, shipped in its wheel) with plate finding and
  arrow-glyph shape recognition (:mod:`reasonnav.vlm.arrows`);
* prompts 4 and 5 - :mod:`reasonnav.vlm.dialogue` (question choice, notes in cardinal directions).
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from reasonnav.perception.landmarks import Snapshot
from reasonnav.types import OccupancyGrid, Pose2D
from reasonnav.vlm import dialogue, ocr, world_text
from reasonnav.vlm.base import (
    BackendError,
    CallRecord,
    Choice,
    InteractionChoice,
    LabelReading,
    Note,
    SignReading,
)
from reasonnav.vlm.belief import BeliefMap
from reasonnav.vlm.prompts import render
from reasonnav.vlm.reasoner import ReasonerError, SymbolicReasoner

MODEL = "rapidocr+reasoner"


class OfflineBackend:
    """OCR + symbolic reasoning behind the :class:`reasonnav.vlm.base.Backend` interface.

    Args:
        name: backend name recorded in every :class:`CallRecord`.
        reasoner: the landmark chooser; a default :class:`SymbolicReasoner` when omitted.
    """

    def __init__(self, name: str = "offline", reasoner: SymbolicReasoner | None = None) -> None:
        self.name = name
        self.reasoner = reasoner or SymbolicReasoner()
        #: The goal-likelihood map of the last decision (drawn into its decision picture), or None.
        self.last_belief: BeliefMap | None = None
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"OfflineBackend(name={self.name!r}, model={MODEL!r})"

    def set_context(
        self, grid: OccupancyGrid | None = None, robot: Pose2D | None = None, target_floor: int | None = None
    ) -> None:
        """Give the reasoner the robot's map / pose / known target floor (see :meth:`SymbolicReasoner.set_context`)."""
        self.reasoner.set_context(grid=grid, robot=robot, target_floor=target_floor)

    def _record(self, kind: str, prompt: str, response: str, t0: float, error: str = "") -> CallRecord:
        return CallRecord(
            kind=kind,
            backend=self.name,
            model=MODEL,
            prompt=[{"role": "user", "content": prompt}],
            response=[response],
            latency_s=time.perf_counter() - t0,
            attempts=1,
            error=error,
        )

    # -- prompt 1 ----------------------------------------------------------------------------
    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1 by symbolic reasoning (positions used; ``map_image`` / ``use_json`` do not change it).

        World text reaches the reasoner only through :func:`reasonnav.vlm.world_text.offline_snapshot`.

        Raises:
            BackendError: no unvisited landmark in the snapshot.
        """
        t0 = time.perf_counter()
        prompt = f"target={target!r}; landmarks={len(snapshot.landmarks)}; floor={snapshot.floor}"
        with self._lock:
            self.last_belief = None
            try:
                # World text as data: sign rows that are not a room number / range and labels
                # that are not room numbers never reach the rules (reasonnav.vlm.world_text).
                decision = self.reasoner.choose(target, world_text.offline_snapshot(snapshot))
            except ReasonerError as exc:
                raise BackendError(f"offline choose_landmark: {exc}") from exc
            self.last_belief = decision.belief
        rec = self._record("choose_landmark", prompt, decision.reasoning, t0)
        return Choice(index=decision.index, reasoning=decision.reasoning, record=rec)

    # -- prompt 2 ----------------------------------------------------------------------------
    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2 by plate finding + OCR; answers ``value; confidence`` like the VLM."""
        t0 = time.perf_counter()
        try:
            res = ocr.read_label(image)
        except (TypeError, ValueError, ocr.OcrError) as exc:
            raise BackendError(f"offline read_label: {exc}") from exc
        rec = self._record("read_label", render("read_label"), f"{res.value}; {res.confidence:.2f}", t0)
        rec.error = "" if isinstance(res.value, str) else res.reason
        return LabelReading(value=res.value, confidence=res.confidence, record=rec)

    # -- prompt 3 ----------------------------------------------------------------------------
    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3 by plate finding, arrow-shape recognition and per-row OCR."""
        t0 = time.perf_counter()
        try:
            res = ocr.read_sign(image)
        except (TypeError, ValueError, ocr.OcrError) as exc:
            raise BackendError(f"offline read_sign: {exc}") from exc
        rec = self._record("read_sign", render("read_sign"), repr(res.rows), t0)
        if not res.detail:
            rec.error = res.reason
        return SignReading(rows=res.rows, record=rec)

    # -- prompt 4 ----------------------------------------------------------------------------
    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4 by rule: 1 without a goal, 3 for a person's name, else 2."""
        t0 = time.perf_counter()
        kind = dialogue.choose_interaction(goal, learned_info)
        prompt = render("choose_interaction", goal=goal, learned_info=learned_info)
        return InteractionChoice(kind=kind, record=self._record("choose_interaction", prompt, str(kind), t0))

    # -- prompt 5 ----------------------------------------------------------------------------
    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5 by parsing the person's words into cardinal directions.

        Raises:
            BackendError: ``robot_facing`` is not a cardinal name.
        """
        t0 = time.perf_counter()
        try:
            text = dialogue.write_note(goal, robot_facing, conversation)
        except ValueError as exc:
            raise BackendError(f"offline write_note: {exc}") from exc
        prompt = render("write_note", goal=goal, robot_facing=robot_facing, conversation_history=conversation)
        return Note(text=text, record=self._record("write_note", prompt, text, t0))

    # -- extras ------------------------------------------------------------------------------
    def parse_directory_answer(self, text: str) -> str | None:
        """The room number in a directory answer, or None (see :func:`dialogue.parse_directory_answer`)."""
        return dialogue.parse_directory_answer(text)

    def info(self) -> dict[str, Any]:
        """What this backend is, for logs."""
        return {"backend": self.name, "model": MODEL}
