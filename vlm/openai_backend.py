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
import urllib.request
from collections.abc import Callable
from dataclasses import dataclass
from http.client import HTTPException
from typing import Any

import cv2
import numpy as np

from reasonnav.perception.landmarks import Snapshot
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


class MalformedAnswer(ValueError):
    """An answer does not have the format its prompt asks for (the message says what is wrong)."""


def cost_usd(model: str, tokens_in: int | None, tokens_out: int | None) -> float | None:
    """Cost of one call from :data:`PRICES_PER_MTOK`; None for unknown models or token counts."""
    if tokens_in is None or tokens_out is None:
        return None
    name = model.lower().rsplit("/", 1)[-1]
    for prefix in sorted(PRICES_PER_MTOK, key=len, reverse=True):
        if name.startswith(prefix):
            p_in, p_out = PRICES_PER_MTOK[prefix]
            return (tokens_in * p_in + tokens_out * p_out) / 1e6
    return None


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


class OpenAIBackend:
    """Chat-completions client implementing :class:`reasonnav.vlm.base.Backend`.

    Args:
        base_url: server root up to ``/v1`` (``http://localhost:8000/v1`` for vLLM,
            ``http://localhost:11434/v1`` for Ollama, ``http://localhost:8080/v1`` for llama.cpp).
        model: model name the server knows.
        api_key: bearer token; defaults to ``$OPENAI_API_KEY`` then ``$REASONNAV_API_KEY``; local
            servers may need none.
        timeout: seconds per HTTP request.
        max_retries: retries per request on 429 / 5xx / connection errors / timeouts.
        backoff: first retry delay in seconds; doubles each retry (capped at ``max_backoff``).
        max_backoff: longest delay between retries, seconds.
        max_reasks: how many times a malformed answer is re-asked before giving up.
        cache: record / replay cache of responses (None: no cache).
        temperature: sampling temperature (None: the server's default, for models that reject it).
        max_tokens: completion limit per request.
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
        temperature: float | None = 0.0,
        max_tokens: int = 1024,
        name: str = "openai",
        sleep: Callable[[float], None] = time.sleep,
        extra_headers: dict[str, str] | None = None,
    ) -> None:
        if not base_url or not re.match(r"https?://", base_url):
            raise ValueError(f"base_url must start with http:// or https://, got {base_url!r}")
        if max_retries < 0 or max_reasks < 0 or timeout <= 0:
            raise ValueError("max_retries and max_reasks must be >= 0 and timeout > 0")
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
        self.temperature = temperature
        self.max_tokens = int(max_tokens)
        self._sleep = sleep
        self._extra_headers = dict(extra_headers or {})
        self._lock = threading.Lock()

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

    # -- transport ---------------------------------------------------------------------------
    def _post_once(self, wire_messages: list[dict[str, Any]]) -> _Answer:
        body: dict[str, Any] = {"model": self.model, "messages": wire_messages, "max_tokens": self.max_tokens}
        if self.temperature is not None:
            body["temperature"] = self.temperature
        headers = {"Content-Type": "application/json", **self._extra_headers}
        if self._api_key:
            headers["Authorization"] = f"Bearer {self._api_key}"
        req = urllib.request.Request(
            f"{self.base_url}/chat/completions", data=json.dumps(body).encode("utf-8"), headers=headers, method="POST"
        )
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as resp:
                raw = resp.read()
        except urllib.error.HTTPError as exc:
            detail = ""
            try:
                detail = exc.read().decode("utf-8", "replace")[:300]
            except Exception:  # noqa: BLE001 - the body is only for the message
                pass
            detail = self._redact(detail)
            if exc.code in _RETRYABLE_HTTP:
                retry_after = exc.headers.get("Retry-After") if exc.headers else None
                raise _Transient(f"HTTP {exc.code} {detail}".strip(), retry_after) from None
            raise BackendError(f"{self.name}: HTTP {exc.code} from {self.base_url}: {detail}".strip()) from None
        except TimeoutError as exc:
            raise _Transient(f"timed out after {self.timeout:.0f} s ({exc})", None) from None
        except urllib.error.URLError as exc:
            if isinstance(exc.reason, TimeoutError | socket.timeout):
                raise _Transient(f"timed out after {self.timeout:.0f} s", None) from None
            raise _Transient(f"connection error: {exc.reason}", None) from None
        except (ConnectionError, HTTPException, OSError) as exc:
            raise _Transient(f"connection error: {exc}", None) from None
        try:
            data = json.loads(raw.decode("utf-8"))
            content = data["choices"][0]["message"]["content"]
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            raise _Transient(f"malformed chat-completions response ({exc}): {raw[:200]!r}", None) from None
        if isinstance(content, list):  # some servers return content parts
            content = "".join(p.get("text", "") for p in content if isinstance(p, dict))
        if content is None:
            content = ""
        usage = data.get("usage") or {}
        return _Answer(str(content), usage if isinstance(usage, dict) else {}, False)

    def _request(self, messages: list[dict[str, Any]], images: dict[str, str], rec: CallRecord) -> _Answer:
        """One logical request: cache lookup, then the HTTP call with bounded retries."""
        key = request_key(self.model, messages)
        if self.cache is not None and self.cache.mode == "replay":
            entry = self.cache.lookup(key)
            return _Answer(str(entry.get("text", "")), dict(entry.get("usage") or {}), True)
        if self.base_url.startswith("https://api.openai.com") and not self._api_key:
            raise BackendError(f"{self.name}: no API key; set OPENAI_API_KEY or REASONNAV_API_KEY")
        wire = _expand_images(messages, images)
        last = ""
        for attempt in range(self.max_retries + 1):
            rec.attempts += 1
            try:
                answer = self._post_once(wire)
                break
            except _Transient as exc:
                last = str(exc.args[0])
                rec.error = last
                if attempt >= self.max_retries:
                    raise BackendError(
                        f"{self.name}: request to {self.base_url} failed after {attempt + 1} attempts: {last}"
                    ) from None
                delay = min(self.backoff * (2**attempt), self.max_backoff)
                retry_after = exc.args[1] if len(exc.args) > 1 else None
                if retry_after:
                    try:
                        delay = min(max(delay, float(retry_after)), self.max_backoff)
                    except ValueError:
                        pass
                log.warning("%s: %s; retry %d/%d in %.1f s", self.name, last, attempt + 1, self.max_retries, delay)
                self._sleep(delay)
        if self.cache is not None:
            self.cache.store(key, self.model, answer.text, answer.usage)
        return answer

    def _chat(
        self, kind: str, prompt: str, images: list[np.ndarray], validate: Callable[[str], Any]
    ) -> tuple[Any, CallRecord]:
        """Ask, validate, re-ask on malformed answers; returns (parsed value, record)."""
        t0 = time.perf_counter()
        image_urls: dict[str, str] = {}
        content: list[dict[str, Any]] = [{"type": "text", "text": prompt}]
        for img in images:
            png = encode_png(img)
            digest = "sha256:" + hashlib.sha256(png).hexdigest()
            image_urls[digest] = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
            content.append({"type": "image_url", "image_url": {"url": digest}})
        messages: list[dict[str, Any]] = [
            {"role": "system", "content": load_prompt("system")},
            {"role": "user", "content": content},
        ]
        rec = CallRecord(kind=kind, backend=self.name, model=self.model, attempts=0)
        tokens_in = tokens_out = 0
        have_usage = False
        with self._lock:
            try:
                for ask in range(self.max_reasks + 1):
                    answer = self._request(messages, image_urls, rec)
                    if answer.cached:
                        rec.cached = True
                        rec.attempts += 1
                    rec.response.append(answer.text)
                    if "prompt_tokens" in answer.usage or "completion_tokens" in answer.usage:
                        have_usage = True
                        tokens_in += int(answer.usage.get("prompt_tokens") or 0)
                        tokens_out += int(answer.usage.get("completion_tokens") or 0)
                    try:
                        value = validate(answer.text)
                    except MalformedAnswer as exc:
                        rec.error = f"malformed answer: {exc}"
                        if ask >= self.max_reasks:
                            raise BackendError(
                                f"{self.name}: {kind} answer still malformed after {ask + 1} tries: {exc}; "
                                f"last answer: {answer.text[:200]!r}"
                            ) from None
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
                    return value, rec
            finally:
                rec.prompt = messages
                rec.latency_s = time.perf_counter() - t0
                if have_usage:
                    rec.tokens_in, rec.tokens_out = tokens_in, tokens_out
                    rec.cost_usd = cost_usd(self.model, tokens_in, tokens_out)
        raise BackendError(f"{self.name}: {kind}: no answer")  # not reached

    # -- the five prompts --------------------------------------------------------------------
    def choose_landmark(
        self, target: str, snapshot: Snapshot, map_image: np.ndarray | None, use_json: bool = True
    ) -> Choice:
        """Prompt 1 (see :class:`reasonnav.vlm.base.Backend`)."""
        if not snapshot.unvisited_indices():
            raise BackendError(f"{self.name}: choose_landmark: every landmark in the snapshot is visited")
        keypts = snapshot.prompt_json_text() if use_json else NO_JSON_TEXT
        prompt = render("choose_landmark", target=target, vlm_keypt_dict=keypts)
        images = [map_image] if map_image is not None else []
        index, rec = self._chat("choose_landmark", prompt, images, lambda t: parse_choice(t, snapshot))
        return Choice(index=index, reasoning=rec.response[-1], record=rec)

    def read_label(self, image: np.ndarray) -> LabelReading:
        """Prompt 2."""
        (value, conf), rec = self._chat("read_label", render("read_label"), [image], parse_label)
        return LabelReading(value=value, confidence=conf, record=rec)

    def read_sign(self, image: np.ndarray) -> SignReading:
        """Prompt 3."""
        rows, rec = self._chat("read_sign", render("read_sign"), [image], parse_sign)
        return SignReading(rows=rows, record=rec)

    def choose_interaction(self, goal: str | None, learned_info: str) -> InteractionChoice:
        """Prompt 4."""
        prompt = render("choose_interaction", goal=goal, learned_info=learned_info)
        kind, rec = self._chat("choose_interaction", prompt, [], parse_interaction)
        return InteractionChoice(kind=kind, record=rec)

    def write_note(self, goal: str, robot_facing: str, map_image: np.ndarray | None, conversation: str) -> Note:
        """Prompt 5."""
        prompt = render("write_note", goal=goal, robot_facing=robot_facing, conversation_history=conversation)
        images = [map_image] if map_image is not None else []
        text, rec = self._chat("write_note", prompt, images, parse_note)
        return Note(text=text, record=rec)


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
