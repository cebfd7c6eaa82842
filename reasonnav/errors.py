"""Which exceptions are the user's input problems (one clear line, exit 2) rather than bugs.

Exit codes of every ``reasonnav`` command: 0 success, 1 an episode that ran and failed, 2 a user
mistake (bad input, a missing resource, a busy output folder). Each user mistake has its own error
type below (or one of the subsystem types named in :data:`USER_ERROR_NAMES`); its message is one
line written for users: it names the input, says what is wrong and what is accepted.

:func:`user_message` is what the command line prints for them: credentials redacted
(:func:`redact`) and capped at :data:`MAX_MESSAGE_CHARS` characters (:func:`shorten`).
"""

from __future__ import annotations

import re
import reprlib
from typing import Any

#: Longest message printed for a user error (a huge offending value is cut, not printed whole).
MAX_MESSAGE_CHARS = 2000
#: Longest rendering of one offending value inside a message.
MAX_VALUE_CHARS = 200


class UserError(Exception):
    """Base of reasonnav's own user-mistake errors: printed as one line, exit code 2."""


class InputLimitError(UserError, ValueError):
    """An input file beyond a documented limit (size, nesting depth, YAML aliases, duplicate keys)."""


class StartPoseError(UserError, ValueError):
    """A start pose that is not a finite point in the plan's free space (inside a wall, outside, NaN)."""


class OutputPathError(UserError, ValueError):
    """An output folder that cannot be one (``--out`` names an existing file)."""


class UrlError(UserError, ValueError):
    """A server URL with an unsupported scheme, or plain http to a remote host without opting in."""


class DomainIdError(UserError, ValueError):
    """A ROS domain id outside 0..232."""


class TaskIdError(UserError, ValueError):
    """A suite task id that is not a plain name, or a ``--tasks`` id the suite does not have."""


class OutputLockedError(UserError, RuntimeError):
    """Another benchmark run holds the lock on the same ``--out`` folder."""


class ClusterConnectError(UserError, RuntimeError):
    """The Ray cluster at ``--address`` did not answer within the connection timeout."""


class UnreachableGoalError(UserError, ValueError):
    """A goal the simulated building cannot satisfy (room absent, name not in the directory, no elevator)."""


class ArgumentError(UserError, ValueError):
    """A command-line argument out of range or inconsistent with another."""


#: Error types raised by subsystems for bad input or missing resources; their messages are written
#: for users (they name the file, element and field, or say what to install / set).
USER_ERROR_NAMES: frozenset[str] = frozenset(
    {
        "FloorPlanError",
        "BackendError",
        "SpeechUnavailable",
        "DetectorUnavailable",
        "RosTopicTimeout",
        "RosUnavailable",
        "GoalError",
        "EpisodeConfigError",
        "SuiteError",
        "PromptError",
        "SimRobotError",
        "UserError",
    }
)


def is_user_error(exc: BaseException) -> bool:
    """Whether ``exc`` reports bad input or a missing resource (not a bug in reasonnav)."""
    if isinstance(exc, UserError):
        return True
    if isinstance(exc, FileNotFoundError | PermissionError | IsADirectoryError | NotADirectoryError
                  | FileExistsError):
        return True
    return any(cls.__name__ in USER_ERROR_NAMES for cls in type(exc).__mro__)


_REPR = reprlib.Repr()
_REPR.maxstring = MAX_VALUE_CHARS
_REPR.maxother = MAX_VALUE_CHARS
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxlevel = 3


def brief(value: Any) -> str:
    """``repr(value)`` bounded in size and depth: safe on a huge or deeply nested value."""
    try:
        text = _REPR.repr(value)
    except RecursionError:  # pragma: no cover - reprlib stops at maxlevel
        text = f"<{type(value).__name__}>"
    return shorten(text, MAX_VALUE_CHARS)


def shorten(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` cut to ``limit`` characters, saying how much was left out."""
    if len(text) <= limit:
        return text
    return f"{text[: max(0, limit - 40)]}... [{len(text) - limit + 40} more characters]"


# Bounded repetitions: linear time on a megabyte of text (an unbounded scheme is quadratic).
_URL_USERINFO = re.compile(r"(?P<scheme>\b[A-Za-z][A-Za-z0-9+.\-]{0,15}://)(?P<info>[^/\s@]{1,256})@")
_BEARER = re.compile(r"(?i)(bearer\s+)[^\s'\"]+")
_KEYLIKE = re.compile(r"\b(sk-[A-Za-z0-9_\-]{6})[A-Za-z0-9_\-]+")
_QUERY_SECRET = re.compile(r"(?i)([?&](?:api[_-]?key|key|token|access_token|password)=)[^&\s'\"]+")


def redact(text: str, secrets: tuple[str, ...] = ()) -> str:
    """``text`` with credentials removed: URL user:password, bearer tokens, API keys, ``secrets``.

    Args:
        text: a message about to be printed or logged.
        secrets: exact strings to hide as well (e.g. the API key in use).
    """
    for s in secrets:
        if s and len(s) >= 4:
            text = text.replace(s, "***")
    text = _URL_USERINFO.sub(lambda m: f"{m.group('scheme')}***@", text)
    text = _BEARER.sub(r"\1***", text)
    text = _KEYLIKE.sub(r"\1***", text)
    return _QUERY_SECRET.sub(r"\1***", text)


def user_message(exc: BaseException) -> str:
    """What the command line prints for a user error: redacted, capped, without a traceback."""
    import os

    secrets = tuple(v for k in ("OPENAI_API_KEY", "REASONNAV_API_KEY") if (v := os.environ.get(k, "")))
    text = str(exc)
    if isinstance(exc, OSError) and not text.strip():
        text = type(exc).__name__
    elif isinstance(exc, FileNotFoundError | PermissionError | IsADirectoryError | NotADirectoryError
                    | FileExistsError) and exc.filename is not None:
        text = f"{exc.strerror or type(exc).__name__}: {exc.filename}"
    return shorten(redact(text, secrets))
