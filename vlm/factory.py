"""Make a backend by name, and wrap one with a fallback.

Names: ``offline`` (default: OCR + symbolic reasoner), ``openai`` (any OpenAI-compatible server),
``closest`` and ``random`` (the paper's No-VLM ablations).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from reasonnav.perception.landmarks import Snapshot
from reasonnav.vlm.base import (
    Backend,
    BackendError,
    CallRecord,
    Choice,
    InteractionChoice,
    LabelReading,
    Note,
    SignReading,
)

BACKEND_NAMES: tuple[str, ...] = ("offline", "openai", "closest", "random")


def make_backend(name: str, **config: Any) -> Backend:
    """Build a backend.

    Args:
        name: ``offline``, ``openai``, ``closest`` or ``random``.
        **config: keyword arguments of the backend's constructor. For ``openai`` also
            ``cache_path`` and ``cache_mode`` (``record`` / ``replay`` / ``off``) to build a
            :class:`reasonnav.vlm.cache.ResponseCache`; ``fallback`` (a backend name) wraps the
            result in a :class:`FallbackBackend`.

    Raises:
        ValueError: unknown name or bad configuration.
    """
    config = dict(config)
    fallback = config.pop("fallback", None)
    key = str(name).strip().lower()
    backend: Any
    try:
        if key == "offline":
            from reasonnav.vlm.offline import OfflineBackend

            backend = OfflineBackend(**config)
        elif key == "openai":
            from reasonnav.vlm.cache import ResponseCache
            from reasonnav.vlm.openai_backend import OpenAIBackend

            cache_path = config.pop("cache_path", None)
            cache_mode = config.pop("cache_mode", "record")
            if cache_path is not None and cache_mode != "off" and "cache" not in config:
                config["cache"] = ResponseCache(Path(cache_path), mode=cache_mode)
            backend = OpenAIBackend(**config)
        elif key == "closest":
            from reasonnav.vlm.baselines import ClosestBackend

            backend = ClosestBackend(**config)
        elif key == "random":
            from reasonnav.vlm.baselines import RandomBackend

            backend = RandomBackend(**config)
        else:
            raise ValueError(f"unknown backend {name!r}; choose one of {', '.join(BACKEND_NAMES)}")
    except TypeError as exc:
        raise ValueError(f"bad configuration for backend {name!r}: {exc}") from exc
    if fallback:
        backend = FallbackBackend(backend, make_backend(fallback))
    return backend


class FallbackBackend:
    """Answers with ``primary``; when it raises :class:`BackendError`, answers with ``fallback``.

    The fallback's CallRecord gets ``fallback`` set to the fallback's name and ``error`` to the
    primary's error, so the log shows both.
    """

    def __init__(self, primary: Backend, fallback: Backend) -> None:
        self.primary = primary
        self.fallback = fallback
        self.name = f"{primary.name}+{fallback.name}"

    def __repr__(self) -> str:
        return f"FallbackBackend({self.primary!r}, {self.fallback!r})"

    def set_context(self, **context: Any) -> None:
        """Forward map / pose context to both backends that accept it."""
        for b in (self.primary, self.fallback):
            fn = getattr(b, "set_context", None)
            if fn is not None:
                fn(**context)

    def _call(self, method: str, *args: Any, **kwargs: Any) -> Any:
        try:
            return getattr(self.primary, method)(*args, **kwargs)
        except BackendError as exc:
            out = getattr(self.fallback, method)(*args, **kwargs)
            rec: CallRecord = out.record
            rec.fallback = self.fallback.name
            rec.error = f"{self.primary.name} failed: {exc}"
            return out

    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1 with fallback."""
        return self._call("choose_landmark", target, snapshot, map_image, use_json=use_json)

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2 with fallback."""
        return self._call("read_label", image)

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3 with fallback."""
        return self._call("read_sign", image)

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4 with fallback."""
        return self._call("choose_interaction", goal, learned_info)

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5 with fallback."""
        return self._call("write_note", goal, robot_facing, map_image, conversation)
