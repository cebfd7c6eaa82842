"""Load and fill the paper's prompt templates (``prompts/*.txt``).

The templates are :meth:`str.format` strings with named placeholders: prompt 1 ``{target}`` and
``{vlm_keypt_dict}``; prompt 4 ``{goal}``, ``{learned_info}``; prompt 5 ``{goal}``,
``{robot_facing}``, ``{conversation_history}``. The inline map icons of the paper (robot, door,
sign, person, frontier symbols) are the placeholders ``{robot_icon}``, ``{door_icon}`` ...; they
default to text descriptions of the symbols the map image draws (taken from
``reasonnav.perception.map_image.SYMBOL_DESCRIPTIONS`` when that module defines it).
"""

from __future__ import annotations

import functools
import string
from typing import Any

from reasonnav.prompts import PROMPT_DIR, PROMPT_NAMES


class PromptError(KeyError):
    """A prompt is unknown or a placeholder was not given."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly
        return str(self.args[0]) if self.args else "prompt error"


#: Text that replaces each inline icon of the paper's prompts, keyed by the placeholder name.
#: The fallback describes the map symbols generically: robot arrow, and letters D, S, P, F.
DEFAULT_ICONS: dict[str, str] = {
    "robot_icon": "(arrow)",
    "door_icon": "(D)",
    "sign_icon": "(S)",
    "person_icon": "(P)",
    "frontier_icon": "(F)",
}


def icon_descriptions() -> dict[str, str]:
    """Icon placeholder -> text, from the map image module when it declares its symbols.

    ``reasonnav.perception.map_image`` may define ``SYMBOL_DESCRIPTIONS`` mapping ``robot``,
    ``door``, ``sign``, ``person``, ``frontier`` to short descriptions (e.g. ``"red triangle"``).
    """
    icons = dict(DEFAULT_ICONS)
    try:
        from reasonnav.perception import map_image  # optional; written by the perception engineer
    except Exception:  # noqa: BLE001 - any import problem means: use the generic descriptions
        return icons
    symbols = getattr(map_image, "SYMBOL_DESCRIPTIONS", None)
    if isinstance(symbols, dict):
        for key in ("robot", "door", "sign", "person", "frontier"):
            if isinstance(symbols.get(key), str) and symbols[key]:
                icons[f"{key}_icon"] = f"({symbols[key]})"
    return icons


@functools.cache
def load_prompt(name: str) -> str:
    """The raw template text of a prompt.

    Args:
        name: one of :data:`reasonnav.prompts.PROMPT_NAMES` (``system``, ``choose_landmark``,
            ``read_label``, ``read_sign``, ``choose_interaction``, ``write_note``).

    Returns:
        The template (a :meth:`str.format` string), without its trailing newline.

    Raises:
        PromptError: unknown name or missing file.
    """
    if name not in PROMPT_NAMES:
        raise PromptError(f"unknown prompt {name!r}; known prompts: {', '.join(PROMPT_NAMES)}")
    path = PROMPT_DIR / f"{name}.txt"
    if not path.is_file():
        raise PromptError(f"prompt file missing: {path}")
    return path.read_text(encoding="utf-8").rstrip("\n")


def placeholders(name: str) -> set[str]:
    """The named placeholders a template uses (icons included)."""
    return {field for _, field, _, _ in string.Formatter().parse(load_prompt(name)) if field}


def render(name: str, **values: Any) -> str:
    """Fill a prompt template.

    Icon placeholders default to :func:`icon_descriptions`; every other placeholder must be given.

    Args:
        name: prompt name (see :func:`load_prompt`).
        **values: placeholder values (converted with ``str``).

    Returns:
        The prompt text as sent to the model.

    Raises:
        PromptError: a placeholder has no value, or an unknown keyword was given.
    """
    needed = placeholders(name)
    given = {**icon_descriptions(), **values}
    missing = sorted(needed - set(given))
    if missing:
        raise PromptError(f"prompt {name!r} needs a value for placeholder(s): {', '.join(missing)}")
    unknown = sorted(set(values) - needed)
    if unknown:
        raise PromptError(f"prompt {name!r} has no placeholder(s): {', '.join(unknown)}; it uses {sorted(needed)}")
    return load_prompt(name).format(**{k: given[k] for k in needed})
