"""Record / replay cache of model responses, so VLM episodes reproduce offline.

Each request is keyed by the sha256 of ``(model, messages)`` with every image replaced by the
sha256 of its bytes, so the key never holds image data (nor any credential: keys travel in
headers, which are not part of the key). Responses are appended to a JSONL file as they happen::

    {"key": "<sha256>", "model": "gpt-4.1", "text": "...", "usage": {...}}

Modes: ``record`` calls the model and appends every answer; ``replay`` answers from the file only
(a miss is a :class:`reasonnav.vlm.base.BackendError`); ``off`` does neither. When one request was
recorded several times (a model may answer the same prompt differently), replay returns the
answers in recorded order and then repeats the last.
"""

from __future__ import annotations

import hashlib
import json
import threading
from pathlib import Path
from typing import Any

from reasonnav.vlm.base import BackendError

MODES = ("record", "replay", "off")


def request_key(model: str, messages: list[dict[str, Any]]) -> str:
    """sha256 hex of the model name and the (image-redacted) messages."""
    blob = json.dumps({"model": model, "messages": messages}, sort_keys=True, ensure_ascii=False)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


class ResponseCache:
    """JSONL-backed response cache.

    Args:
        path: the JSONL file (created on first record; parent folders too).
        mode: ``record``, ``replay`` or ``off``.

    Raises:
        ValueError: unknown mode.
        BackendError: replay mode and the file is missing or holds a malformed line.
    """

    def __init__(self, path: str | Path, mode: str = "record") -> None:
        if mode not in MODES:
            raise ValueError(f"ResponseCache mode must be one of {MODES}, got {mode!r}")
        self.path = Path(path)
        self.mode = mode
        self._lock = threading.Lock()
        self._entries: dict[str, list[dict[str, Any]]] = {}
        self._served: dict[str, int] = {}
        if mode == "replay":
            if not self.path.is_file():
                raise BackendError(f"replay cache {self.path} does not exist: record an episode first")
            self._load()

    def _load(self) -> None:
        with self.path.open(encoding="utf-8") as f:
            for n, line in enumerate(f, start=1):
                line = line.strip()
                if not line:
                    continue
                try:
                    entry = json.loads(line)
                    key = entry["key"]
                except (json.JSONDecodeError, KeyError, TypeError) as exc:
                    raise BackendError(f"replay cache {self.path}: line {n} is not a cache entry ({exc})") from exc
                self._entries.setdefault(key, []).append(entry)

    def __len__(self) -> int:
        return sum(len(v) for v in self._entries.values())

    def lookup(self, key: str) -> dict[str, Any]:
        """The recorded answer for ``key`` (replay mode): ``{"text": ..., "usage": ...}``.

        Raises:
            BackendError: the request was not recorded.
        """
        with self._lock:
            entries = self._entries.get(key)
            if not entries:
                raise BackendError(
                    f"replay cache {self.path}: this request (key {key[:12]}...) was not recorded; "
                    "re-record with mode='record' (the prompt, images or model differ from the recording)"
                )
            i = self._served.get(key, 0)
            self._served[key] = i + 1
            return entries[min(i, len(entries) - 1)]

    def store(self, key: str, model: str, text: str, usage: dict[str, Any] | None) -> None:
        """Append one answer (record mode; a no-op otherwise)."""
        if self.mode != "record":
            return
        entry = {"key": key, "model": model, "text": text, "usage": usage or {}}
        with self._lock:
            self._entries.setdefault(key, []).append(entry)
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("a", encoding="utf-8") as f:
                f.write(json.dumps(entry, ensure_ascii=False) + "\n")
                f.flush()
