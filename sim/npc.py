"""Simulated people: where they stand, when they leave, what they know and how they give directions.

The paper's three knowledge bases (appendix "NPC Information"):

* **Doctors** know the exact locations of all doctors (the staff directory: detailed directions and
  room numbers) and the approximate direction of each functional zone.
* **Nurses** know all doctors, all zones, and give detailed directions to specific rooms.
* **Patients** know the approximate directions to the public service and waiting areas.
* Everyone also knows the rooms in their own ``knows`` list (detailed directions).

Otherwise they answer with some version of "Sorry, I don't know the answer to that question."

Directions are generated, not hard-coded: the person takes the shortest route on the true free-space
raster from the robot to the target door, simplifies it into legs and describes it relative to the
robot's facing ("Go straight ahead about 20 metres, then turn left; it's the third door on your
right."). With ``Npc.wrong_info_rate`` an answer is sometimes mirrored (left/right) or flipped
(ahead/behind); every exchange is appended to :attr:`People.log` with whether it was true, so an
evaluation can tell "incorrect human info" from a reasoning failure.

The robot's three questions (appendix "Human Interaction Details") are understood:
"Hi, I am a delivery robot! How can I help you?", "... Do you know where {goal} is?" and
"... Do you know which room # {goal} is in?". Goals may be "Room 3027", "3027", a staff name or a zone.
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from reasonnav.sim.floorplan import FloorPlan, Npc, Room
from reasonnav.sim.layout import elevator_door_outside, free_space, room_door_outside
from reasonnav.types import Pose2D, wrap_angle

ROUTE_RESOLUTION = 0.1
"""Metres per cell of the raster people plan their directions on."""
ROUTE_CLEARANCE = 0.2
"""Metres people keep from walls (walls are dilated by this much before routing)."""
HEARING_RANGE = 5.0
"""Metres: a person does not respond to a robot farther away than this."""
WALK_AWAY_DISTANCE = 3.0
"""Metres a person walks before disappearing once ``walks_away_after`` has passed."""
WALK_SPEED = 1.0
"""Metres per second a person walks when leaving."""
PATIENT_ZONES = ("waiting", "public service")
"""Zones patients know the approximate direction of (paper: public service and waiting areas)."""
MIN_LEG = 2.0
"""Metres: route legs shorter than this are folded into their neighbours when describing."""
WALL_PENALTY = 1.5
"""Extra relative cost of walking right beside a wall (people keep to the middle of corridors)."""
CENTRE_PREFERENCE = 1.2
"""Metres from a wall beyond which walking costs no extra."""
STRAIGHT_TOLERANCE = math.radians(30.0)
"""Radians: a change of heading below this is "keep going", not a turn."""
NEAR = 3.0
"""Metres: a target closer than this along the route is "right here"."""

DONT_KNOW = (
    "Sorry, I don't know the answer to that question.",
    "Sorry, I don't know.",
    "I'm afraid I don't know, sorry.",
    "Hmm, I'm not sure. Sorry, I don't know that one.",
)
NOT_UNDERSTOOD = (
    "Sorry, I don't understand the question.",
    "Sorry, what do you mean?",
)
NO_THANKS = ("No thanks.", "No thanks, I'm fine.", "I'm all right, thank you.")
IN_A_HURRY = ("Sorry, I have to run.", "Sorry, I'm late, I have to go.", "Oh, sorry, I have to go now.")
PEOPLE_STYLES: tuple[str, ...] = ("exact", "paper")
"""How people answer: ``exact`` routes with distances, or the ``paper``'s relative, partial, spoken form."""
_SPOKEN_FLOORS = ("ground", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth")


@dataclass
class PaperPeopleConfig:
    """The ``paper`` style's people (``People(style="paper")``; paper Sec. 4 and appendix).

    The paper's simulated people give hard-coded relative directions ("The room is on your
    left"); its real people say things like "it's the second door down the hallway behind you",
    some do not know, and passers-by move through the scene. Each person's role in this model is
    drawn once per seed (reproducible).

    Attributes:
        wrong_rate: least share of answers that point the wrong way (a person's own
            ``wrong_info_rate`` wins when larger).
        wander_share: share of people who walk about (back and forth along the freest direction).
        wander_distance: metres either side of their place a wanderer walks.
        wander_period: seconds of one back-and-forth.
        listen_pause: seconds a wanderer stands still after being spoken to.
        leave_share: share of people who walk away mid-conversation: they answer the first
            question, then leave (follow-up questions go unanswered).
        passer_share: share of patients who are passers-by: they know nothing and walk about.
    """

    wrong_rate: float = 0.1
    wander_share: float = 0.3
    wander_distance: float = 1.5
    wander_period: float = 40.0
    listen_pause: float = 30.0
    leave_share: float = 0.2
    passer_share: float = 0.5

    def __post_init__(self) -> None:
        for name in ("wrong_rate", "wander_share", "leave_share", "passer_share"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise NpcError(f"PaperPeopleConfig.{name} must be within [0, 1], got {v}")
        if self.wander_distance < 0 or self.wander_period <= 0 or self.listen_pause < 0:
            raise NpcError("PaperPeopleConfig needs wander_distance >= 0, wander_period > 0, listen_pause >= 0")


class NpcError(ValueError):
    """Bad input to the people model (unknown person, bad question type)."""


@dataclass
class NpcState:
    """Where a person is now.

    Attributes:
        id: NPC id from the floor plan.
        name: how they are called.
        role: doctor, nurse or patient.
        pos: (x, y) map frame, metres.
        yaw: facing, radians CCW from East.
        level: floor level.
        present: False once they have left.
    """

    id: str
    name: str
    role: str
    pos: tuple[float, float]
    yaw: float
    level: int
    present: bool = True


@dataclass
class Route:
    """A route a person has in mind, simplified into legs.

    Attributes:
        points: vertices of the simplified polyline, map frame metres, from the start to the end.
        length: length of the raster path, metres.
        target: the (x, y) the route leads to (the door's corridor-side point).
        target_normal: yaw (radians) of the target door's outward normal, or None.
    """

    points: list[tuple[float, float]]
    length: float
    target: tuple[float, float]
    target_normal: float | None = None

    @property
    def legs(self) -> list[tuple[float, float]]:
        """(length m, heading rad) of each leg."""
        out = []
        for (x0, y0), (x1, y1) in zip(self.points[:-1], self.points[1:], strict=True):
            out.append((math.hypot(x1 - x0, y1 - y0), math.atan2(y1 - y0, x1 - x0)))
        return out


# ---------------------------------------------------------------------------------------------- routing


def _douglas_peucker(pts: np.ndarray, eps: float) -> np.ndarray:
    """Simplify a polyline (N x 2, metres) keeping vertices farther than ``eps`` from the chord."""
    if len(pts) < 3:
        return pts
    keep = np.zeros(len(pts), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        n = float(np.hypot(*ab))
        seg = pts[i + 1 : j] - a
        if n < 1e-9:
            d = np.hypot(seg[:, 0], seg[:, 1])
        else:
            d = np.abs(ab[0] * seg[:, 1] - ab[1] * seg[:, 0]) / n
        k = int(np.argmax(d))
        if d[k] > eps:
            m = i + 1 + k
            keep[m] = True
            stack.append((i, m))
            stack.append((m, j))
    return pts[keep]


class RouteFinder:
    """Shortest routes on one floor's true free space (dilated walls), 8-connected Dijkstra.

    Args:
        plan: the floor plan.
        level: floor level.
        resolution: metres per cell.
        clearance: metres kept from walls; falls back to the raw free space when a goal is only
            reachable through a gap narrower than twice this.
    """

    def __init__(
        self,
        plan: FloorPlan,
        level: int,
        resolution: float = ROUTE_RESOLUTION,
        clearance: float = ROUTE_CLEARANCE,
    ) -> None:
        self.plan = plan
        self.level = level
        self.resolution = float(resolution)
        raw, self.origin = free_space(plan, level, resolution=self.resolution)
        r = int(round(clearance / self.resolution))
        if r > 0:
            yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
            disk = (xx * xx + yy * yy) <= r * r
            eroded = ndimage.binary_erosion(raw, structure=disk, border_value=0)
        else:
            eroded = raw
        self._masks = [eroded, raw]
        # People walk down the middle of corridors: moves closer than CENTRE_PREFERENCE m to a wall
        # cost up to (1 + WALL_PENALTY) times their length, which keeps turns at junction centres.
        dist = ndimage.distance_transform_edt(raw) * self.resolution
        self._penalty = 1.0 + WALL_PENALTY * np.clip(1.0 - dist / CENTRE_PREFERENCE, 0.0, 1.0)
        self._graphs: list[tuple[object, np.ndarray, np.ndarray] | None] = [None, None]
        self._searches: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    def _graph(self, k: int) -> tuple[object, np.ndarray, np.ndarray]:
        g = self._graphs[k]
        if g is not None:
            return g
        mask = self._masks[k]
        h, w = mask.shape
        index = -np.ones(mask.shape, dtype=np.int64)
        rows, cols = np.nonzero(mask)
        index[rows, cols] = np.arange(len(rows))
        src, dst, wt = [], [], []
        res = self.resolution
        for dr, dc, cost in ((0, 1, res), (1, 0, res), (1, 1, res * math.sqrt(2)), (1, -1, res * math.sqrt(2))):
            a = mask[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)]
            r0, c0 = max(0, -dr), max(0, -dc)
            b_sl = (slice(r0 + dr, r0 + dr + a.shape[0]), slice(c0 + dc, c0 + dc + a.shape[1]))
            a_sl = (slice(r0, r0 + a.shape[0]), slice(c0, c0 + a.shape[1]))
            both = mask[a_sl] & mask[b_sl]
            if dr and dc:
                # No corner cutting: both orthogonal neighbours must be free too.
                both &= mask[r0 + dr : r0 + dr + a.shape[0], c0 : c0 + a.shape[1]]
                both &= mask[r0 : r0 + a.shape[0], c0 + dc : c0 + dc + a.shape[1]]
            ia = index[a_sl][both]
            ib = index[b_sl][both]
            src.append(ia)
            dst.append(ib)
            wt.append(cost * 0.5 * (self._penalty[a_sl][both] + self._penalty[b_sl][both]))
        n = len(rows)
        graph = coo_matrix((np.concatenate(wt), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()
        g = (graph, index, np.stack([rows, cols], axis=1))
        self._graphs[k] = g
        return g

    def centre_in_front(self, x: float, y: float, yaw: float, max_dist: float = 1.5) -> tuple[float, float]:
        """The point half way across the free space in front of a door (at most ``max_dist`` m out).

        Args:
            x: door's corridor-side point, metres.
            y: door's corridor-side point, metres.
            yaw: the door's outward normal, radians.
            max_dist: metres.

        Returns:
            (x, y) metres: where the corridor's centre line passes the door.
        """
        raw = self._masks[1]
        depth = 0.0
        step = self.resolution
        while depth < 2 * max_dist:
            r, c = self._cell(x + (depth + step) * math.cos(yaw), y + (depth + step) * math.sin(yaw))
            if not (0 <= r < raw.shape[0] and 0 <= c < raw.shape[1] and raw[r, c]):
                break
            depth += step
        d = min(max(depth / 2.0, 0.3), max_dist)
        return (x + d * math.cos(yaw), y + d * math.sin(yaw))

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        return (
            int(math.floor((y - self.origin[1]) / self.resolution)),
            int(math.floor((x - self.origin[0]) / self.resolution)),
        )

    def _snap(self, k: int, x: float, y: float, max_dist: float = 1.5) -> int | None:
        """Node index of the free cell nearest to (x, y) within ``max_dist`` metres, or None."""
        _, index, _ = self._graph(k)
        mask = self._masks[k]
        r, c = self._cell(x, y)
        h, w = mask.shape
        if 0 <= r < h and 0 <= c < w and mask[r, c]:
            return int(index[r, c])
        rad = int(math.ceil(max_dist / self.resolution))
        r0, r1 = max(0, r - rad), min(h, r + rad + 1)
        c0, c1 = max(0, c - rad), min(w, c + rad + 1)
        if r0 >= r1 or c0 >= c1:
            return None
        win = mask[r0:r1, c0:c1]
        if not win.any():
            return None
        rr, cc = np.nonzero(win)
        d = (rr + r0 - r) ** 2 + (cc + c0 - c) ** 2
        i = int(np.argmin(d))
        return int(index[rr[i] + r0, cc[i] + c0])

    def _search(self, k: int, graph: object, s: int) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from node ``s``, remembered for the last few start cells (people answer many questions)."""
        key = (k, s)
        hit = self._searches.pop(key, None)
        if hit is None:
            hit = dijkstra(graph, directed=False, indices=s, return_predecessors=True)
        self._searches[key] = hit
        while len(self._searches) > 8:
            self._searches.pop(next(iter(self._searches)))
        return hit

    def route(
        self, start: tuple[float, float], goals: list[tuple[float, float]]
    ) -> tuple[int, list[tuple[float, float]], float] | None:
        """Shortest route from ``start`` to the nearest reachable of ``goals``.

        Args:
            start: (x, y) metres.
            goals: candidate (x, y) end points, metres.

        Returns:
            (index of the goal reached, raster path as (x, y) cell centres, path length in metres),
            or None when no goal is reachable. The route prefers corridor centres (see
            :data:`WALL_PENALTY`), so it is a person's route, slightly longer than the geometric
            shortest path.
        """
        for k in (0, 1):
            graph, _, cells = self._graph(k)
            s = self._snap(k, *start)
            if s is None:
                continue
            targets = [self._snap(k, *g) for g in goals]
            if all(t is None for t in targets):
                continue
            dist, pred = self._search(k, graph, s)
            best, best_d = None, math.inf
            for i, t in enumerate(targets):
                if t is not None and dist[t] < best_d:
                    best, best_d = i, float(dist[t])
            if best is None:
                continue
            node = targets[best]
            chain = [node]
            while node != s:
                node = int(pred[node])
                if node < 0:  # pragma: no cover - dist was finite, so the chain reaches s
                    break
                chain.append(node)
            chain.reverse()
            rc = cells[chain]
            xs = self.origin[0] + (rc[:, 1] + 0.5) * self.resolution
            ys = self.origin[1] + (rc[:, 0] + 0.5) * self.resolution
            length = float(np.hypot(np.diff(xs), np.diff(ys)).sum())
            return best, list(zip(xs.tolist(), ys.tolist(), strict=True)), length
        return None


# ---------------------------------------------------------------------------------------------- words

_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth")
_DIGIT_WORDS = {
    "zero": "0", "oh": "0", "one": "1", "two": "2", "three": "3", "four": "4",
    "five": "5", "six": "6", "seven": "7", "eight": "8", "nine": "9",
}  # fmt: skip


def _norm(text: str) -> str:
    """Lower-case, punctuation-free, single-spaced text with titles spelled one way."""
    t = text.lower().replace("_", " ").replace("-", " ")
    t = re.sub(r"[^a-z0-9# ]+", " ", t)
    t = re.sub(r"\bdoctor\b", "dr", t)
    t = re.sub(r"\bprofessor\b", "prof", t)
    words = t.split()
    # Spoken digits from a speech recogniser ("room three zero two seven") become "3027".
    out: list[str] = []
    for wd in words:
        if wd in _DIGIT_WORDS and out and out[-1].isdigit() and len(out[-1]) < 6:
            out[-1] += _DIGIT_WORDS[wd]
        elif wd in _DIGIT_WORDS and (out and out[-1] in ("room", "number", "#")):
            out.append(_DIGIT_WORDS[wd])
        else:
            out.append(wd)
    return " ".join(out)


def _metres(d: float) -> str:
    if d < 2.5:
        return "a couple of metres"
    if d < 10.0:
        return f"about {int(round(d))} metres"
    return f"about {int(round(d / 5.0) * 5)} metres"


def _zone_phrase(zone: str) -> str:
    z = zone.strip()
    if z.lower() in ("stairs", "reception", "elevators", "lobby"):
        return f"the {z}"
    return f"the {z} area"


def _rel_dir(angle: float) -> str:
    """A relative bearing (radians, CCW positive) as ahead / left / right / behind."""
    a = wrap_angle(angle)
    if abs(a) <= math.radians(45.0):
        return "ahead"
    if abs(a) >= math.radians(135.0):
        return "behind"
    return "left" if a > 0 else "right"


_HERE = {
    "ahead": "right in front of you",
    "left": "on your left",
    "right": "on your right",
    "behind": "just behind you",
}
_FLIP_LR = {"left": "right", "right": "left", "ahead": "ahead", "behind": "behind"}
_FLIP_AB = {"ahead": "behind", "behind": "ahead", "left": "left", "right": "right"}


@dataclass
class _Plan:
    """A description before it becomes words: steps relative to the walker, and the final side."""

    first: str  # ahead | left | right | behind (relative to the robot's facing)
    first_len: float
    turns: list[tuple[str, float]]  # (left | right | back, leg length m) after the first leg
    final_side: str  # left | right | ahead, relative to the last leg
    here_side: str  # ahead | left | right | behind: the target's bearing from the robot
    ordinal: int | None = None
    total: float = 0.0
    last_len: float = 0.0

    def mirrored(self) -> _Plan:
        return replace(
            self,
            first=_FLIP_LR[self.first],
            turns=[(_FLIP_LR.get(s, s), d) for s, d in self.turns],
            final_side=_FLIP_LR[self.final_side],
            here_side=_FLIP_LR[self.here_side],
        )

    def flipped(self) -> _Plan:
        return replace(self, first=_FLIP_AB[self.first], here_side=_FLIP_AB[self.here_side])


# ---------------------------------------------------------------------------------------------- people


@dataclass
class _Person:
    spec: Npc
    level: int
    state: NpcState
    rng: random.Random
    wrong_rng: random.Random
    leave_from: tuple[float, float] | None = None
    leave_to: tuple[float, float] | None = None
    gave_task: bool = False
    history: list[str] = field(default_factory=list)
    # The paper style's draws: walks about, leaves after its first answer, knows nothing.
    wanders: bool = False
    leaves_mid_conversation: bool = False
    passer_by: bool = False
    home: tuple[float, float] | None = None
    wander_to: tuple[float, float] | None = None
    still_until: float = -1.0
    wander_phase: float = 0.0
    leave_at: float | None = None


@dataclass
class _Target:
    kind: str  # room | staff | zone
    name: str  # room number, staff name or zone name
    rooms: list[Room]
    level: int | None  # floor of the room(s); None when they span floors
    staff: str | None = None


class People:
    """Every NPC of a floor plan: positions over time and their answers to the robot's questions.

    Args:
        plan: the floor plan.
        seed: seeds the wording and the wrong-information draws (per person, reproducible).
        task_goal: what a person answers to "How can I help you?" (a room number like "3027" or a
            staff name like "Dr. Lee"); None means nobody has a task ("No thanks.").
        hearing_range: metres beyond which a person does not respond.
        style: ``exact`` (routes with distances, the easy world) or ``paper`` (relative, partial,
            spoken answers; wanderers, people who leave mid-conversation, passers-by who know
            nothing; see :class:`PaperPeopleConfig`).
        paper: the ``paper`` style's settings (defaults when None).

    Attributes:
        log: one dict per question asked, in order: ``t``, ``npc``, ``name``, ``role``, ``level``,
            ``question``, ``kind`` (task | where | which_room | other), ``goal`` (as asked),
            ``target`` (what it was resolved to), ``answer``, ``knew`` (whether the person had the
            information), ``true`` (False when the answer was deliberately wrong),
            ``corruption`` (None, "mirror_left_right" or "flip_ahead_behind"), ``responded``,
            ``robot_pose`` and ``route_length`` (metres, when directions were given).
    """

    def __init__(
        self,
        plan: FloorPlan,
        seed: int = 0,
        task_goal: str | None = None,
        hearing_range: float = HEARING_RANGE,
        style: str = "exact",
        paper: PaperPeopleConfig | None = None,
    ) -> None:
        if style not in PEOPLE_STYLES:
            raise NpcError(f"unknown people style {style!r}; choose one of {', '.join(PEOPLE_STYLES)}")
        self.style = style
        self.paper = paper or PaperPeopleConfig()
        self.plan = plan
        self.seed = int(seed)
        self.task_goal = task_goal
        self.hearing_range = float(hearing_range)
        self.log: list[dict] = []
        self._people: dict[str, _Person] = {}
        self._routers: dict[int, RouteFinder] = {}
        self._now = 0.0
        for f in plan.floors:
            for n in f.npcs:
                if n.id in self._people:
                    raise NpcError(f"duplicate NPC id {n.id!r} in floor plan {plan.name!r}")
                if not 0.0 <= n.wrong_info_rate <= 1.0:
                    raise NpcError(f"NPC {n.id!r}: wrong_info_rate must be in [0, 1], got {n.wrong_info_rate}")
                st = NpcState(n.id, n.name, n.role, (float(n.pos[0]), float(n.pos[1])), math.radians(n.yaw), f.level)
                self._people[n.id] = _Person(
                    spec=n,
                    level=f.level,
                    state=st,
                    rng=random.Random(f"{self.seed}:{n.id}:words"),
                    wrong_rng=random.Random(f"{self.seed}:{n.id}:wrong"),
                )
                if style == "paper":
                    self._draw_paper_role(self._people[n.id])
        self._staff = self._staff_directory()

    def _draw_paper_role(self, p: _Person) -> None:
        """The paper style's per-person draws (own stream: the wording draws stay as they were)."""
        cfg = self.paper
        r = random.Random(f"{self.seed}:{p.spec.id}:paper")
        p.passer_by = p.spec.role == "patient" and r.random() < cfg.passer_share
        p.wanders = p.passer_by or r.random() < cfg.wander_share
        p.leaves_mid_conversation = r.random() < cfg.leave_share
        p.wander_phase = r.uniform(0.0, 2.0 * math.pi)
        p.home = p.state.pos

    # ------------------------------------------------------------------ positions

    @property
    def ids(self) -> list[str]:
        """Every NPC id."""
        return list(self._people)

    def state(self, npc_id: str) -> NpcState:
        """The current state of one person."""
        return self._get(npc_id).state

    def at_floor(self, level: int, present_only: bool = False) -> list[NpcState]:
        """People on one floor, including those who have left (``present=False``) unless ``present_only``."""
        return [p.state for p in self._people.values() if p.level == level and (p.state.present or not present_only)]

    def update(self, now: float) -> None:
        """Advance to time ``now`` (seconds): people past ``walks_away_after`` walk a few metres, then leave."""
        if not math.isfinite(now):
            raise NpcError(f"time must be finite, got {now}")
        self._now = max(self._now, float(now))
        for p in self._people.values():
            t_leave = self._leave_time(p)
            if p.wanders and p.state.present and (t_leave is None or now < t_leave):
                self._wander(p, now)
            if t_leave is None or now < t_leave or not p.state.present:
                continue
            if p.leave_to is None:
                p.leave_from = p.state.pos
                p.leave_to = self._walk_target(p)
            (x0, y0), (x1, y1) = p.leave_from, p.leave_to
            d = math.hypot(x1 - x0, y1 - y0)
            s = min(1.0, (now - t_leave) * WALK_SPEED / d) if d > 1e-6 else 1.0
            p.state.pos = (x0 + s * (x1 - x0), y0 + s * (y1 - y0))
            if d > 1e-6:
                p.state.yaw = math.atan2(y1 - y0, x1 - x0)
            if s >= 1.0:
                p.state.present = False

    @staticmethod
    def _leave_time(p: _Person) -> float | None:
        """When a person starts walking away: the plan's ``walks_away_after`` or mid-conversation."""
        if p.spec.walks_away_after is not None and p.leave_at is not None:
            return min(float(p.spec.walks_away_after), p.leave_at)
        return p.spec.walks_away_after if p.leave_at is None else p.leave_at

    def _wander(self, p: _Person, now: float) -> None:
        """Walk back and forth about the person's place (standing still for a while when spoken to)."""
        if now < p.still_until or p.home is None:
            return
        cfg = self.paper
        if p.wander_to is None:
            far = self._walk_target(p)
            hx, hy = p.home
            d = math.hypot(far[0] - hx, far[1] - hy)
            s = min(1.0, cfg.wander_distance / d) if d > 1e-6 else 0.0
            p.wander_to = (hx + s * (far[0] - hx), hy + s * (far[1] - hy))
        (hx, hy), (tx, ty) = p.home, p.wander_to
        # 0..1..0 along home -> wander_to; sin keeps the speed below 2 pi A / T (0.24 m/s by default).
        f = 0.5 - 0.5 * math.cos(2.0 * math.pi * now / cfg.wander_period + p.wander_phase)
        x, y = hx + f * (tx - hx), hy + f * (ty - hy)
        if math.hypot(x - p.state.pos[0], y - p.state.pos[1]) > 1e-4:
            p.state.yaw = math.atan2(y - p.state.pos[1], x - p.state.pos[0])
        p.state.pos = (x, y)

    def _corridors_at(self, level: int, x: float, y: float) -> list[tuple[float, float, float, float]]:
        """The floor's corridor rectangles when (x, y) lies in one of them, else []."""
        rects = [tuple(c.rect) for f in self.plan.floors if f.level == level for c in f.corridors]
        inside = any(r[0] <= x <= r[2] and r[1] <= y <= r[3] for r in rects)
        return rects if inside else []  # type: ignore[return-value]

    def _walk_target(self, p: _Person) -> tuple[float, float]:
        """A point up to WALK_AWAY_DISTANCE m away in the freest of the four axis directions.

        Someone standing in a corridor walks along the corridors (their union: a wing that joins
        the corridor counts), never through a doorway into a room: a wanderer whose freest
        direction led through a door would otherwise turn round in the doorway every period and
        stand in it (hospital patient_ada in the 1.4 m door of 3017 shut the room for the robot
        inside for 740 s, suite h09 and h10 at aa9528d). People elsewhere walk as the free space
        allows.
        """
        finder = self._router(p.level)
        mask = finder._masks[1]
        x, y = p.state.pos
        corridors = self._corridors_at(p.level, x, y)
        best, best_d = (x, y), -1.0
        dirs = [0.0, math.pi / 2, math.pi, -math.pi / 2]
        p.rng.shuffle(dirs)
        step = finder.resolution
        for a in dirs:
            d = 0.0
            while d < WALK_AWAY_DISTANCE:
                nx, ny = x + (d + step) * math.cos(a), y + (d + step) * math.sin(a)
                r, c = finder._cell(nx, ny)
                if not (0 <= r < mask.shape[0] and 0 <= c < mask.shape[1] and mask[r, c]):
                    break
                if corridors and not any(q[0] <= nx <= q[2] and q[1] <= ny <= q[3] for q in corridors):
                    break
                d += step
            d = max(0.0, d - 0.4)  # keep a body radius off the wall
            if d > best_d:
                best, best_d = (x + d * math.cos(a), y + d * math.sin(a)), d
        return best

    # ------------------------------------------------------------------ answering

    def answer(self, npc_id: str, question: str, robot_pose: Pose2D, level: int, now: float) -> str:
        """What a person says when the robot asks them something.

        Args:
            npc_id: who is asked.
            question: the robot's words.
            robot_pose: the robot's pose (directions are given relative to its facing).
            level: the floor the robot is on.
            now: simulator time, seconds.

        Returns:
            The spoken answer; "" when the person does not respond (gone, walking away, on another
            floor or out of earshot).

        Raises:
            NpcError: unknown ``npc_id`` or a question that is not a string.
        """
        p = self._get(npc_id)
        if not isinstance(question, str):
            raise NpcError(f"question must be a string, got {type(question).__name__}")
        self.update(now)
        entry: dict = {
            "t": float(now),
            "npc": npc_id,
            "name": p.spec.name,
            "role": p.spec.role,
            "level": level,
            "question": question,
            "kind": None,
            "goal": None,
            "target": None,
            "answer": "",
            "knew": False,
            "true": True,
            "corruption": None,
            "responded": False,
            "robot_pose": [robot_pose.x, robot_pose.y, robot_pose.yaw],
            "route_length": None,
        }
        kind, goal = self._parse(question)
        entry["kind"], entry["goal"] = kind, goal
        t_leave = self._leave_time(p)
        leaving = t_leave is not None and now >= t_leave
        far = math.hypot(robot_pose.x - p.state.pos[0], robot_pose.y - p.state.pos[1]) > self.hearing_range
        if not p.state.present or leaving or level != p.level or far:
            entry["reason_silent"] = (
                "gone"
                if not p.state.present
                else "walking away"
                if leaving
                else "other floor"
                if level != p.level
                else "out of earshot"
            )
            self.log.append(entry)
            return ""
        entry["responded"] = True
        if kind == "task":
            text = self._answer_task(p, entry)
        elif kind in ("where", "which_room"):
            target = self._resolve(goal or "")
            entry["target"] = None if target is None else f"{target.kind}:{target.name}"
            if kind == "where":
                text = self._answer_where(p, target, robot_pose, entry)
            else:
                text = self._answer_directory(p, target, entry)
        else:
            text = p.rng.choice(NOT_UNDERSTOOD)
        if self.style == "paper":
            p.still_until = now + self.paper.listen_pause  # people stop to talk
            if p.leaves_mid_conversation and p.leave_at is None:
                if kind != "task":
                    text = f"{text} {p.rng.choice(IN_A_HURRY)}"
                # Gone once the answer is spoken (reply delay and about 2.5 words a second).
                p.leave_at = now + 1.0 + len(text.split()) / 2.5 + 1.0
                entry["walks_away"] = True
        entry["answer"] = text
        p.history.append(text)
        self.log.append(entry)
        return text

    @staticmethod
    def _parse(question: str) -> tuple[str, str | None]:
        """Classify a question (task | where | which_room | other) and pull out its goal."""
        q = question.strip()
        low = q.lower()
        m = re.search(r"which\s+room\s*(?:#|number|no\.?|num)?\s*(.+?)\s+(?:is|are)\s+in\b", low)
        if m or "which room" in low:
            if m:
                goal = m.group(1)
            else:
                goal = low.split("which room", 1)[1]
                goal = re.sub(r"^\s*(?:#|number|no\.?)?\s*(?:is|are|does)?\s*", "", goal)
            return "which_room", _clean_goal(q, goal)
        m = re.search(r"\bwhere\s+(?:is|are|can i find)\s+(.+?)\s*(?:\?|$)", low)
        if m:
            return "where", _clean_goal(q, m.group(1))
        m = re.search(r"\bwhere\s+(.+?)\s+(?:is|are)\b", low)
        if m:
            return "where", _clean_goal(q, m.group(1))
        m = re.search(r"\b(?:how (?:do|can) i|how to) (?:get|go) to\s+(.+?)\s*(?:\?|$)", low)
        if m:
            return "where", _clean_goal(q, m.group(1))
        if re.search(r"\bhow can i help\b|\bcan i help\b|\bhelp you\b", low):
            return "task", None
        return "other", None

    def _answer_task(self, p: _Person, entry: dict) -> str:
        entry["knew"] = True
        if not self.task_goal:
            return p.rng.choice(NO_THANKS)
        target = self._resolve(self.task_goal)
        entry["target"] = None if target is None else f"{target.kind}:{target.name}"
        goal = self.task_goal.strip()
        if target is not None and target.kind == "room":
            forms = (
                f"Could you take this to room {target.name}, please?",
                f"Please deliver this to room {target.name}.",
                f"Yes! I need this package brought to room {target.name}.",
                f"Can you bring this to room {target.name}? Thanks!",
            )
        else:
            who = target.name if target is not None else goal
            forms = (
                f"Please deliver this to {who}.",
                f"Could you take this to {who}, please?",
                f"Yes, please bring this package to {who}.",
            )
        p.gave_task = True
        return p.rng.choice(forms)

    # ------------------------------------------------------------------ knowledge

    def _staff_directory(self) -> dict[str, str]:
        staff: dict[str, str] = {}
        for f in self.plan.floors:
            for r in f.rooms:
                if r.occupant:
                    staff[r.occupant] = r.number
        staff.update(self.plan.staff)
        return staff

    def _all_rooms(self) -> dict[str, tuple[int, Room]]:
        return {r.number: (f.level, r) for f in self.plan.floors for r in f.rooms}

    def _resolve(self, goal: str) -> _Target | None:
        """What a goal phrase refers to: a room, a staff member or a zone (None if nothing)."""
        g = _norm(goal)
        if not g:
            return None
        rooms = self._all_rooms()
        # Staff names first ("Dr. Lee"), then room numbers ("Room 3027"), then zones ("the waiting area").
        gw = set(g.split())
        named = [s for s in self._staff if _norm(s) and _norm(s) in g]
        if not named:
            # A bare surname ("Lee") that names exactly one staff member.
            named = [s for s in self._staff if _norm(s).split()[-1:] and _norm(s).split()[-1] in gw]
            named = named if len(named) == 1 else []
        if named:
            name = max(named, key=lambda s: len(_norm(s)))
            number = self._staff[name]
            if number in rooms:
                lv, room = rooms[number]
                return _Target("staff", name, [room], lv, staff=name)
        for tok in re.findall(r"[a-z]?\d{2,6}[a-z]?", g):
            for number, (lv, room) in rooms.items():
                if number.lower() == tok:
                    return _Target("room", number, [room], lv)
        zg = re.sub(r"\b(the|area|areas|zone|zones|department|section|rooms?)\b", " ", g)
        zg = " ".join(zg.split())
        if zg:
            zones: dict[str, list[tuple[int, Room]]] = {}
            for lv, room in rooms.values():
                if room.zone:
                    zones.setdefault(room.zone, []).append((lv, room))
            for zone, members in zones.items():
                zn = _norm(zone)
                if zn == zg or zn.replace(" ", "") == zg.replace(" ", "") or (len(zg) >= 4 and zg in zn):
                    levels = {lv for lv, _ in members}
                    return _Target("zone", zone, [r for _, r in members], levels.pop() if len(levels) == 1 else None)
        return None

    def _knowledge(self, p: _Person, target: _Target) -> str:
        """How well a person knows a target: "detailed", "approximate", "zone_of_room" or "none"."""
        role = p.spec.role
        known_rooms = set(p.spec.knows)
        if p.passer_by:
            return "none"  # a passer-by knows nothing about the building
        if target.kind in ("room", "staff"):
            room = target.rooms[0]
            if room.number in known_rooms:
                return "detailed"
            is_staff_office = target.kind == "staff" or room.occupant is not None or room.number in self._staff.values()
            if role in ("doctor", "nurse") and is_staff_office:
                return "detailed"
            if role in ("doctor", "nurse") and room.zone:
                return "zone_of_room"
            return "none"
        # zone
        if role == "nurse":
            return "detailed"
        if role == "doctor":
            return "approximate"
        if _norm(target.name) in PATIENT_ZONES:
            return "approximate"
        return "none"

    def _answer_directory(self, p: _Person, target: _Target | None, entry: dict) -> str:
        if target is None or p.passer_by:
            return p.rng.choice(DONT_KNOW)
        role = p.spec.role
        if target.kind in ("staff", "room"):
            room = target.rooms[0]
            who = target.staff or room.occupant or next((s for s, n in self._staff.items() if n == room.number), None)
            knows = role in ("doctor", "nurse") or room.number in p.spec.knows
            if who is None or not knows:
                return p.rng.choice(DONT_KNOW)
            entry["knew"] = True
            where = "" if target.level == p.level or target.level is None else f", on floor {target.level}"
            if target.kind == "room":
                return p.rng.choice((f"Room {room.number} is {who}'s office{where}.", f"That's {who}'s office{where}."))
            return p.rng.choice(
                (
                    f"{who}'s office is room {room.number}{where}.",
                    f"{who} is in room {room.number}{where}.",
                    f"You'll find {who} in room {room.number}{where}.",
                )
            )
        # zone: which rooms it spans
        if role not in ("doctor", "nurse"):
            return p.rng.choice(DONT_KNOW)
        entry["knew"] = True
        nums = sorted(r.number for r in target.rooms)
        span = ", ".join(nums[:-1]) + f" and {nums[-1]}" if len(nums) <= 3 else f"{nums[0]} to {nums[-1]}"
        if len(nums) == 1:
            span = nums[0]
        return f"{_zone_phrase(target.name).capitalize()} is room{'s' if len(nums) > 1 else ''} {span}."

    def _answer_where(self, p: _Person, target: _Target | None, pose: Pose2D, entry: dict) -> str:
        if target is None:
            return p.rng.choice(DONT_KNOW)
        how = self._knowledge(p, target)
        if how == "none":
            return p.rng.choice(DONT_KNOW)
        # Another floor: point the way to an elevator that serves it.
        goal_level = target.level if target.level is not None else p.level
        members_here = [r for r in target.rooms if self._room_level(r) == p.level]
        if goal_level != p.level and not members_here:
            return self._answer_other_floor(p, target, goal_level, pose, entry)
        rooms = members_here or target.rooms
        goals, normals = [], []
        for r in rooms:
            x, y, yaw = room_door_outside(r, self.plan.wall_thickness)
            goals.append((x, y))
            normals.append(yaw)
        found = self._route(p.level, pose, goals, normals)
        if found is None:
            return p.rng.choice(DONT_KNOW)
        route, i = found
        entry["knew"] = True
        entry["route_length"] = round(route.length, 2)
        plan = self._describe(route, pose, rooms[i], p.level)
        text_fn = self._render_detailed if how == "detailed" else self._render_approximate
        plan, corruption = self._maybe_corrupt(p, plan, approximate=how != "detailed")
        entry["true"] = corruption is None
        entry["corruption"] = corruption
        if how == "zone_of_room":
            lead = p.rng.choice(
                (
                    f"I'm not sure exactly where room {rooms[0].number} is, but it should be in "
                    f"{_zone_phrase(rooms[0].zone)}.",
                    f"I don't know that room exactly; it's in {_zone_phrase(rooms[0].zone)}.",
                )
            )
            return f"{lead} {self._render_approximate(p, plan, _zone_phrase(rooms[0].zone))}"
        subject = _zone_phrase(target.name) if target.kind == "zone" else None
        return text_fn(p, plan, subject)

    def _answer_other_floor(self, p: _Person, target: _Target, goal_level: int, pose: Pose2D, entry: dict) -> str:
        what = target.staff or (f"room {target.name}" if target.kind == "room" else _zone_phrase(target.name))
        cars = [e for e in self.plan.elevators if p.level in e.floors and goal_level in e.floors]
        entry["knew"] = True
        if not cars:
            return f"{what[0].upper()}{what[1:]} is on floor {goal_level}."
        goals, normals = [], []
        for e in cars:
            x, y, yaw = elevator_door_outside(e, self.plan.wall_thickness)
            goals.append((x, y))
            normals.append(yaw)
        found = self._route(p.level, pose, goals, normals)
        if found is None:
            return f"{what[0].upper()}{what[1:]} is on floor {goal_level}."
        route, _ = found
        entry["route_length"] = round(route.length, 2)
        plan = self._describe(route, pose, None, p.level)
        plan, corruption = self._maybe_corrupt(p, plan, approximate=True)
        entry["true"] = corruption is None
        entry["corruption"] = corruption
        if self.style == "paper":
            floor = (_SPOKEN_FLOORS[goal_level - 1] if 1 <= goal_level <= len(_SPOKEN_FLOORS)
                     else f"number {goal_level}")
            where = self._render_paper(p, plan, "the elevator", detailed=False)
            return p.rng.choice((f"Take the elevator to the {floor} floor. {where}",
                                 f"{what[0].upper()}{what[1:]}? That's up on the {floor} floor, take the elevator. "
                                 f"{where}"))
        return f"{what[0].upper()}{what[1:]} is on floor {goal_level}; take the elevator. " + self._render_approximate(
            p, plan, "The elevator"
        )

    def _maybe_corrupt(self, p: _Person, plan: _Plan, approximate: bool) -> tuple[_Plan, str | None]:
        """With the person's wrong_info_rate, mirror left/right or flip ahead/behind.

        The corruption is chosen so that it changes what is said: approximate answers only say the
        first direction, so that one is changed.
        """
        rate = p.spec.wrong_info_rate
        if self.style == "paper":
            rate = max(rate, self.paper.wrong_rate)
        draw = p.wrong_rng.random()
        coin = p.wrong_rng.random()
        if rate <= 0.0 or draw >= rate:
            return plan, None
        if approximate:
            has_lr = plan.first in ("left", "right")
        else:
            has_lr = plan.first in ("left", "right") or bool(plan.turns) or plan.final_side in ("left", "right")
        has_ab = plan.first in ("ahead", "behind")
        if has_lr and (not has_ab or coin < 0.5):
            return plan.mirrored(), "mirror_left_right"
        if has_ab:
            return plan.flipped(), "flip_ahead_behind"
        return plan, None  # pragma: no cover - every plan has a first direction

    # ------------------------------------------------------------------ directions

    def _router(self, level: int) -> RouteFinder:
        if level not in self._routers:
            self._routers[level] = RouteFinder(self.plan, level)
        return self._routers[level]

    def _room_level(self, room: Room) -> int:
        for f in self.plan.floors:
            if any(r is room for r in f.rooms):
                return f.level
        return self.plan.floor(self.plan.start.floor).level  # pragma: no cover - rooms come from the plan

    def _route(
        self, level: int, pose: Pose2D, goals: list[tuple[float, float]], normals: list[float]
    ) -> tuple[Route, int] | None:
        # Aim a little in front of the door so the last leg runs along the corridor, door to one side.
        finder = self._router(level)
        aims = [finder.centre_in_front(x, y, n) for (x, y), n in zip(goals, normals, strict=True)]
        res = finder.route((pose.x, pose.y), aims)
        if res is None:
            return None
        i, path, length = res
        pts = np.array([(pose.x, pose.y)] + path, dtype=float)
        simple = _douglas_peucker(pts, 0.5)
        return Route([tuple(map(float, q)) for q in simple], length, goals[i], normals[i]), i

    def _describe(self, route: Route, pose: Pose2D, room: Room | None, level: int) -> _Plan:
        """Turn a route into relative steps: first direction, turns, final side and door count."""
        legs = _merge_legs(route.legs)
        tx, ty = route.target
        if route.target_normal is not None:
            # A point inside the doorway (behind its corridor-side point) judges the side robustly.
            inx = tx - 0.3 * math.cos(route.target_normal)
            iny = ty - 0.3 * math.sin(route.target_normal)
        else:  # pragma: no cover - every target is a door
            inx, iny = tx, ty
        here = _rel_dir(math.atan2(iny - pose.y, inx - pose.x) - pose.yaw)
        if not legs:
            final = here if here in ("left", "right") else "ahead"
            return _Plan(here, 0.0, [], final, here, None, route.length, 0.0)
        first = _rel_dir(legs[0][1] - pose.yaw)
        turns: list[tuple[str, float]] = []
        for (_, h0), (d1, h1) in zip(legs[:-1], legs[1:], strict=True):
            turn = wrap_angle(h1 - h0)
            turns.append(("back" if abs(turn) > math.radians(150) else "left" if turn > 0 else "right", d1))
        ex, ey = route.points[-1]
        rel = _rel_dir(math.atan2(iny - ey, inx - ex) - legs[-1][1])
        final_side = rel if rel in ("left", "right") else "ahead"
        ordinal = None
        if room is not None and final_side in ("left", "right"):
            ordinal = self._door_ordinal(route, legs, room, final_side, level)
        return _Plan(first, legs[0][0], turns, final_side, here, ordinal, route.length, legs[-1][0])

    def _door_ordinal(
        self, route: Route, legs: list[tuple[float, float]], room: Room, side: str, level: int
    ) -> int | None:
        """Which door on ``side`` of the final leg the target is (1 = first), counting from the leg's start.

        Counted are room doors that open onto the final leg (their outward normal points back at
        it), lie within 3 m of it on the same side, and come before the target.
        """
        d = np.array([math.cos(legs[-1][1]), math.sin(legs[-1][1])])
        left = np.array([-d[1], d[0]])
        end = np.array(route.points[-1])
        start = end - legs[-1][0] * d
        sgn = 1.0 if side == "left" else -1.0
        tx, ty, _ = room_door_outside(room, self.plan.wall_thickness)
        t_along = float(np.dot(np.array([tx, ty]) - start, d))
        count = 0
        for r in self.plan.floor(level).rooms:
            if r.number == room.number:
                continue
            x, y, n = room_door_outside(r, self.plan.wall_thickness)
            v = np.array([x, y]) - start
            along = float(np.dot(v, d))
            lateral = float(np.dot(v, left)) * sgn
            faces_path = -float(np.dot([math.cos(n), math.sin(n)], left)) * sgn
            if 0.5 < along < t_along - 0.3 and 0.0 < lateral < 3.0 and faces_path > 0.5:
                count += 1
        ordinal = count + 1
        return ordinal if ordinal <= len(_ORDINALS) else None

    def _render_paper(self, p: _Person, plan: _Plan, subject: str | None, detailed: bool) -> str:
        """The paper's spoken form: relative and partial, no distances.

        "It's on your left", "it's the second door down the hallway behind you", "go down this way
        and turn right, it's on your left". Only the first turn of a longer route is said.
        """
        rng = p.rng
        subj = (subject or "it")
        subj = subj[0].upper() + subj[1:]
        verb = "are" if subj.lower().endswith(("stairs", "elevators")) else "is"
        if plan.total < NEAR:
            return f"{subj} {verb} {_HERE[plan.here_side]}."
        way = {"ahead": "ahead of you", "behind": "behind you", "left": "to your left", "right": "to your right"}
        if not detailed:
            return rng.choice((f"{subj} {verb} down the hallway {way[plan.first]}.",
                               f"{subj} {verb} somewhere {way[plan.first]}."))
        if not plan.turns:
            if plan.ordinal is not None and plan.ordinal <= len(_ORDINALS):
                o = _ORDINALS[plan.ordinal - 1]
                said_side = plan.final_side in ("left", "right") and rng.random() < 0.5  # partial: often no side
                side = f", on the {plan.final_side}" if said_side else ""
                return f"It's the {o} door down the hallway {way[plan.first]}{side}."
            if plan.final_side in ("left", "right") and plan.first == "ahead":
                return rng.choice((f"It's on your {plan.final_side}, a bit further down.",
                                   f"Keep going, it's on your {plan.final_side}."))
            return f"{subj} {verb} down the hallway {way[plan.first]}."
        go = {"ahead": "Go straight down this hallway", "behind": "Turn around", "left": "Go to your left",
              "right": "Go to your right"}[plan.first]
        side, _ = plan.turns[0]
        turn = "turn back" if side == "back" else f"turn {side}"
        if len(plan.turns) == 1 and plan.final_side in ("left", "right"):
            return f"{go} and {turn}, {rng.choice(('it', 'the room'))} is on your {plan.final_side}."
        return rng.choice((f"{go} and {turn}, it's down there somewhere.", f"{go}, then {turn}; then ask again."))

    def _render_detailed(self, p: _Person, plan: _Plan, subject: str | None) -> str:
        if self.style == "paper":
            return self._render_paper(p, plan, subject, detailed=True)
        rng = p.rng
        if plan.total < NEAR:
            return rng.choice(("It's right here, ", "You're almost there: it's ")) + _HERE[plan.here_side] + "."
        d0 = _metres(plan.first_len)
        first = {
            "ahead": (f"Go straight ahead {d0}", f"Keep going straight for {d0}", f"Head straight down this way {d0}"),
            "left": (f"Turn left and go {d0}", f"Go to your left {d0}", f"Head left {d0}"),
            "right": (f"Turn right and go {d0}", f"Go to your right {d0}", f"Head right {d0}"),
            "behind": (
                f"It's behind you: turn around and walk {d0}",
                f"Turn around and go back {d0}",
                f"You'll need to turn around and walk {d0}",
            ),
        }[plan.first]
        parts = [rng.choice(first)]
        for side, d in plan.turns:
            dist = _metres(d)
            if side == "back":
                parts.append(rng.choice((f"then turn back and go {dist}", f"then double back {dist}")))
                continue
            forms = [f"then turn {side} and go {dist}", f"then take a {side} and walk {dist}"]
            if d < 4.0:
                forms.append(f"then turn {side}")
            parts.append(rng.choice(forms))
        if plan.final_side == "ahead":
            forms = ["it's straight ahead of you", "it's the door right in front of you"]
            if plan.last_len > 5.0:
                forms += ["it's straight ahead at the end", "it's right in front of you at the end of the hall"]
            end = rng.choice(forms)
        elif plan.ordinal is not None and plan.ordinal <= len(_ORDINALS):
            o = _ORDINALS[plan.ordinal - 1]
            end = rng.choice(
                (f"it's the {o} door on your {plan.final_side}", f"it will be the {o} door on your {plan.final_side}")
            )
        else:
            end = rng.choice((f"it's on your {plan.final_side}", f"you'll see it on your {plan.final_side}"))
        text = ", ".join(parts) + rng.choice(("; ", ", and ")) + end + "."
        if subject:
            text = f"{subject[0].upper()}{subject[1:]}? " + text
        return text

    def _render_approximate(self, p: _Person, plan: _Plan, subject: str | None) -> str:
        if self.style == "paper":
            return self._render_paper(p, plan, subject, detailed=False)
        rng = p.rng
        subj = subject or "It"
        subj = subj[0].upper() + subj[1:]
        verb = "are" if subj.lower().endswith(("stairs", "elevators")) else "is"
        if plan.total < NEAR:
            return f"{subj} {verb} right here, {_HERE[plan.here_side]}."
        where = {
            "ahead": ("straight ahead", "straight ahead of you", "just down this way, straight ahead"),
            "left": ("to your left, down that hallway", "to your left", "off to your left"),
            "right": ("to your right, down that hallway", "to your right", "off to your right"),
            "behind": ("behind you", "back the way you came, behind you", "behind you, down that way"),
        }[plan.first]
        return f"{subj} {verb} {rng.choice(where)}."

    def _get(self, npc_id: str) -> _Person:
        try:
            return self._people[npc_id]
        except KeyError:
            raise NpcError(
                f"no NPC {npc_id!r} in floor plan {self.plan.name!r}; NPCs are {sorted(self._people)}"
            ) from None


def _clean_goal(original: str, goal_lower: str) -> str:
    """The goal phrase with its original capitalisation, without filler words and punctuation."""
    g = goal_lower.strip().strip("?.!,")
    i = original.lower().find(g)
    if i >= 0:
        g = original[i : i + len(g)]
    g = re.sub(r"^(?:the|a|an)\s+", "", g, flags=re.IGNORECASE)
    return g.strip()


def _merge_legs(legs: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Fold short legs into neighbours and join legs that keep roughly the same heading."""
    vecs = [(d * math.cos(h), d * math.sin(h)) for d, h in legs if d > 1e-6]
    changed = True
    while changed and len(vecs) > 1:
        changed = False
        # Join nearly collinear neighbours.
        for i in range(len(vecs) - 1):
            h0 = math.atan2(vecs[i][1], vecs[i][0])
            h1 = math.atan2(vecs[i + 1][1], vecs[i + 1][0])
            if abs(wrap_angle(h1 - h0)) < STRAIGHT_TOLERANCE:
                vecs[i] = (vecs[i][0] + vecs[i + 1][0], vecs[i][1] + vecs[i + 1][1])
                del vecs[i + 1]
                changed = True
                break
        if changed:
            continue
        # Fold the shortest too-short leg into its longer neighbour.
        lens = [math.hypot(*v) for v in vecs]
        i = int(np.argmin(lens))
        if lens[i] < MIN_LEG:
            if i == 0:
                j = 1
            elif i == len(vecs) - 1:
                j = i - 1
            else:
                j = i - 1 if lens[i - 1] >= lens[i + 1] else i + 1
            vecs[j] = (vecs[j][0] + vecs[i][0], vecs[j][1] + vecs[i][1])
            del vecs[i]
            changed = True
    if len(vecs) == 1 and math.hypot(*vecs[0]) < 0.3:
        return []
    return [(math.hypot(x, y), math.atan2(y, x)) for x, y in vecs]
