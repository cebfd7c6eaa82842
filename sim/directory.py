"""A staff directory for goals given as names ("Dr. Lee" -> room "103"), like a building's web page.

It also says which department a room belongs to (its zone: "Radiology"), which links a department
sign ("Radiology ->") to the goal.

Lookups take modelled time (``latency`` robot seconds), which the episode counts in its duration.
"""

from __future__ import annotations

import re

from reasonnav.sim.floorplan import FloorPlan

_TITLES = ("dr.", "dr", "doctor", "prof.", "prof", "professor", "nurse", "mr.", "mr", "mrs.", "mrs", "ms.", "ms")


def normalise_name(name: str) -> str:
    """Lower-case, titles and punctuation dropped, single spaces: ``"Dr. Lee"`` -> ``"lee"``."""
    words = re.sub(r"[^\w\s.'-]", " ", str(name)).lower().split()
    words = [w for w in words if w not in _TITLES]
    return " ".join(w.strip(".'") for w in words)


class StaffDirectory:
    """Name -> room number, from the floor plan's ``staff`` table and room ``occupant`` fields.

    Args:
        plan: the floor plan.
        latency: robot seconds one lookup takes (a web / directory query).
    """

    def __init__(self, plan: FloorPlan, latency: float = 2.0) -> None:
        if latency < 0:
            raise ValueError(f"directory latency must be >= 0 s, got {latency}")
        self.latency = latency
        self._entries: dict[str, tuple[str, str]] = {}
        self._departments: dict[str, str] = {}
        for floor in plan.floors:
            for room in floor.rooms:
                if room.zone:
                    self._departments[room.number] = room.zone
                if room.occupant:
                    self._add(room.occupant, room.number)
        for name, number in plan.staff.items():
            self._add(name, number)

    def _add(self, name: str, number: str) -> None:
        key = normalise_name(name)
        if key:
            self._entries[key] = (name, number)
            last = key.split()[-1]
            self._entries.setdefault(last, (name, number))

    @property
    def names(self) -> list[str]:
        """Full names listed, sorted."""
        return sorted({full for full, _ in self._entries.values()})

    def department(self, room: str) -> str | None:
        """The department (the room's zone, capitalised) a room belongs to, or None."""
        zone = self._departments.get(str(room))
        return zone[:1].upper() + zone[1:] if zone else None

    def lookup(self, name: str) -> str | None:
        """The room number of ``name`` (case-insensitive; ``"Dr. Lee"``, ``"lee"``), or None."""
        key = normalise_name(name)
        if not key:
            return None
        hit = self._entries.get(key) or self._entries.get(key.split()[-1])
        return hit[1] if hit else None
