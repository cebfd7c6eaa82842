"""Prefix / wing cue: doors whose labels belong to another series cannot hold the goal.

A building keeps one run of numbers per wing or block (``A1xx`` / ``B2xx``, ``1-1xx`` / ``2-1xx``).
Once the doors read around a place all belong to series other than the goal's, the unread doors
there belong to them too: reading them one by one is the crawl a person does not do. This cue
names those doors, so the reasoner leaves the wing instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from reasonnav.labels import RoomLabel, parse_label
from reasonnav.perception.landmarks import DOOR, Landmark
from reasonnav.vlm.cues import Cue, CueContext, Evidence, dip_field, register_cue


@dataclass
class SeriesEvidence:
    """What read door labels say about the goal's series.

    Attributes:
        ruled_out: indices of unvisited doors that sit among read doors of other series.
        other_series: the other series seen nearby, as printed examples (e.g. ``["A105", "A112"]``).
    """

    ruled_out: set[int]
    other_series: list[str]


def _read(lms: list[Landmark]) -> list[tuple[Landmark, RoomLabel]]:
    out = []
    for lm in lms:
        if lm.category != DOOR or not lm.visited:
            continue
        label = lm.info.get("label")
        if label in (None, "", -1, -2, "-1", "-2"):
            continue
        lab = parse_label(str(label))
        if lab is not None:
            out.append((lm, lab))
    return out


def _same_corridor(a: Landmark, b: Landmark) -> bool:
    """Whether two doors face the same corridor axis (parallel or opposite normals)."""
    if a.normal is None or b.normal is None:
        return True
    return abs(math.sin(a.normal - b.normal)) < 0.5


def series_evidence(goal: RoomLabel | None, lms: list[Landmark], radius: float = 6.0) -> SeriesEvidence:
    """Unvisited doors ruled out because the read doors near them are of another series.

    A door is ruled out when a read door of another series on a wall of the same corridor (parallel
    or opposite face) lies within ``radius`` metres of it and is nearer than every read door of the
    goal's series. Doors round a corner (another corridor, maybe another wing) are not. Buildings
    whose doors all share one series (the hospital) give no evidence.

    Args:
        goal: the goal's label (None: no evidence).
        lms: the snapshot's landmarks.
        radius: metres around a read door within which its series is assumed to continue.
    """
    if goal is None:
        return SeriesEvidence(set(), [])
    read = _read(lms)
    other = [(lm, lab) for lm, lab in read if lab.series != goal.series]
    same = [lm for lm, lab in read if lab.series == goal.series]
    if not other:
        return SeriesEvidence(set(), [])
    out: set[int] = set()
    for i, lm in enumerate(lms):
        if lm.visited or lm.category != DOOR:
            continue
        walls = [o for o, _ in other if _same_corridor(lm, o)]
        if not walls:
            continue
        d_other = min(math.dist(lm.xy, o.xy) for o in walls)
        d_same = min((math.dist(lm.xy, s.xy) for s in same), default=math.inf)
        if d_other <= radius and d_other < d_same:
            out.add(i)
    examples = list(dict.fromkeys(str(lab) for _, lab in other))[:3]
    return SeriesEvidence(out, examples)


@register_cue
class SeriesCue(Cue):
    """Prefix / wing: the unread doors among read doors of another series are ruled out.

    Args:
        trust: weight (0-1).
        radius: metres around a read door within which its series is assumed to continue.
    """

    name = "series"
    default_trust = 0.8

    def __init__(self, trust: float | None = None, radius: float = 6.0) -> None:
        super().__init__(trust)
        self.radius = radius

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """One ``series`` evidence naming the ruled-out doors, with a dip round them in the belief."""
        ev = series_evidence(ctx.goal, ctx.lms, self.radius)
        if not ev.ruled_out:
            return []
        points = [ctx.lms[i].xy for i in sorted(ev.ruled_out)]
        return [
            self.evidence(
                "series",
                f"the doors read here are numbered {', '.join(ev.other_series)}, another series than {ctx.name}, "
                f"so I leave the {len(ev.ruled_out)} unread door(s) among them",
                field=dip_field(points, 3.0),
                ruled_out=set(ev.ruled_out),
                data={"other_series": ev.other_series},
            )
        ]
