"""Backend for any OpenAI-compatible chat-completions server (OpenAI, vLLM, Ollama, llama.cpp).

It sends the paper's prompts (``prompts/*.txt``) verbatim with the shared system prompt first and
images as base64 PNG data URLs in ``image_url`` content parts, validates every answer against the
format its prompt asks for, and re-asks with the error stated when an answer is malformed.

Transport is the standard library (``urllib``). Transient failures (HTTP 429 / 5xx, connection
errors, timeouts) are retried with exponential backoff, up to ``max_retries`` times per request.
The API key comes from the argument or the environment (``OPENAI_API_KEY`` / ``REASONNAV_API_KEY``);
it is sent only in the ``Authorization`` header and never logged, recorded or shown by ``repr``.
"""

from __future__ import annotations

import ast
import base64
import hashlib
import json
import logging
import math
import os
import re
import socket
import threading
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from http.client import HTTPException
from typing import Any

import cv2
import numpy as np

from reasonnav.perception.landmarks import Snapshot
from reasonnav.vlm import world_text
from reasonnav.vlm.base import (
    BackendError,
    CallRecord,
    Choice,
    InteractionChoice,
    LabelReading,
    Note,
    SignReading,
)
from reasonnav.vlm.cache import ResponseCache, request_key
from reasonnav.vlm.policy import BackendRefused
from reasonnav.vlm.prompts import load_prompt, render

log = logging.getLogger(__name__)

#: USD per 1M tokens (input, output), OpenAI list prices; matched by longest model-name prefix.
PRICES_PER_MTOK: dict[str, tuple[float, float]] = {
    "gpt-4.1-nano": (0.10, 0.40),
    "gpt-4.1-mini": (0.40, 1.60),
    "gpt-4.1": (2.00, 8.00),
    "gpt-4o-mini": (0.15, 0.60),
    "gpt-4o": (2.50, 10.00),
    "gpt-5-nano": (0.05, 0.40),
    "gpt-5-mini": (0.25, 2.00),
    "gpt-5": (1.25, 10.00),
}

#: Text put in prompt 1 instead of the JSON in the No JSON ablation.
NO_JSON_TEXT = "(not provided; use the landmark indices shown on the map image)"

SIGN_KEYS: tuple[str, ...] = ("left", "right", "forward", "backwards")
_SIGN_ALIASES = {"backward": "backwards", "back": "backwards", "forwards": "forward", "ahead": "forward"}
_RETRYABLE_HTTP = {408, 409, 425, 429, 500, 502, 503, 504}


def system_prompt() -> str:
    """The system message: the paper's system prompt, then ours saying JSON texts are data."""
    return load_prompt("system") + "\n" + load_prompt("system_data")


class MalformedAnswer(ValueError):
    """An answer does not have the format its prompt asks for (the message says what is wrong)."""


def _price_for(model: str, table: dict[str, tuple[float, float]]) -> tuple[float, float] | None:
    """(input, output) USD per 1M tokens by longest model-name prefix, or None."""
    name = model.lower().rsplit("/", 1)[-1]
    for prefix in sorted(table, key=len, reverse=True):
        if name.startswith(prefix.lower()):
            p_in, p_out = table[prefix]
            return float(p_in), float(p_out)
    return None


def cost_usd(
    model: str, tokens_in: int | None, tokens_out: int | None, prices: dict[str, tuple[float, float]] | None = None
) -> float | None:
    """Cost of one call from ``prices`` (default :data:`PRICES_PER_MTOK`); None for unknown models or counts."""
    if tokens_in is None or tokens_out is None:
        return None
    price = _price_for(model, PRICES_PER_MTOK if prices is None else prices)
    if price is None:
        return None
    return (tokens_in * price[0] + tokens_out * price[1]) / 1e6


def is_loopback(base_url: str) -> bool:
    """Whether ``base_url`` names this machine (localhost, 127.0.0.0/8, ::1)."""
    host = (urllib.parse.urlsplit(base_url).hostname or "").lower()
    return host in ("localhost", "::1", "0.0.0.0") or host.startswith("127.")


def is_reasoning_model(model: str) -> bool:
    """OpenAI reasoning models (o1, o3, o4, gpt-5 ...), which reject ``max_tokens`` and a set temperature."""
    name = model.lower().rsplit("/", 1)[-1]
    return bool(re.match(r"(o\d\b|o\d-|o\d$|gpt-5)", name))


