"""The VLM failure policy: who answered each call, when to fall back, when to stop the episode.

Every backend an episode uses is wrapped in a :class:`GuardedBackend` (``reasonnav.episode.make_backends``
does it). The guard

* answers every call with its primary backend and counts it (calls, fallbacks, per prompt kind);
* falls back, visibly, when the primary raises :class:`~reasonnav.vlm.base.BackendError`:
  reading and dialogue prompts (2-5) go to the embedded offline backend (RapidOCR plate reader,
  rule-based dialogue), a decision (prompt 1) goes to the ``closest`` baseline. The fallback's
  :class:`~reasonnav.vlm.base.CallRecord` carries ``fallback`` (who answered) and ``error`` (why);
  the first fallback of an episode is reported through ``on_warning``;
* stops the episode at once when the primary refuses the request for good (HTTP 401, 403, 404,
  a 400 that is not fixable: :class:`BackendRefused`), and after ``max_consecutive_failures``
  (default 3) calls in a row that failed even after their retries and re-asks
  (:class:`BackendUnavailable`). Both raise :class:`BackendStopped`, which is NOT a
  ``BackendError``: leaves do not catch it, so it unwinds the tree and the runner ends the episode,
  recorded as ``backend refused: ...`` / ``backend unavailable: ...`` (``reasonnav run`` exit code 3).

The consecutive-failure rule applies to remote backends (those with a ``base_url``); the offline
reasoner's BackendErrors (e.g. nothing left to choose) are ordinary answers of the tree's logic.
"""

from __future__ import annotations

import threading
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np

from reasonnav.perception.landmarks import Snapshot
from reasonnav.vlm.base import BackendError, CallRecord, Choice, InteractionChoice, LabelReading, Note, SignReading

#: Exit code of ``reasonnav run`` when the backend stopped the episode (refused or unavailable).
EXIT_BACKEND = 3

#: Default number of consecutive failed calls that end an episode as ``backend unavailable``.
DEFAULT_MAX_CONSECUTIVE_FAILURES = 3


class BackendRefused(BackendError):
    """The server refused a request for good (401, 403, 404, an unfixable 400): retrying cannot help.

    Attributes:
        server: the server's base URL.
        model: the model asked for.
        status: the HTTP status code.
        detail: the server's own message.
    """

    def __init__(self, server: str, model: str, status: int, detail: str) -> None:
        self.server, self.model, self.status, self.detail = server, model, int(status), detail
        super().__init__(f"HTTP {status} from {server} (model {model}): {detail or 'no message'}")


class BackendStopped(RuntimeError):
    """The episode must end now because of the backend (not caught by leaves).

    Attributes:
        reason: ``backend refused`` or ``backend unavailable``.
        message: one line naming server, model, status / last error and the server's message.
    """

    def __init__(self, reason: str, message: str) -> None:
        self.reason, self.message = reason, message
        super().__init__(f"{reason}: {message}")


class BackendUnavailable(BackendStopped):
    """``max_consecutive_failures`` calls in a row failed."""

    def __init__(self, message: str) -> None:
        super().__init__("backend unavailable", message)


#: The prompt kinds, in the paper's order.
KINDS: tuple[str, ...] = ("choose_landmark", "read_label", "read_sign", "choose_interaction", "write_note")


