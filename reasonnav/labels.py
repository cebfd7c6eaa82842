"""Room-label formats: one parser for goals, door plates, sign rows and ranges.

People write room labels in many ways, and a building keeps to one of them. This module reads the
common ones as a person does:

========== ======== ===== ====== ====== ==========================================
text       prefix   block number suffix meaning
========== ======== ===== ====== ====== ==========================================
``3027``   ""       ""    3027   ""     floor 3 (first digit), room 27
``N117``   ``N``    ""    117    ""     wing N, floor 1
``B-219``  ``B``    ""    219    ""     wing B, floor 2 (the dash is only print)
``1-101``  ""       ``1`` 101    ""     building / wing 1, floor 1, room 1
``3.027``  ""       ``3`` 27     ""     floor 3 (before the dot), room 027
``3027A``  ""       ""    3027   ``A``  a sub-room of 3027
``Room 12`` ""      ""    12     ""     floor unknown
========== ======== ===== ====== ====== ==========================================

A label's *series* (prefix, block) says which run of numbers it belongs to: numbers are compared,
interpolated and put in ranges only within one series (A1xx and B2xx are different wings). Two
texts name the same room when their :attr:`RoomLabel.key` agree (``"B-219"``, ``"b219"`` and
``"Room B219"`` do).

A range in a sign row is two labels joined by ``-``, ``–``, ``—``, ``~``, ``to``, ``through`` or
``thru``; the second end may leave out the prefix (``N101-120``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = [
    "LabelRange",
    "RoomLabel",
    "find_labels",
    "find_ranges",
    "label_key",
    "parse_label",
    "row_covers",
    "row_span",
    "rooms_in_text",
    "same_label",
]

_TOKEN = re.compile(
    r"(?<![A-Za-z0-9.])"
    r"(?P<lead>(?:room|rm|no|nr)\.?\s*#?\s*|#\s*)?"
    r"(?P<prefix>[A-Za-z]{1,2}-?(?=\d))?"
    r"(?:(?P<block>\d{1,2})(?P<sep>[-.])(?=\d{3}(?![0-9])))?"
    r"(?P<num>\d{2,5})"
    r"(?P<suffix>[A-Za-z](?![A-Za-z]))?"
    r"(?![A-Za-z0-9]|\.\d)",
    re.IGNORECASE,
)
_CONNECTOR = re.compile(r"\s*(?:-|–|—|~|to|through|thru)\s*", re.IGNORECASE)
# Two-letter prefixes that are words, not wings ("to 120", "No 12" is handled as a lead word).
_NOT_PREFIX = {"TO", "OR", "AT", "IN", "ON", "BY", "OF", "RM", "NO", "NR"}


@dataclass(frozen=True)
class RoomLabel:
    """A parsed room label (see the module docstring for the formats).

    Attributes:
        prefix: wing / building letters, upper case ("" when none).
        block: a leading digit group set off by ``-`` or ``.`` ("1" in ``1-101``), "" when none.
        number: the main number.
        digits: how many digits the main number is printed with (``027`` has 3).
        suffix: a trailing letter, upper case ("A" in ``3027A``).
        sep: the separator printed after the prefix or block ("-", "." or "").
    """

    prefix: str
    block: str
    number: int
    digits: int
    suffix: str = ""
    sep: str = ""

    @property
    def series(self) -> tuple[str, str]:
        """(prefix, block): labels of one series share a run of numbers."""
        return self.prefix, self.block

    @property
    def key(self) -> str:
        """Canonical text for comparing labels: upper case, no separators, no "Room"."""
        return f"{self.prefix}{self.block}{self.number:0{self.digits}d}{self.suffix}"

    @property
    def floor(self) -> int | None:
        """The floor the label implies, or None when it does not say.

        ``3.027`` -> 3 (the block before a dot); otherwise three- and four-digit numbers carry the
        floor in their first digit (``214`` -> 2, ``3027`` -> 3), five-digit numbers in their first
        two (``12034`` -> 12); two-digit numbers give None.
        """
        if self.block and self.sep == ".":
            return int(self.block)
        s = f"{self.number:0{self.digits}d}"
        if self.digits >= 5:
            return int(s[:2])
        if self.digits >= 3:
            return int(s[0])
        return None

    def __str__(self) -> str:
        if self.block:
            return f"{self.prefix}{self.block}{self.sep}{self.number:0{self.digits}d}{self.suffix}"
        return f"{self.prefix}{self.sep}{self.number:0{self.digits}d}{self.suffix}"


@dataclass(frozen=True)
class LabelRange:
    """A range of labels of one series, ``lo``..``hi`` inclusive (``lo == hi`` for one label)."""

    series: tuple[str, str]
    lo: int
    hi: int
    text: str
    key: str | None = None

    def covers(self, label: RoomLabel) -> bool:
        """Whether ``label`` lies in the range (same series, number within).

        A single label covers the room with its key; a range ignores sub-room suffixes.
        """
        if self.key is not None:
            return label.key == self.key or (label.series == self.series and label.number == self.lo)
        return label.series == self.series and self.lo <= label.number <= self.hi


def _label(m: re.Match[str]) -> RoomLabel | None:
    prefix = (m.group("prefix") or "").upper()
    sep = ""
    if prefix.endswith("-"):
        prefix, sep = prefix[:-1], "-"
    if prefix in _NOT_PREFIX:
        return None
    block = m.group("block") or ""
    if block:
        sep = m.group("sep")
    num = m.group("num")
    return RoomLabel(prefix, block, int(num), len(num), (m.group("suffix") or "").upper(), sep)


def find_labels(text: str | None) -> list[tuple[RoomLabel, tuple[int, int]]]:
    """Every label in a text, with the (start, end) span of its printed characters, in order."""
    if text is None:
        return []
    out = []
    for m in _TOKEN.finditer(str(text)):
        lab = _label(m)
        if lab is not None:
            first = next(g for g in ("prefix", "block", "num") if m.group(g))
            start = m.start(first)
            out.append((lab, (start, m.end())))
    return out


def parse_label(text: str | None) -> RoomLabel | None:
    """The room label in a goal or plate text (``"Room 3027"``, ``"B-219"``, ``"3.027"``), or None.

    With several, the one with the most digits wins (ties: the last), as on a plate that also
    prints a department name or a floor.
    """
    if isinstance(text, RoomLabel):
        return text
    best: RoomLabel | None = None
    for lab, _ in find_labels(text):
        if best is None or lab.digits + len(lab.block) >= best.digits + len(best.block):
            best = lab
    return best


def label_key(text: str | None) -> str | None:
    """The canonical key of the label in ``text`` (:attr:`RoomLabel.key`), or None."""
    lab = parse_label(text)
    return None if lab is None else lab.key


def same_label(a: str | None, b: str | None) -> bool:
    """Whether two texts name the same room (``"B-219"`` and ``"room b219"`` do)."""
    ka, kb = label_key(a), label_key(b)
    return ka is not None and ka == kb


def find_ranges(text: str | None) -> list[LabelRange]:
    """Ranges and single labels in a sign row, in order (a single label is a one-number range)."""
    if text is None:
        return []
    s = str(text)
    found = find_labels(s)
    out: list[LabelRange] = []
    i = 0
    while i < len(found):
        a, (sa, ea) = found[i]
        if i + 1 < len(found):
            b, (sb, eb) = found[i + 1]
            if _CONNECTOR.fullmatch(s[ea:sb]) and not a.suffix and not b.suffix:
                # The second end may leave out the prefix / block ("N101-120").
                b_series = b.series if (b.prefix or b.block) else a.series
                if a.series == b_series:
                    lo, hi = sorted((a.number, b.number))
                    out.append(LabelRange(a.series, lo, hi, s[sa:eb]))
                    i += 2
                    continue
        out.append(LabelRange(a.series, a.number, a.number, s[sa:ea], a.key))
        i += 1
    return out


def row_span(text: str | None, target: RoomLabel | str) -> tuple[int, int] | None:
    """(low, high) of the first range in a sign row that covers the target, or None."""
    goal = parse_label(target) if not isinstance(target, RoomLabel) else target
    if goal is None:
        return None
    for r in find_ranges(text):
        if r.covers(goal):
            return r.lo, r.hi
    return None


def row_covers(text: str | None, target: RoomLabel | str) -> bool:
    """Whether a sign row lists the target (a range holding it, or the label itself)."""
    return row_span(text, target) is not None


def rooms_in_text(text: str, numbers: Iterable[str]) -> list[str]:
    """Room numbers (among ``numbers``) that a sign row's text refers to, in the order of ``numbers``.

    A range covers every known room of its series whose number lies between the two ends (sub-rooms
    such as ``3027A`` included); a single label covers only the room with the same key.
    """
    ranges = find_ranges(text)
    out = []
    for num in numbers:
        lab = parse_label(num)
        if lab is None:
            continue
        if any(lab.key == r.key if r.key is not None else r.covers(lab) for r in ranges):
            out.append(num)
    return out
