"""Which exceptions are the user's input problems (one clear line, exit 2) rather than bugs."""

from __future__ import annotations

#: Error types raised by subsystems for bad input or missing resources; their messages are written
#: for users (they name the file, element and field, or say what to install / set).
USER_ERROR_NAMES: frozenset[str] = frozenset(
    {
        "FloorPlanError",
        "BackendError",
        "SpeechUnavailable",
        "DetectorUnavailable",
        "RosTopicTimeout",
        "GoalError",
        "EpisodeConfigError",
        "SuiteError",
        "PromptError",
    }
)


def is_user_error(exc: BaseException) -> bool:
    """Whether ``exc`` reports bad input or a missing resource (not a bug in reasonnav)."""
    if isinstance(exc, FileNotFoundError | PermissionError | IsADirectoryError):
        return True
    return any(cls.__name__ in USER_ERROR_NAMES for cls in type(exc).__mro__)