class GuardedBackend:
    """A backend behind the failure policy, with per-episode accounting (see the module docstring).

    Args:
        primary: the backend that should answer (OpenAI-compatible, offline, a baseline).
        decision_fallback: answers prompt 1 when ``primary`` fails (the ``closest`` baseline); None
            re-raises (the decision leaf then uses the closest landmark itself).
        reading_fallback: answers prompts 2-5 when ``primary`` fails (the offline backend); None re-raises.
        max_consecutive_failures: calls in a row failing for good that end the episode (remote
            backends only; 0 disables the rule).
        on_warning: called once, with one line, at the first fallback of the episode.
    """

    def __init__(
        self,
        primary: Any,
        decision_fallback: Any = None,
        reading_fallback: Any = None,
        max_consecutive_failures: int = DEFAULT_MAX_CONSECUTIVE_FAILURES,
        on_warning: Callable[[str], None] | None = None,
    ) -> None:
        if int(max_consecutive_failures) < 0:
            raise ValueError(f"max_consecutive_failures must be >= 0, got {max_consecutive_failures!r}")
        self.primary = primary
        self.decision_fallback = decision_fallback
        self.reading_fallback = reading_fallback
        self.max_consecutive_failures = int(max_consecutive_failures)
        self.on_warning = on_warning
        self.name = getattr(primary, "name", "backend")
        self.remote = bool(getattr(primary, "base_url", None))
        self.calls: Counter[str] = Counter()
        self.fallbacks: Counter[str] = Counter()
        self.failures = 0
        self.consecutive_failures = 0
        self.first_fallback: str = ""
        self.stopped: BackendStopped | None = None
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"GuardedBackend({self.primary!r})"

    def __getattr__(self, name: str) -> Any:
        # Extras of the primary (info, parse_directory_answer, model, base_url ...) pass through.
        if name in ("primary", "__setstate__"):
            raise AttributeError(name)
        return getattr(self.primary, name)

    # -- context -----------------------------------------------------------------------------
    def set_context(self, **context: Any) -> None:
        """Forward map / pose context to every backend that accepts it."""
        for b in (self.primary, self.decision_fallback, self.reading_fallback):
            fn = getattr(b, "set_context", None) if b is not None else None
            if callable(fn):
                fn(**context)

    # -- the policy --------------------------------------------------------------------------
    def preflight(self) -> BackendStopped | None:
        """Check the primary's server before the episode (its ``preflight()``); the stop, or None.

        A refused check (401 / 403) is ``backend refused``; no server at all is ``backend
        unavailable``. Either is kept in :attr:`stopped`, so the episode ends at its first tick.
        """
        check = getattr(self.primary, "preflight", None)
        if not callable(check) or self.stopped is not None:
            return self.stopped
        try:
            check()
        except BackendRefused as exc:
            self.stopped = BackendStopped("backend refused", f"{self.name}: {exc}")
        except BackendError as exc:
            model = getattr(self.primary, "model", "?")
            self.stopped = BackendUnavailable(f"{_one_line(exc)} (model {model})")
        return self.stopped

    def _call(self, kind: str, fallback: Any, *args: Any, **kwargs: Any) -> Any:
        if self.stopped is not None:
            raise self.stopped
        with self._lock:
            self.calls[kind] += 1
        try:
            out = getattr(self.primary, kind)(*args, **kwargs)
        except BackendRefused as exc:
            self.stopped = BackendStopped("backend refused", f"{self.name}: {exc}")
            raise self.stopped from None
        except BackendError as exc:
            self._failed(kind, exc)
            if fallback is None:
                raise
            out = getattr(fallback, kind)(*args, **kwargs)
            rec: CallRecord = out.record
            rec.fallback = getattr(fallback, "name", "fallback")
            rec.error = f"{self.name} failed: {exc}"
            with self._lock:
                self.fallbacks[kind] += 1
                first = not self.first_fallback
                if first:
                    self.first_fallback = f"{kind}: {exc}"
            if first and self.on_warning is not None:
                self.on_warning(
                    f"{self.name} {kind} failed ({_one_line(exc)}); {rec.fallback} answered instead. "
                    "Every fallback is counted in the summary and the log."
                )
            return out
        with self._lock:
            self.consecutive_failures = 0
        return out

    def _failed(self, kind: str, exc: BaseException) -> None:
        with self._lock:
            self.failures += 1
            self.consecutive_failures += 1
            n = self.consecutive_failures
        limit = self.max_consecutive_failures
        if self.remote and limit and n >= limit:
            server = getattr(self.primary, "base_url", "?")
            model = getattr(self.primary, "model", "?")
            self.stopped = BackendUnavailable(
                f"{n} consecutive calls to {server} (model {model}) failed; last ({kind}): {_one_line(exc)}"
            )
            raise self.stopped from None

    # -- the five prompts --------------------------------------------------------------------
    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1 (fallback: the decision baseline)."""
        return self._call("choose_landmark", self.decision_fallback, target, snapshot, map_image, use_json=use_json)

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2 (fallback: the offline OCR)."""
        return self._call("read_label", self.reading_fallback, image)

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3 (fallback: the offline OCR)."""
        return self._call("read_sign", self.reading_fallback, image)

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4 (fallback: the offline rules)."""
        return self._call("choose_interaction", self.reading_fallback, goal, learned_info)

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5 (fallback: the offline note writer)."""
        return self._call("write_note", self.reading_fallback, goal, robot_facing, map_image, conversation)

    # -- accounting --------------------------------------------------------------------------
    def stats(self) -> dict[str, Any]:
        """Calls, fallbacks, retries, re-asks, tokens in / out and cost of this episode.

        Token, retry and re-ask counts come from the primary's own per-HTTP-response accounting
        (``usage_totals()``, failed calls included) when it has one; a local backend counts 0.
        ``cost_usd`` is None when the price is unknown.
        """
        usage = getattr(self.primary, "usage_totals", None)
        totals: dict[str, Any] = usage() if callable(usage) else {}
        local = not self.remote
        return {
            "backend": self.name,
            "model": str(getattr(self.primary, "model", "") or ""),
            "server": str(getattr(self.primary, "base_url", "") or ""),
            "calls": sum(self.calls.values()),
            "calls_by_kind": {k: self.calls[k] for k in KINDS if self.calls[k]},
            "fallbacks": sum(self.fallbacks.values()),
            "fallbacks_by_kind": {k: self.fallbacks[k] for k in KINDS if self.fallbacks[k]},
            "failed_calls": self.failures,
            "requests": int(totals.get("requests", 0)),
            "retries": int(totals.get("retries", 0)),
            "reasks": int(totals.get("reasks", 0)),
            "tokens_in": int(totals.get("tokens_in", 0)),
            "tokens_out": int(totals.get("tokens_out", 0)),
            "cost_usd": 0.0 if local else totals.get("cost_usd"),
            "price": "local" if local else str(totals.get("price", "unknown")),
            "compat": list(totals.get("compat", [])),
            "stopped": "" if self.stopped is None else str(self.stopped),
        }


def _one_line(exc: BaseException, limit: int = 240) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def format_stats(stats: dict[str, Any], sources: dict[str, int] | None = None) -> str:
    """One summary line: calls, fallbacks, retries, re-asks, tokens in / out, cost (``unknown`` when unknown)."""
    cost = stats.get("cost_usd")
    cost_text = "unknown (no price for this model; see docs/vlm.md)" if cost is None else f"${cost:.4f}"
    line = (
        f"backend {stats.get('backend', '?')}: {stats.get('calls', 0)} calls, {stats.get('fallbacks', 0)} fallbacks, "
        f"{stats.get('retries', 0)} retries, {stats.get('reasks', 0)} re-asks, "
        f"tokens {stats.get('tokens_in', 0)} in / {stats.get('tokens_out', 0)} out, cost {cost_text}"
    )
    if sources:
        line += "; decisions by source: " + ", ".join(f"{k} {v}" for k, v in sorted(sources.items()))
    return line


def guard_backends(name: str, config: dict[str, Any] | None = None) -> tuple[GuardedBackend, Any]:
    """The episode's backend behind the policy, and the ``closest`` baseline the decision leaf keeps.

    Args:
        name: ``offline``, ``openai``, ``closest`` or ``random`` (see :func:`reasonnav.vlm.factory.make_backend`).
        config: the backend's keyword arguments, plus ``max_consecutive_failures`` for the guard.

    Returns:
        (guarded backend, closest baseline or None when ``name`` is ``closest``).

    Raises:
        ValueError: unknown backend or bad settings.
    """
    from reasonnav.vlm.factory import make_backend

    config = dict(config or {})
    limit = config.pop("max_consecutive_failures", DEFAULT_MAX_CONSECUTIVE_FAILURES)
    try:
        limit = int(limit)
    except (TypeError, ValueError):
        raise ValueError(f"max_consecutive_failures must be an integer >= 0, got {limit!r}") from None
    primary = make_backend(name, **config)
    closest = make_backend("closest") if name != "closest" else None
    reading = make_backend("offline") if name == "openai" else None
    guard = GuardedBackend(primary, decision_fallback=closest, reading_fallback=reading,
                           max_consecutive_failures=limit)
    return guard, closest


def decision_source(record: Any) -> str:
    """Who made a decision: ``vlm``, ``offline``, ``fallback:<baseline>``, or the ablation's baseline name."""
    if record is None:
        return "fallback:closest"
    if getattr(record, "fallback", ""):
        return f"fallback:{record.fallback}"
    backend = str(getattr(record, "backend", "") or "")
    if backend == "offline":
        return "offline"
    if backend in ("closest", "random"):
        return backend
    return "vlm"


def episode_backend_stats(backend: Any, records: list[dict[str, Any]]) -> dict[str, Any]:
    """The episode's backend summary: :meth:`GuardedBackend.stats` plus decisions by source.

    For a backend without the guard, calls / tokens / cost are summed from the log's records.
    """
    sources: Counter[str] = Counter(str(r.get("source") or "") for r in records if r.get("kind") == "decision")
    sources.pop("", None)
    if isinstance(backend, GuardedBackend):
        stats = backend.stats()
    else:
        recs = [r["record"] for r in records if isinstance(r.get("record"), dict)]
        costs = [r.get("cost_usd") for r in recs if r.get("tokens_in") is not None]
        stats = {
            "backend": str(getattr(backend, "name", "?")), "calls": len(recs),
            "fallbacks": sum(1 for r in recs if r.get("fallback")), "retries": 0, "reasks": 0,
            "tokens_in": sum(int(r.get("tokens_in") or 0) for r in recs),
            "tokens_out": sum(int(r.get("tokens_out") or 0) for r in recs),
            "cost_usd": None if any(c is None for c in costs) else float(sum(costs)),
            "stopped": "",
        }
    stats["decision_sources"] = dict(sorted(sources.items()))
    return stats
