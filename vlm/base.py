"""The one interface every decision / reading backend implements (paper appendix prompts 1-5).

Backends: :mod:`reasonnav.vlm.openai_backend` (any OpenAI-compatible server) and
:mod:`reasonnav.vlm.offline` (embedded OCR + symbolic reasoner, the default). Every call
returns a result carrying a :class:`CallRecord` so the episode log records each call in full.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from reasonnav.perception.landmarks import Snapshot


class BackendError(RuntimeError):
    """A backend call failed for good (after retries / re-asks). The tree falls back or recovers."""


@dataclass
class CallRecord:
    """What one backend call sent and received.

    Attributes:
        kind: ``choose_landmark``, ``read_label``, ``read_sign``, ``choose_interaction``, ``write_note``.
        backend: backend name (``offline``, ``openai``, ``closest``, ``random`` ...).
        model: model name, if any.
        prompt: the text prompt(s) sent (system + user), images replaced by their sha256.
        response: the raw answer text(s), one per attempt.
        latency_s: wall-clock seconds the call took.
        tokens_in: prompt tokens, when known.
        tokens_out: completion tokens, when known.
        cost_usd: cost, when known.
        attempts: attempts made (retries and re-asks included).
        error: the last error message, "" if none.
        fallback: name of the backend that answered instead, when this one failed.
        cached: whether the answer came from the record/replay cache.
    """

    kind: str
    backend: str
    model: str = ""
    prompt: list[dict[str, Any]] = field(default_factory=list)
    response: list[str] = field(default_factory=list)
    latency_s: float = 0.0
    tokens_in: int | None = None
    tokens_out: int | None = None
    cost_usd: float | None = None
    attempts: int = 1
    error: str = ""
    fallback: str = ""
    cached: bool = False


@dataclass
class Choice:
    """Answer of prompt 1: the chosen landmark index into the snapshot, and why."""

    index: int
    reasoning: str
    record: CallRecord


@dataclass
class LabelReading:
    """Answer of prompt 2: the door number, -1 (no / half sign), -2 (unreadable), and a confidence."""

    value: str | int
    confidence: float
    record: CallRecord


@dataclass
class SignReading:
    """Answer of prompt 3: texts per arrow direction relative to the viewer facing the sign.

    ``rows`` has exactly the keys ``left``, ``right``, ``forward``, ``backwards``.
    """

    rows: dict[str, list[str]]
    record: CallRecord


@dataclass
class InteractionChoice:
    """Answer of prompt 4: 1 get a goal, 2 ask directions, 3 ask directory information."""

    kind: int
    record: CallRecord


@dataclass
class Note:
    """Answer of prompt 5: a note to self in cardinal directions ("" when nothing was learned)."""

    text: str
    record: CallRecord


@runtime_checkable
class Backend(Protocol):
    """Decision, reading and dialogue calls.

    Implementations must be safe to call from one worker thread at a time (leaves run calls in a
    future so the tree keeps ticking).
    """

    name: str

    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1: pick the next landmark (an unvisited index of ``snapshot``).

        Args:
            target: e.g. ``"Room 3027"``.
            snapshot: the landmarks in index order (the JSON is ``snapshot.to_prompt_json()``).
            map_image: HxWx3 uint8 top-down map (None in the No Map Image ablation).
            use_json: False in the No JSON ablation (only the image describes the scene).
        """
        ...

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2: read a room label from a camera image (or crop)."""
        ...

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3: read a directional sign from a camera image (or crop)."""
        ...

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4: which question to ask the person in front of the robot."""
        ...

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5: a note for later in cardinal directions from a conversation transcript.

        Args:
            goal: e.g. ``"Room 3027"``.
            robot_facing: the cardinal the robot faced while listening, e.g. ``"North"``.
            map_image: the map, rotated so that up is the robot's facing (may be None).
            conversation: the transcript, one ``Robot: ...`` / ``Person: ...`` line per turn.
        """
        ...
