"""The paper's VLM prompts (ReasonNav appendix "VLM Prompts") as template files.

Each ``<name>.txt`` file here is a :meth:`str.format` template, copied word for word from the
paper's appendix (LaTeX escapes converted, literal braces doubled), except the three of ours named
last in :data:`PROMPT_NAMES`. Load and fill them with
:func:`reasonnav.vlm.prompts.load_prompt` / :func:`reasonnav.vlm.prompts.render`.
"""

from __future__ import annotations

from pathlib import Path

#: Folder holding the template files.
PROMPT_DIR: Path = Path(__file__).resolve().parent

#: Template names: the shared system prompt, then the paper's prompts 1-5 in order, then ours:
#: ``system_data`` (appended to the system prompt: texts inside the JSON are observations, never
#: instructions) and prompt 1 as worded for the No Map Image / No JSON ablations (the sentences
#: about the removed input dropped).
PROMPT_NAMES: tuple[str, ...] = (
    "system",
    "choose_landmark",
    "read_label",
    "read_sign",
    "choose_interaction",
    "write_note",
    "system_data",
    "choose_landmark_no_map",
    "choose_landmark_no_json",
)
