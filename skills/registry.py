"""The skill registry: landmark category -> subtree factory (paper Sec. 3.2, one primitive per category).

A user adds a landmark category without touching the core::

    from reasonnav.skills.registry import register_skill

    register_skill("information_desk", detector_label="information desk", json_name="an information desk",
                   factory=create_information_desk_subtree,
                   prompt_hint="an information desk: staff there know every room")

The registration makes the category known to the memory bank (its JSON name, its detector label)
and to the root tree, which dispatches a decision on that category to ``factory(config)``'s subtree.
See ``docs/skills.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees

from reasonnav.perception import landmarks

SkillFactory = Callable[[Any], py_trees.behaviour.Behaviour]


class SkillRegistryError(ValueError):
    """A bad registration (empty category, factory not callable, ...)."""


@dataclass(frozen=True)
class SkillSpec:
    """One registered skill.

    Attributes:
        category: landmark category key (``"door"``).
        detector_label: the detector's text label (``"door"``), or None if never detected.
        json_name: the paper-JSON name (``"a door"``).
        factory: ``factory(config: TreeConfig) -> Behaviour``, a fresh subtree per call.
        prompt_hint: one line describing the landmark to a decider.
    """

    category: str
    detector_label: str | None
    json_name: str
    factory: SkillFactory
    prompt_hint: str = ""


_REGISTRY: dict[str, SkillSpec] = {}
_BUILTINS_LOADED = False


def register_skill(
    category: str,
    detector_label: str | None,
    json_name: str,
    factory: SkillFactory,
    prompt_hint: str = "",
    replace: bool = False,
) -> SkillSpec:
    """Register a landmark category and the subtree that handles it.

    Args:
        category: category key, e.g. ``"information_desk"`` (letters, digits, underscores).
        detector_label: the detector's label for it, or None.
        json_name: how the decision JSON names it, e.g. ``"an information desk"``.
        factory: builds the subtree from a TreeConfig.
        prompt_hint: a line for the decider's prompt.
        replace: allow replacing an existing registration.

    Returns:
        The stored spec.

    Raises:
        SkillRegistryError: empty / malformed category, non-callable factory, or a duplicate.
    """
    if not category or not category.replace("_", "").isalnum():
        raise SkillRegistryError(f"skill category must be letters, digits and underscores, got {category!r}")
    if not callable(factory):
        raise SkillRegistryError(f"factory for skill {category!r} must be callable, got {type(factory).__name__}")
    if not json_name.strip():
        raise SkillRegistryError(f"skill {category!r} needs a json_name (e.g. 'a {category}')")
    if category in _REGISTRY and not replace:
        raise SkillRegistryError(f"skill {category!r} is already registered (pass replace=True to override)")
    spec = SkillSpec(category, detector_label, json_name, factory, prompt_hint)
    _REGISTRY[category] = spec
    landmarks.register_category(category, json_name, detector_label)
    return spec


def unregister_skill(category: str) -> None:
    """Remove a registration (the memory bank keeps knowing the category name)."""
    _REGISTRY.pop(category, None)
    if category not in _builtin_categories():
        landmarks.DECISION_CATEGORIES.discard(category)


def _builtin_categories() -> set[str]:
    return {landmarks.FRONTIER, landmarks.DOOR, landmarks.SIGN, landmarks.PERSON, landmarks.ELEVATOR, "directory"}


def load_builtin_skills() -> None:
    """Register the built-in skills once.

    The paper's five (frontier, door, sign, person, elevator) and the staff directory (the paper's
    "queryable website").
    """
    global _BUILTINS_LOADED
    if _BUILTINS_LOADED:
        return
    _BUILTINS_LOADED = True
    from reasonnav.skills.directory import DIRECTORY, create_directory_subtree
    from reasonnav.skills.door import create_door_subtree
    from reasonnav.skills.elevator import create_elevator_subtree
    from reasonnav.skills.frontier import create_frontier_subtree
    from reasonnav.skills.person import create_person_subtree
    from reasonnav.skills.sign import create_sign_subtree

    builtins = [
        (landmarks.FRONTIER, None, "a frontier", create_frontier_subtree,
         "a frontier: the edge of the explored map; go there and look around to find more landmarks"),
        (landmarks.DOOR, "door", "a door", create_door_subtree,
         "a door: go and read its room label"),
        (landmarks.SIGN, "directions sign", "a directions sign", create_sign_subtree,
         "a directions sign: read which room ranges lie in which direction"),
        (landmarks.PERSON, "person", "a person", create_person_subtree,
         "a person: ask for directions or directory information"),
        (landmarks.ELEVATOR, "elevator", "an elevator", create_elevator_subtree,
         "an elevator: ride to the goal's floor"),
        (DIRECTORY, None, "a staff directory", create_directory_subtree,
         "a staff directory (the building's web page): look a staff name up to get the room number"),
    ]
    for category, label, json_name, factory, hint in builtins:
        if category not in _REGISTRY:
            register_skill(category, label, json_name, factory, hint)


def registered_skills() -> list[SkillSpec]:
    """All registered skills, built-ins first, in registration order."""
    load_builtin_skills()
    return list(_REGISTRY.values())


def get_skill(category: str) -> SkillSpec:
    """The spec for ``category``; SkillRegistryError naming the registered ones if unknown."""
    load_builtin_skills()
    if category not in _REGISTRY:
        raise SkillRegistryError(f"no skill registered for {category!r}; registered: {', '.join(_REGISTRY)}")
    return _REGISTRY[category]


def prompt_hints() -> dict[str, str]:
    """Category -> prompt hint, for deciders that describe the landmark types."""
    return {s.category: s.prompt_hint for s in registered_skills()}