def _error_fields(detail: str) -> tuple[str, str, str]:
    """(message, param, code) of an OpenAI-style error body (message = the raw text when not JSON)."""
    try:
        data = json.loads(detail)
    except (ValueError, TypeError):
        return detail.strip(), "", ""
    err = data.get("error", data) if isinstance(data, dict) else data
    if isinstance(err, dict):
        msg = err.get("message") or err.get("detail") or json.dumps(err)
        return str(msg).strip(), str(err.get("param") or ""), str(err.get("code") or "")
    if isinstance(err, str):
        return err.strip(), "", ""
    return detail.strip(), "", ""


def encode_png(image: np.ndarray) -> bytes:
    """PNG bytes of an HxWx3 uint8 RGB image (or HxW grayscale).

    Raises:
        ValueError: not an image array.
    """
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim not in (2, 3):
        raise ValueError(f"expected an HxWx3 uint8 image, got {getattr(image, 'shape', type(image))}")
    bgr = image if image.ndim == 2 else cv2.cvtColor(np.ascontiguousarray(image[:, :, :3]), cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", bgr)
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


# ----------------------------------------------------------------------------------------------
# Answer validation (one function per prompt)
# ----------------------------------------------------------------------------------------------


def parse_choice(text: str, snapshot: Snapshot) -> int:
    """Prompt 1: the last bracketed integer, which must be an unvisited index of ``snapshot``."""
    found = re.findall(r"\[\s*(\d+)\s*\]", text)
    if not found:
        raise MalformedAnswer("the answer has no chosen landmark index in brackets, like [3]")
    index = int(found[-1])
    if not 0 <= index < len(snapshot.landmarks):
        raise MalformedAnswer(f"landmark [{index}] does not exist; valid indices are 0-{len(snapshot.landmarks) - 1}")
    if snapshot.landmarks[index].visited:
        free = snapshot.unvisited_indices()
        raise MalformedAnswer(
            f"landmark [{index}] is already visited; choose an unvisited one: {', '.join(map(str, free))}"
        )
    return index


def parse_label(text: str) -> tuple[str | int, float]:
    """Prompt 2: ``number; confidence`` with number a room number, -1 or -2, confidence 0..1."""
    clean = text.strip().strip("`\"'").strip()
    if ";" not in clean:
        raise MalformedAnswer(
            "the answer must be the number and the confidence separated by a semicolon, e.g. 3027; 0.85"
        )
    head, _, tail = clean.rpartition(";")
    head = head.strip().strip("*").strip()
    tail = tail.strip().strip("*").rstrip(".").strip()
    try:
        conf = float(tail)
    except ValueError:
        raise MalformedAnswer(f"the confidence {tail!r} is not a number between 0 and 1") from None
    if not (0.0 <= conf <= 1.0) or math.isnan(conf):
        raise MalformedAnswer(f"the confidence {conf} is not between 0 and 1")
    if re.fullmatch(r"-\s*1", head):
        return -1, conf
    if re.fullmatch(r"-\s*2", head):
        return -2, conf
    m = re.search(r"(?<![A-Za-z0-9])([A-Za-z]{0,2}\d{1,6}[A-Za-z]?)(?![A-Za-z0-9])", head)
    if m is None:
        raise MalformedAnswer(f"the door number {head!r} is not a room number, -1 or -2")
    return m.group(1), conf


def parse_sign(text: str) -> dict[str, list[str]]:
    """Prompt 3: the dict ``{'left': [...], 'right': [...], 'forward': [...], 'backwards': [...]}``."""
    clean = re.sub(r"```(?:json|python)?", "", text).strip()
    start, end = clean.find("{"), clean.rfind("}")
    if start < 0 or end <= start:
        raise MalformedAnswer(
            "the answer must be a dict like {'left': [...], 'right': [...], 'forward': [...], 'backwards': [...]}"
        )
    body = clean[start : end + 1]
    try:
        value = ast.literal_eval(body)
    except (ValueError, SyntaxError):
        try:
            value = json.loads(body)
        except json.JSONDecodeError:
            raise MalformedAnswer(f"the dict {body[:80]!r} is not valid Python or JSON") from None
    if not isinstance(value, dict):
        raise MalformedAnswer("the answer must be a dict")
    rows: dict[str, list[str]] = {k: [] for k in SIGN_KEYS}
    for key, items in value.items():
        k = str(key).strip().lower()
        k = _SIGN_ALIASES.get(k, k)
        if k not in rows:
            raise MalformedAnswer(f"unknown key {key!r}; the keys must be left, right, forward, backwards")
        if items is None:
            items = []
        if isinstance(items, str):
            items = [items] if items.strip() else []
        if not isinstance(items, list | tuple) or not all(isinstance(x, str | int) for x in items):
            raise MalformedAnswer(f"the value of {key!r} must be a list of strings")
        rows[k] += [str(x).strip() for x in items if str(x).strip()]
    return rows


def parse_interaction(text: str) -> int:
    """Prompt 4: the number 1, 2 or 3 and only the number."""
    clean = text.strip().strip("`\"'*").strip()
    m = re.fullmatch(r"([123])\s*[.)]?", clean) or re.match(r"([123])\b", clean)
    if m is None:
        raise MalformedAnswer("the answer must be only the number 1, 2 or 3")
    return int(m.group(1))


def parse_note(text: str) -> str:
    """Prompt 5: ``Note: ...`` (quotes stripped)."""
    clean = text.strip().strip("`\"'").strip()
    m = re.search(r"\bnote\s*:\s*(.+)", clean, flags=re.IGNORECASE | re.DOTALL)
    if m is None or not m.group(1).strip():
        raise MalformedAnswer('the answer must be in the format "Note: note to self"')
    return "Note: " + " ".join(m.group(1).strip().strip("\"'").split())


# ----------------------------------------------------------------------------------------------
# The backend
# ----------------------------------------------------------------------------------------------


class _Transient(Exception):
    """A retryable transport failure."""


@dataclass
class _Answer:
    text: str
    usage: dict[str, Any]
    cached: bool


#: Request parameters a server may reject as unsupported (retried once without / renamed).
_OPTIONAL_PARAMS = ("max_tokens", "max_completion_tokens", "temperature")


class OpenAIBackend:
    """Chat-completions client implementing :class:`reasonnav.vlm.base.Backend`.

    Args:
        base_url: server root up to ``/v1`` (``http://localhost:8000/v1`` for vLLM,
            ``http://localhost:11434/v1`` for Ollama, ``http://localhost:8080/v1`` for llama.cpp).
        model: model name the server knows.
        api_key: bearer token; defaults to ``$OPENAI_API_KEY`` then ``$REASONNAV_API_KEY``; local
            servers may need none.
        timeout: seconds per HTTP request.
        max_retries: retries per request on 429 / 5xx / connection errors / timeouts. After a call
            failed for good, later calls get at most one retry until one succeeds again (a dead
            server is given up quickly; the failure policy then ends the episode).
        backoff: first retry delay in seconds; doubles each retry (capped at ``max_backoff``).
        max_backoff: longest delay between retries, seconds.
        max_reasks: how many times a malformed answer is re-asked before giving up.
        cache: record / replay cache of responses (None: no cache).
        temperature: sampling temperature; None sends none (the server's default); ``"auto"``: 0
            except for reasoning models (o1/o3/o4/gpt-5), which accept only their default.
        max_tokens: completion limit per request.
        token_param: the request field carrying ``max_tokens``: ``max_tokens``,
            ``max_completion_tokens``, or ``auto`` (``max_completion_tokens`` for api.openai.com and
            reasoning models, ``max_tokens`` for other servers). A 400 naming the field as
            unsupported switches it once.
        prices: USD per 1M tokens ``{model prefix: (input, output)}``; replaces the built-in list
            price table :data:`PRICES_PER_MTOK` when given.
        free: the server costs nothing (a local model); None: free when ``base_url`` is loopback
            and ``prices`` does not name the model.
        name: backend name recorded in CallRecords.
        sleep: the delay function (tests pass a fake one).
        extra_headers: extra HTTP headers (never recorded).
    """

    def __init__(
        self,
        base_url: str = "https://api.openai.com/v1",
        model: str = "gpt-4.1",
        api_key: str | None = None,
        timeout: float = 60.0,
        max_retries: int = 4,
        backoff: float = 1.0,
        max_backoff: float = 30.0,
        max_reasks: int = 2,
        cache: ResponseCache | None = None,
        temperature: float | str | None = "auto",
        max_tokens: int = 1024,
        token_param: str = "auto",
        prices: dict[str, Any] | None = None,
        free: bool | None = None,
        name: str = "openai",
        sleep: Callable[[float], None] = time.sleep,
        extra_headers: dict[str, str] | None = None,
    ) -> None:
        if not base_url or not re.match(r"https?://", base_url):
            raise ValueError(f"base_url must start with http:// or https://, got {base_url!r}")
        if max_retries < 0 or max_reasks < 0 or not timeout > 0:
            raise ValueError("max_retries and max_reasks must be >= 0 and timeout > 0")
        if token_param not in ("auto", "max_tokens", "max_completion_tokens"):
            raise ValueError(f"token_param must be auto, max_tokens or max_completion_tokens, got {token_param!r}")
        if int(max_tokens) < 1:
            raise ValueError(f"max_tokens must be >= 1, got {max_tokens!r}")
        self.name = name
        self.base_url = base_url.rstrip("/")
        self.model = model
        self._api_key = (
            api_key
            if api_key is not None
            else (os.environ.get("OPENAI_API_KEY") or os.environ.get("REASONNAV_API_KEY") or None)
        )
        self.timeout = float(timeout)
        self.max_retries = int(max_retries)
        self.backoff = float(backoff)
        self.max_backoff = float(max_backoff)
        self.max_reasks = int(max_reasks)
        self.cache = cache
        reasoning = is_reasoning_model(model)
        if temperature == "auto":
            temperature = None if reasoning else 0.0
        elif temperature is not None:
            try:
                temperature = float(temperature)
            except (TypeError, ValueError):
                raise ValueError(f"temperature must be a number, 'auto' or None, got {temperature!r}") from None
            if not 0.0 <= temperature <= 2.0:
                raise ValueError(f"temperature must be between 0 and 2, got {temperature}")
        self.temperature = temperature
        self.max_tokens = int(max_tokens)
        if token_param == "auto":
            openai = self.base_url.startswith("https://api.openai.com")
            token_param = "max_completion_tokens" if reasoning or openai else "max_tokens"
        self.token_param = token_param
        self.prices = _parse_prices(prices)
        self.free = is_loopback(self.base_url) if free is None else bool(free)
        self._sleep = sleep
        self._extra_headers = dict(extra_headers or {})
        self._lock = threading.Lock()  # guards the counters
        self._call_lock = threading.Lock()  # one call at a time
        self._dropped: set[str] = set()
        self._adjusted: set[str] = set()
        self._failed_calls_in_a_row = 0
        self._totals: dict[str, int] = {
            "requests": 0, "responses": 0, "retries": 0, "reasks": 0, "tokens_in": 0, "tokens_out": 0,
            "failed_calls": 0, "compat_retries": 0,
        }
        self._compat: list[str] = []

    #: The decision node thins frontiers for a decider that reads the map picture.
    reads_map_image = True

    def __repr__(self) -> str:
        key = "***" if self._api_key else None
        return f"OpenAIBackend(base_url={self.base_url!r}, model={self.model!r}, api_key={key!r})"

    __str__ = __repr__

    @property
    def has_key(self) -> bool:
        """Whether an API key is configured (the key itself is not exposed)."""
        return bool(self._api_key)

    def _redact(self, text: str) -> str:
        if self._api_key and self._api_key in text:
            text = text.replace(self._api_key, "***")
        return text

    # -- accounting --------------------------------------------------------------------------
    def price(self) -> tuple[float, float] | None:
        """(input, output) USD per 1M tokens for this model and server, or None when unknown."""
        if self.prices is not None:
            found = _price_for(self.model, self.prices)
            if found is not None:
                return found
        if self.free:
            return (0.0, 0.0)
        if self.prices is None:
            return _price_for(self.model, PRICES_PER_MTOK)
        return None

    def cost(self, tokens_in: int | None, tokens_out: int | None) -> float | None:
        """USD for these token counts (None: unknown price or counts)."""
        price = self.price()
        if price is None or tokens_in is None or tokens_out is None:
            return None
        return (tokens_in * price[0] + tokens_out * price[1]) / 1e6

    def _count_usage(self, usage: Any) -> tuple[int, int] | None:
        if not isinstance(usage, dict) or not ("prompt_tokens" in usage or "completion_tokens" in usage):
            return None
        t_in, t_out = int(usage.get("prompt_tokens") or 0), int(usage.get("completion_tokens") or 0)
        self._totals["responses"] += 1
        self._totals["tokens_in"] += t_in
        self._totals["tokens_out"] += t_out
        return t_in, t_out

    def usage_totals(self) -> dict[str, Any]:
        """Everything this client sent and was told, summed over every HTTP response.

        Retries, re-asks, compatibility retries and failed calls included (a replayed answer counts
        the usage it was recorded with). Keys: ``requests``, ``responses`` (with usage), ``retries``,
        ``reasks``, ``compat_retries``, ``failed_calls``, ``tokens_in``, ``tokens_out``,
        ``cost_usd`` (None: unknown price), ``price`` (``free``, ``configured``, ``list`` or
        ``unknown``), ``compat`` (parameters dropped or renamed after a 400).
        """
        with self._lock:
            out: dict[str, Any] = dict(self._totals)
            out["compat"] = list(self._compat)
        out["cost_usd"] = self.cost(out["tokens_in"], out["tokens_out"])
        if self.prices is not None and _price_for(self.model, self.prices) is not None:
            out["price"] = "configured"
        elif self.free:
            out["price"] = "free"
        elif out["cost_usd"] is not None:
            out["price"] = "list"
        else:
            out["price"] = "unknown"
        return out

    # -- transport ---------------------------------------------------------------------------
    def request_body(self, wire_messages: list[dict[str, Any]]) -> dict[str, Any]:
        """The JSON body of one chat-completions request (after any compatibility adjustment)."""
        body: dict[str, Any] = {"model": self.model, "messages": wire_messages}
        if self.token_param not in self._dropped:
            body[self.token_param] = self.max_tokens
        if self.temperature is not None and "temperature" not in self._dropped:
            body["temperature"] = self.temperature
        return body

    def _adjust_for(self, message: str, param: str, code: str) -> str | None:
        """After a 400: drop / rename one unsupported parameter we sent; what was done, or None."""
        low = message.lower()
        if not (code in ("unsupported_parameter", "unsupported_value") or any(
            w in low for w in ("unsupported", "not supported", "unrecognized", "unknown parameter",
                               "extra inputs are not permitted", "not allowed", "does not support")
        )):
            return None
        sent = [self.token_param] + (["temperature"] if self.temperature is not None else [])
        named = param if param in sent else next((p for p in sent if re.search(rf"\b{p}\b", message)), "")
        if not named or named in self._adjusted or named in self._dropped:
            return None
        self._adjusted.add(named)
        if named == "temperature":
            self._dropped.add("temperature")
            return "temperature dropped"
        other = "max_completion_tokens" if named == "max_tokens" else "max_tokens"
        if other in message and other not in self._adjusted:
            self.token_param = other
            return f"{named} renamed {other}"
        self._dropped.add(named)
        return f"{named} dropped"

    def _post_once(self, wire_messages: list[dict[str, Any]]) -> _Answer:
        """One HTTP request. Raises _Transient (retry), BackendRefused (never retry) or BackendError."""
        for _ in range(len(_OPTIONAL_PARAMS) + 1):  # each optional parameter may be adjusted once
            body = self.request_body(wire_messages)
            headers = {"Content-Type": "application/json", **self._extra_headers}
            if self._api_key:
                headers["Authorization"] = f"Bearer {self._api_key}"
            req = urllib.request.Request(
                f"{self.base_url}/chat/completions", data=json.dumps(body).encode("utf-8"), headers=headers,
                method="POST",
            )
            with self._lock:
                self._totals["requests"] += 1
            try:
                with urllib.request.urlopen(req, timeout=self.timeout) as resp:
                    raw = resp.read()
            except urllib.error.HTTPError as exc:
                detail = ""
                try:
                    detail = exc.read().decode("utf-8", "replace")[:2000]
                except Exception:  # noqa: BLE001 - the body is only for the message
                    pass
                detail = self._redact(detail)
                try:  # an error body may still report usage; count it
                    with self._lock:
                        self._count_usage(json.loads(detail).get("usage"))
                except (ValueError, AttributeError, TypeError):
                    pass
                message, param, code = _error_fields(detail)
                message = " ".join(message.split())[:300]
                if exc.code in _RETRYABLE_HTTP:
                    retry_after = exc.headers.get("Retry-After") if exc.headers else None
                    raise _Transient(f"HTTP {exc.code} {message}".strip(), retry_after) from None
                if exc.code in (400, 422):
                    with self._lock:
                        done = self._adjust_for(message, param, code)
                        if done is not None:
                            self._compat.append(done)
                            self._totals["compat_retries"] += 1
                    if done is not None:
                        log.warning("%s: server rejected a parameter (%s); %s, retrying once", self.name, message,
                                    done)
                        continue
                raise BackendRefused(self.base_url, self.model, exc.code, message) from None
            except TimeoutError as exc:
                raise _Transient(f"timed out after {self.timeout:g} s ({exc})", None) from None
            except urllib.error.URLError as exc:
                if isinstance(exc.reason, TimeoutError | socket.timeout):
                    raise _Transient(f"timed out after {self.timeout:g} s", None) from None
                raise _Transient(f"connection error: {exc.reason}", None) from None
            except (ConnectionError, HTTPException, OSError) as exc:
                raise _Transient(f"connection error: {exc}", None) from None
            try:
                data = json.loads(raw.decode("utf-8"))
            except (ValueError, UnicodeDecodeError) as exc:
                raise _Transient(f"malformed chat-completions response ({exc}): {raw[:200]!r}", None) from None
            usage = data.get("usage") if isinstance(data, dict) else None
            with self._lock:
                self._count_usage(usage)
            try:
                content = data["choices"][0]["message"]["content"]
            except (KeyError, IndexError, TypeError) as exc:
                raise _Transient(f"malformed chat-completions response (no {exc}): {raw[:200]!r}", None) from None
            if isinstance(content, list):  # some servers return content parts
                content = "".join(p.get("text", "") for p in content if isinstance(p, dict))
            if content is None:
                content = ""
            return _Answer(str(content), usage if isinstance(usage, dict) else {}, False)
        raise BackendRefused(self.base_url, self.model, 400, "parameters rejected after every adjustment")

    def preflight(self, attempts: int = 3, delay: float = 0.5) -> None:
        """Ask the server once before the episode (``GET /models``, no tokens): a wrong key or no server ends it early.

        Raises:
            BackendRefused: the server answers 401 or 403.
            BackendError: no server answers at ``base_url`` (connection refused / unreachable,
                ``attempts`` times ``delay`` seconds apart).

        Any other answer (200, 404 from a server without the endpoint, a timeout from a slow
        server) passes: the chat calls themselves will tell. Nothing is sent in replay mode.
        """
        if self.cache is not None and self.cache.mode == "replay":
            return
        headers = dict(self._extra_headers)
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        last = ""
        for attempt in range(max(1, attempts)):
            req = urllib.request.Request(f"{self.base_url}/models", headers=headers, method="GET")
            try:
                with urllib.request.urlopen(req, timeout=min(self.timeout, 10.0)) as resp:
                    resp.read(1 << 16)
                return
            except urllib.error.HTTPError as exc:
                if exc.code in (401, 403):
                    try:
                        detail = self._redact(exc.read().decode("utf-8", "replace")[:2000])
                    except Exception:  # noqa: BLE001 - the body is only for the message
                        detail = ""
                    message = " ".join(_error_fields(detail)[0].split())[:300]
                    raise BackendRefused(self.base_url, self.model, exc.code, message) from None
                return
            except TimeoutError:
                return
            except urllib.error.URLError as exc:
                if isinstance(exc.reason, TimeoutError | socket.timeout):
                    return
                last = str(exc.reason)
            except (ConnectionError, HTTPException, OSError) as exc:
                last = str(exc)
            if attempt + 1 < attempts:
                self._sleep(delay)
        raise BackendError(f"{self.name}: no server answers at {self.base_url} ({last}; {attempts} attempts)")

    def _request(self, messages: list[dict[str, Any]], images: dict[str, str], rec: CallRecord) -> _Answer:
        """One logical request: cache lookup, then the HTTP call with bounded retries."""
        key = request_key(self.model, messages)
        if self.cache is not None and self.cache.mode == "replay":
            entry = self.cache.lookup(key)
            usage = dict(entry.get("usage") or {})
            with self._lock:
                self._totals["requests"] += 1
                self._count_usage(usage)
            return _Answer(str(entry.get("text", "")), usage, True)
        if self.base_url.startswith("https://api.openai.com") and not self._api_key:
            raise BackendError(f"{self.name}: no API key; set OPENAI_API_KEY or REASONNAV_API_KEY")
        wire = _expand_images(messages, images)
        last = ""
        # After a call that failed for good, one retry only, until the server answers again.
        retries = self.max_retries if self._failed_calls_in_a_row == 0 else min(1, self.max_retries)
        for attempt in range(retries + 1):
            rec.attempts += 1
            try:
                answer = self._post_once(wire)
                break
            except _Transient as exc:
                last = str(exc.args[0])
                rec.error = last
                if attempt >= retries:
                    raise BackendError(
                        f"{self.name}: request to {self.base_url} failed after {attempt + 1} attempts: {last}"
                    ) from None
                with self._lock:
                    self._totals["retries"] += 1
                delay = min(self.backoff * (2**attempt), self.max_backoff)
                if last.startswith("connection error"):  # nothing listens: retry soon, give up soon
                    delay = min(delay, 0.25 * (2**attempt))
                retry_after = exc.args[1] if len(exc.args) > 1 else None
                if retry_after:
                    try:
                        delay = min(max(delay, float(retry_after)), self.max_backoff)
                    except ValueError:
                        pass
                log.warning("%s: %s; retry %d/%d in %.1f s", self.name, last, attempt + 1, retries, delay)
                self._sleep(delay)
        if self.cache is not None:
            self.cache.store(key, self.model, answer.text, answer.usage)
        return answer

    def _chat(
        self, kind: str, prompt: str, images: list[np.ndarray], validate: Callable[[str], Any]
    ) -> tuple[Any, CallRecord]:
        """Ask, validate, re-ask on malformed answers; returns (parsed value, record).

        A failure raises BackendError (BackendRefused for a refused request) with the call's
        record attached as ``exc.record`` (tokens of the failed attempts included).
        """
        t0 = time.perf_counter()
        image_urls: dict[str, str] = {}
        content: list[dict[str, Any]] = [{"type": "text", "text": prompt}]
        for img in images:
            png = encode_png(img)
            digest = "sha256:" + hashlib.sha256(png).hexdigest()
            image_urls[digest] = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
            content.append({"type": "image_url", "image_url": {"url": digest}})
        messages: list[dict[str, Any]] = [
            {"role": "system", "content": system_prompt()},
            {"role": "user", "content": content},
        ]
        rec = CallRecord(kind=kind, backend=self.name, model=self.model, attempts=0)
        tokens_in = tokens_out = 0
        have_usage = False
        self._call_lock.acquire()
        with self._lock:
            before = (self._totals["tokens_in"], self._totals["tokens_out"], self._totals["responses"])
        ok = False
        try:
            for ask in range(self.max_reasks + 1):
                answer = self._request(messages, image_urls, rec)
                if answer.cached:
                    rec.cached = True
                    rec.attempts += 1
                rec.response.append(answer.text)
                try:
                    value = validate(answer.text)
                except MalformedAnswer as exc:
                    rec.error = f"malformed answer: {exc}"
                    if ask >= self.max_reasks:
                        raise BackendError(
                            f"{self.name}: {kind} answer still malformed after {ask + 1} tries: {exc}; "
                            f"last answer: {answer.text[:200]!r}"
                        ) from None
                    with self._lock:
                        self._totals["reasks"] += 1
                    messages = messages + [
                        {"role": "assistant", "content": answer.text},
                        {
                            "role": "user",
                            "content": f"Your answer is not in the required format: {exc}. "
                            "Answer again, following the instructions exactly.",
                        },
                    ]
                    continue
                rec.error = ""
                ok = True
                return value, rec
        except BackendError as exc:
            exc.record = rec  # type: ignore[attr-defined]
            raise
        finally:
            self._call_lock.release()
            with self._lock:
                tokens_in = self._totals["tokens_in"] - before[0]
                tokens_out = self._totals["tokens_out"] - before[1]
                have_usage = self._totals["responses"] > before[2]
                if ok:
                    self._failed_calls_in_a_row = 0
                else:
                    self._failed_calls_in_a_row += 1
                    self._totals["failed_calls"] += 1
            rec.prompt = messages
            rec.latency_s = time.perf_counter() - t0
            if have_usage:
                rec.tokens_in, rec.tokens_out = tokens_in, tokens_out
                rec.cost_usd = self.cost(tokens_in, tokens_out)
        raise BackendError(f"{self.name}: {kind}: no answer")  # not reached

    # -- the five prompts --------------------------------------------------------------------
    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1 (see :class:`reasonnav.vlm.base.Backend`).

        World text in the JSON is cleaned and capped (:mod:`reasonnav.vlm.world_text`). Without the
        image (No Map Image) or the JSON (No JSON) the prompt is worded for the input that remains.
        """
        if not snapshot.unvisited_indices():
            raise BackendError(f"{self.name}: choose_landmark: every landmark in the snapshot is visited")
        target = world_text.clean(target, world_text.GOAL_CAP)
        if not use_json:
            prompt = render("choose_landmark_no_json", target=target)
        else:
            name = "choose_landmark" if map_image is not None else "choose_landmark_no_map"
            prompt = render(name, target=target, vlm_keypt_dict=world_text.prompt_json_text(snapshot))
        images = [map_image] if map_image is not None else []
        index, rec = self._chat("choose_landmark", prompt, images, lambda t: parse_choice(t, snapshot))
        return Choice(index=index, reasoning=rec.response[-1], record=rec)

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2."""
        (value, conf), rec = self._chat("read_label", render("read_label"), [image], parse_label)
        return LabelReading(value=value, confidence=conf, record=rec)

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3 (each row read is cleaned and capped before it is stored)."""
        rows, rec = self._chat("read_sign", render("read_sign"), [image], parse_sign)
        rows = {k: [world_text.clean(r, world_text.ROW_CAP) for r in v][: world_text.MAX_ROWS] for k, v in rows.items()}
        return SignReading(rows=rows, record=rec)

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4 (what was learned goes in as a quoted JSON string)."""
        goal_text = None if goal is None else world_text.clean(goal, world_text.GOAL_CAP)
        prompt = render("choose_interaction", goal=goal_text, learned_info=world_text.quoted(learned_info))
        kind, rec = self._chat("choose_interaction", prompt, [], parse_interaction)
        return InteractionChoice(kind=kind, record=rec)

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5 (the conversation goes in as a JSON list of quoted turns)."""
        prompt = render(
            "write_note",
            goal=world_text.clean(goal, world_text.GOAL_CAP),
            robot_facing=world_text.clean(robot_facing, 20),
            conversation_history=world_text.conversation_json(conversation),
        )
        images = [map_image] if map_image is not None else []
        text, rec = self._chat("write_note", prompt, images, parse_note)
        return Note(text=world_text.clean(text, world_text.NOTE_CAP), record=rec)


def _parse_prices(prices: dict[str, Any] | None) -> dict[str, tuple[float, float]] | None:
    """Validate a price table ``{model prefix: (input, output) USD per 1M tokens}`` (also ``{"input":, "output":}``)."""
    if prices is None:
        return None
    if not isinstance(prices, dict):
        raise ValueError(f"prices must map a model prefix to [input, output] USD per 1M tokens, got {prices!r}")
    out: dict[str, tuple[float, float]] = {}
    for model, value in prices.items():
        if isinstance(value, dict):
            value = (value.get("input"), value.get("output"))
        try:
            p_in, p_out = (float(v) for v in value)
        except (TypeError, ValueError):
            raise ValueError(
                f"price of {model!r} must be [input, output] USD per 1M tokens, got {value!r}"
            ) from None
        if p_in < 0 or p_out < 0 or not (math.isfinite(p_in) and math.isfinite(p_out)):
            raise ValueError(f"price of {model!r} must be finite and >= 0, got {value!r}")
        out[str(model)] = (p_in, p_out)
    return out


def _expand_images(messages: list[dict[str, Any]], images: dict[str, str]) -> list[dict[str, Any]]:
    """Messages as sent: each ``sha256:...`` image URL replaced by its data URL."""
    out = []
    for msg in messages:
        content = msg["content"]
        if isinstance(content, list):
            parts = []
            for part in content:
                if part.get("type") == "image_url":
                    url = part["image_url"]["url"]
                    parts.append({"type": "image_url", "image_url": {"url": images.get(url, url)}})
                else:
                    parts.append(part)
            out.append({"role": msg["role"], "content": parts})
        else:
            out.append(dict(msg))
    return out


#: Keys of a VLM config file (``reasonnav run --vlm-config FILE``) and the client argument each sets.
CONFIG_KEYS: dict[str, str] = {
    "base_url": "base_url",
    "model": "model",
    "timeout": "timeout",
    "retries": "max_retries",
    "max_retries": "max_retries",
    "backoff": "backoff",
    "max_backoff": "max_backoff",
    "reasks": "max_reasks",
    "max_reasks": "max_reasks",
    "temperature": "temperature",
    "max_tokens": "max_tokens",
    "token_param": "token_param",
    "prices": "prices",
    "free": "free",
    "max_consecutive_failures": "max_consecutive_failures",
}


def load_vlm_config(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a VLM config file (YAML or JSON) into :class:`OpenAIBackend` keyword arguments.

    Keys: see :data:`CONFIG_KEYS` (``retries`` = ``max_retries``; ``prices`` maps a model prefix to
    ``[input, output]`` USD per 1M tokens; ``free: true`` for a local server;
    ``max_consecutive_failures`` is the failure policy's). The API key is never read from a file.

    Raises:
        ValueError: unreadable file, unknown key or a value of the wrong type (the message names it).
    """
    import yaml

    try:
        data = yaml.safe_load(open(path, encoding="utf-8").read())  # noqa: SIM115 - read at once
    except OSError as exc:
        raise ValueError(f"--vlm-config {path}: cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"--vlm-config {path}: not YAML/JSON: {str(exc).splitlines()[0]}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"--vlm-config {path}: must be a mapping of settings, got {type(data).__name__}")
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key in ("api_key", "key"):
            raise ValueError(f"--vlm-config {path}: keys are read from OPENAI_API_KEY / REASONNAV_API_KEY, not files")
        if key not in CONFIG_KEYS:
            raise ValueError(f"--vlm-config {path}: unknown key {key!r}; known: {', '.join(CONFIG_KEYS)}")
        out[CONFIG_KEYS[key]] = value
    for key in ("timeout", "backoff", "max_backoff"):
        if key in out and (isinstance(out[key], bool) or not isinstance(out[key], int | float) or out[key] <= 0):
            raise ValueError(f"--vlm-config {path}: {key} must be a number > 0, got {out[key]!r}")
    for key in ("max_retries", "max_reasks", "max_tokens", "max_consecutive_failures"):
        if key in out and (isinstance(out[key], bool) or not isinstance(out[key], int) or out[key] < 0):
            raise ValueError(f"--vlm-config {path}: {key} must be an integer >= 0, got {out[key]!r}")
    if "free" in out and not isinstance(out["free"], bool):
        raise ValueError(f"--vlm-config {path}: free must be true or false, got {out['free']!r}")
    if "prices" in out:
        _parse_prices(out["prices"])
    return out
