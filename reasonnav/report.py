"""``reasonnav report RUN_DIR``: one static HTML page per episode, and a suite page for ``bench episodes``.

The episode page (``RUN_DIR/report.html``, no server, no script, pictures linked relatively) shows:
the verdict and failure cause; the final map with the path; the estimated and true path drawn as
an SVG plot; the decision timeline (each decision's map picture, chosen landmark, reasoning, source:
VLM / offline / fallback, the skill's outcome and what it read); what was read (labels, sign rows,
notes); the dialogue; recoveries and errors.

For simulated episodes each decision is also judged against the simulator's ground truth (read
here for evaluation only, as :func:`reasonnav.evaluation.classify_failure` does): the true
shortest-path distance from the robot to the goal door when it decided, against the one from the
chosen landmark. A choice that is more than :data:`AWAY_MARGIN_M` farther from the goal than the
robot was, or whose skill failed, is flagged; the first flagged decision of a failed episode is
named at the top of the page ("first wrong decision") with a link to it.

The suite page (``<bench out>/index.html``) has the paper's tables, the plots and one row per episode
linking its page. :func:`browser_check` loads a page in headless Chromium (Debian's ``chromium``)
over the DevTools protocol and reports console errors, broken images and the figures shown.
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from reasonnav.errors import UserError

#: A decision whose landmark is this much farther (true path, metres) from the goal than the robot was is flagged.
AWAY_MARGIN_M = 3.0

CSS = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;padding:0 1em;max-width:1200px;color:#222;line-height:1.35}
h1{font-size:1.5em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}
.ok{color:#137333}.fail{color:#b3261e}.warn{background:#fff4e5;border-left:4px solid #e8710a;padding:.5em 1em}
.card{border:1px solid #ddd;border-radius:6px;padding:.6em .9em;margin:.8em 0;display:flex;gap:1em}
.card.flag{border-color:#b3261e;background:#fdf0ef}.card img{width:320px;height:auto;border:1px solid #eee}
.card pre{white-space:pre-wrap;margin:.3em 0;font-size:.9em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ddd;padding:.25em .5em;font-size:.92em;
vertical-align:top}th{background:#f3f3f3}figure{margin:.5em 0}figcaption{font-size:.9em;color:#555}
.tag{display:inline-block;border-radius:3px;padding:0 .4em;font-size:.85em;background:#eee}
.tag.vlm{background:#e3f2fd}.tag.offline{background:#e8f5e9}.tag.fallback{background:#fde0dc}
"""


class ReportError(UserError, ValueError):
    """A folder that holds no episode log, or a browser that cannot be started."""


@dataclass
class DecisionView:
    """One decision as the report shows it.

    Attributes:
        n: decision number (0-based).
        t: robot seconds.
        record: the JSONL ``decision`` record.
        source: ``VLM``, ``offline``, ``fallback (...)`` or the baseline's name.
        recoveries: recovery records of this decision (re-asks, fallbacks).
        outcome: the skill's ``skill`` record that followed, if any.
        read: ``attach`` records made while its skill ran.
        robot_xy: the robot's (x, y) when it decided (nearest pose record).
        d_robot: true path metres from the robot to the goal door (None when not judged).
        d_choice: true path metres from the chosen landmark to the goal door.
        flags: why this decision looks wrong (empty when it does not).
    """

    n: int
    t: float
    record: dict[str, Any]
    source: str
    recoveries: list[dict[str, Any]] = field(default_factory=list)
    outcome: dict[str, Any] | None = None
    read: list[dict[str, Any]] = field(default_factory=list)
    robot_xy: tuple[float, float] | None = None
    d_robot: float | None = None
    d_choice: float | None = None
    flags: list[str] = field(default_factory=list)


def _esc(v: Any) -> str:
    return html.escape(str(v), quote=True)


def _read_records(run_dir: Path) -> list[dict[str, Any]]:
    from reasonnav.eplog import read_log

    path = run_dir / "episode.jsonl"
    if not path.is_file():
        raise ReportError(f"{run_dir}: no episode.jsonl here; pass the folder of a run (reasonnav run --out DIR)")
    records = read_log(path)
    if not records:
        raise ReportError(f"{path}: the log is empty")
    return records


def _source(rec: dict[str, Any], episode_backend: str, recoveries: list[dict[str, Any]]) -> str:
    """``VLM``, ``offline``, ``fallback (closest)``... : the decision's ``source`` field, else inferred."""
    src = str(rec.get("source") or "")
    if src:
        if src.startswith("fallback:"):
            why = f": {rec['error']}" if rec.get("error") else ""
            return f"fallback ({src.split(':', 1)[1]}{why})"
        return "VLM" if src == "vlm" else src
    used = str(rec.get("backend") or "")  # logs written before decisions carried their source
    fallback = [r for r in recoveries if r.get("used") not in (None, "re-ask")]
    if fallback or (used == "closest" and episode_backend not in ("closest", "")):
        return f"fallback ({used or 'closest'})"
    if used in ("openai", "vlm") or "gpt" in used:
        return "VLM"
    return used or episode_backend or "?"


class _TrueDistance:
    """True shortest-path metres to the goal door on the plan's free space (evaluation only)."""

    def __init__(self, world: str, goal: str | None, resolution: float = 0.25) -> None:
        import numpy as np
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        from reasonnav.sim.directory import StaffDirectory
        from reasonnav.sim.floorplan import load_floorplan
        from reasonnav.sim.layout import free_space, room_door_outside

        plan = load_floorplan(world)
        room = None
        for number in (goal, StaffDirectory(plan).lookup(goal) if goal else None):
            if not number:
                continue
            try:
                floor, room = plan.room(str(number))
                break
            except KeyError:
                continue
        if room is None:
            raise KeyError(f"goal {goal!r} is not a room of {world}")
        self.level = floor.level
        mask, origin = free_space(plan, floor.level, resolution=resolution)
        self.mask, self.origin, self.res = mask, origin, resolution
        gx, gy, _ = room_door_outside(room, plan.wall_thickness)
        h, w = mask.shape
        idx = np.arange(h * w).reshape(h, w)
        rows, cols, wts = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):  # 8-connected, each undirected edge once
            c_lo, c_hi = max(0, -dc), w - max(0, dc)
            a, b = mask[0:h - dr, c_lo:c_hi], mask[dr:h, c_lo + dc:c_hi + dc]
            both = a & b
            rows.append(idx[0:h - dr, c_lo:c_hi][both])
            cols.append(idx[dr:h, c_lo + dc:c_hi + dc][both])
            wts.append(np.full(int(both.sum()), math.hypot(dr, dc) * resolution))
        r, c, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
        graph = coo_matrix((np.concatenate([wt, wt]), (np.concatenate([r, c]), np.concatenate([c, r]))),
                           shape=(h * w, h * w)).tocsr()
        src = self._cell(gx, gy)
        self.dist = np.full(h * w, np.inf) if src is None else dijkstra(graph, indices=src)

    def _cell(self, x: float, y: float, radius: float = 1.5) -> int | None:
        import numpy as np

        h, w = self.mask.shape
        r0 = int((y - self.origin[1]) / self.res)
        c0 = int((x - self.origin[0]) / self.res)
        k = int(radius / self.res)
        best, best_d = None, math.inf
        for r in range(max(0, r0 - k), min(h, r0 + k + 1)):
            for c in range(max(0, c0 - k), min(w, c0 + k + 1)):
                if self.mask[r, c]:
                    d = (r - r0) ** 2 + (c - c0) ** 2
                    if d < best_d:
                        best, best_d = r * w + c, d
        return None if best is None else int(np.int64(best))

    def __call__(self, x: float, y: float) -> float | None:
        cell = self._cell(x, y)
        if cell is None:
            return None
        d = float(self.dist[cell])
        return d if math.isfinite(d) else None


@lru_cache(maxsize=8)
def _judge(world: str, goal: str | None) -> _TrueDistance:
    """One distance field per (world, goal): a suite page judges many episodes of the same task."""
    return _TrueDistance(world, goal)


def analyse(records: list[dict[str, Any]], world: str | None = None) -> tuple[list[DecisionView], str]:
    """The decisions of a log with their source, outcome, what they read and a ground-truth verdict.

    Args:
        records: the JSONL records.
        world: the floor plan to judge decisions against (None: the log's ``episode_start`` world).

    Returns:
        (decisions, note): ``note`` says why decisions were not judged ("" when they were).
    """
    start = next((r for r in records if r.get("kind") == "episode_start"), {})
    backend = str(start.get("backend") or "")
    views: list[DecisionView] = []
    pending_recoveries: list[dict[str, Any]] = []
    poses = [r for r in records if r.get("kind") == "pose" and r.get("x") is not None]
    floors = {}
    current = None
    for r in records:
        kind = r.get("kind")
        if kind == "recovery" and str(r.get("leaf") or "").startswith("Choose"):
            pending_recoveries.append(r)
        elif kind == "decision":
            current = DecisionView(n=int(r.get("n", len(views))), t=float(r.get("t", 0.0)), record=r,
                                   source=_source(r, backend, pending_recoveries), recoveries=pending_recoveries)
            pending_recoveries = []
            near = min(poses, key=lambda p: abs(float(p["t"]) - current.t), default=None)  # type: ignore[union-attr]
            if near is not None:
                current.robot_xy = (float(near["x"]), float(near["y"]))
                floors[current.n] = near.get("floor")
            views.append(current)
        elif kind == "attach" and current is not None:
            current.read.append(r)
        elif kind == "skill" and current is not None and current.outcome is None:
            current.outcome = r
    note = ""
    judge = None
    try:
        goal = str(start.get("goal_room") or start.get("goal") or "")
        for r in records:  # a person may have told the room later
            if r.get("kind") == "goal_update" and r.get("goal_room"):
                goal = str(r["goal_room"])
        judge = _judge(str(world or start.get("world") or ""), goal or None)
    except Exception as exc:  # a real robot's log or a plan that is gone: the page is still written
        note = f"decisions not judged against ground truth: {type(exc).__name__}: {exc}"
    for v in views:
        ok = v.outcome is None or bool(v.outcome.get("success"))
        if not ok:
            v.flags.append(f"its skill failed ({v.outcome.get('reason') or 'no reason given'})")  # type: ignore[union-attr]
        if v.source.startswith("fallback"):
            v.flags.append("the backend's answer was not used (fallback)")
        if judge is None or v.robot_xy is None:
            continue
        if floors.get(v.n) is not None and int(floors[v.n]) != judge.level:
            continue
        pos = v.record.get("position") or []
        if len(pos) >= 2:
            v.d_robot = judge(*v.robot_xy)
            v.d_choice = judge(float(pos[0]), float(pos[1]))
            if v.d_robot is not None and v.d_choice is not None and v.d_choice > v.d_robot + AWAY_MARGIN_M:
                v.flags.insert(0, f"leads away from the goal: {v.d_choice:.0f} m from it by the true path, the robot "
                                  f"was {v.d_robot:.0f} m")
    return views, note


def _rel(path: str | None, run_dir: Path) -> str | None:
    """A picture's path relative to the page (the run folder may have moved: fall back to its name)."""
    if not path:
        return None
    p = Path(path)
    for cand in (p, run_dir / p, run_dir / "decisions" / p.name):
        if cand.is_file():
            try:
                return os.path.relpath(cand.resolve(), run_dir.resolve())
            except ValueError:
                return str(cand)
    return None


def _svg_paths(records: list[dict[str, Any]], width: int = 560, height: int = 380) -> str:
    """An SVG plot of the estimated path (blue) and the true path (grey), with start and end marked."""
    est = [(float(r["x"]), float(r["y"])) for r in records if r.get("kind") == "pose" and r.get("x") is not None]
    tru = [(float(r["truth"][0]), float(r["truth"][1])) for r in records if r.get("kind") == "pose" and r.get("truth")]
    pts = est + tru
    if len(pts) < 2:
        return "<p>no path recorded</p>"
    x0, x1 = min(p[0] for p in pts), max(p[0] for p in pts)
    y0, y1 = min(p[1] for p in pts), max(p[1] for p in pts)
    span = max(x1 - x0, y1 - y0, 1.0)
    s = min((width - 40) / span, (height - 40) / span)

    def xy(p: tuple[float, float]) -> str:
        return f"{20 + (p[0] - x0) * s:.1f},{height - 20 - (p[1] - y0) * s:.1f}"

    def line(ps: list[tuple[float, float]], color: str, dash: str = "") -> str:
        if len(ps) < 2:
            return ""
        extra = f' stroke-dasharray="{dash}"' if dash else ""
        return f'<polyline fill="none" stroke="{color}" stroke-width="2"{extra} points="{" ".join(map(xy, ps))}"/>'

    sx, sy = xy(est[0]).split(",")
    ex, ey = xy(est[-1]).split(",")
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" role="img" '
            f'aria-label="path plot" style="background:#fafafa;border:1px solid #ddd">'
            f'{line(tru, "#999", "5,4")}{line(est, "#1a73e8")}'
            f'<circle cx="{sx}" cy="{sy}" r="5" fill="#137333"/><circle cx="{ex}" cy="{ey}" r="5" fill="#b3261e"/>'
            f'<text x="10" y="14" font-size="12">blue: estimated path, grey dashed: true path; green start, red end; '
            f'{span:.0f} m across</text></svg>')


def _read_text(rec: dict[str, Any]) -> str:
    if "label" in rec:
        return f"door label <b>{_esc(rec['label'])}</b> (confidence {_esc(rec.get('confidence', '?'))})"
    if "note" in rec:
        return f"note: {_esc(rec['note'])}"
    if "directions" in rec or "rows" in rec:
        rows = rec.get("directions") or {}
        parts = [f"{_esc(d)}: {_esc('; '.join(v))}" for d, v in rows.items() if v]
        return "sign rows: " + (" | ".join(parts) if parts else "<i>nothing legible</i>")
    return _esc(json.dumps({k: v for k, v in rec.items() if k not in ("t", "kind")})[:300])


def _table(rows: list[list[str]], head: list[str]) -> str:
    h = "".join(f"<th>{_esc(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def _causes(run_dir: Path, records: list[dict[str, Any]], start: dict[str, Any], end: dict[str, Any]) -> list[str]:
    result = run_dir / "result.json"
    if result.is_file():
        try:
            return list(json.loads(result.read_text(encoding="utf-8")).get("causes") or [])
        except (OSError, json.JSONDecodeError):
            pass
    if end.get("success") or not start.get("world"):
        return []
    try:
        from reasonnav.evaluation import Task, classify_failure

        st = start.get("start") or None
        task = Task(id="run", world=str(start["world"]), goal=str(start.get("goal") or ""),
                    start={"floor": start.get("floor", 0), **st} if isinstance(st, dict) else None)
        return classify_failure(run_dir / "episode.jsonl", str(start["world"]), task)
    except Exception:  # a real robot's run has no plan to compare with
        return []


def write_report(run_dir: str | Path, out: str | Path | None = None, world: str | None = None) -> Path:
    """Write the episode page of ``run_dir`` (default ``run_dir/report.html``).

    Args:
        run_dir: an episode folder (``episode.jsonl``, ``map_final.png``, ``decisions/``, maybe ``bag/``).
        out: the page to write; it must be inside ``run_dir`` so the relative picture links hold.
        world: the floor plan for the ground-truth verdicts (default: the log's world).

    Returns:
        The page's path.

    Raises:
        ReportError: no episode log in ``run_dir``.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ReportError(f"{run_dir}: no such folder")
    records = _read_records(run_dir)
    page = Path(out) if out is not None else run_dir / "report.html"
    start = next((r for r in records if r.get("kind") == "episode_start"), {})
    end = next((r for r in reversed(records) if r.get("kind") == "episode_end"), {})
    views, note = analyse(records, world)
    success = bool(end.get("success"))
    reason = end.get("failure_reason") or ("" if end else "the log has no episode_end (the run was interrupted)")
    causes = _causes(run_dir, records, start, end)
    first_wrong = next((v for v in views if v.flags), None)
    recording = next((r for r in reversed(records) if r.get("kind") == "recording"), None)

    out_parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>reasonnav episode "
                 f"{_esc(start.get('world', ''))} goal {_esc(start.get('goal', ''))}</title>"
                 f"<style>{CSS}</style></head><body>"]
    verdict = "<span class='ok'>SUCCESS</span>" if success else f"<span class='fail'>FAILURE</span> ({_esc(reason)})"
    out_parts.append(f"<h1>Episode: {_esc(start.get('world', '?'))}, goal {_esc(start.get('goal', '?'))} — "
                     f"{verdict}</h1>")
    facts = [
        ["ablation", _esc(start.get("ablation", ""))], ["backend", _esc(start.get("backend", ""))],
        ["seed", _esc(start.get("seed", ""))], ["duration", f"{float(end.get('duration', 0) or 0):.1f} s"],
        ["distance", f"{float(end.get('distance', 0) or 0):.1f} m"],
        ["decisions", _esc(end.get("decisions", len(views)))],
        ["backend calls", _esc(end.get("vlm_calls", ""))],
        ["failure cause", _esc(", ".join(causes)) if causes else ("-" if success else _esc(reason))],
    ]
    n_fallback = sum(1 for v in views if v.source.startswith("fallback"))
    n_recov = sum(1 for r in records if r.get("kind") in ("recovery", "retry"))
    n_moved = sum(1 for r in records if r.get("kind") == "approach_moved")
    facts.append(["recoveries / fallbacks", f"{n_recov} recovery records, {n_fallback} decision(s) by fallback, "
                  f"{n_moved} approach pose(s) moved to seen free space"])
    if recording:
        bag = recording.get("bag")
        errs = recording.get("errors") or []
        facts.append(["ROS 2 bag", (f"<a href='bag/'>bag/</a> ({_esc(recording.get('messages'))} messages, "
                                    f"{_esc(recording.get('cpu_s'))} s CPU)" if bag else "not kept (episode succeeded)")
                      + (f" <span class='fail'>{len(errs)} recording error(s): {_esc('; '.join(errs))}</span>"
                         if errs else "")])
    out_parts.append(_table(facts, ["", ""]))
    if not success:
        if first_wrong is not None:
            out_parts.append(f"<p class='warn'><b>First wrong decision: <a href='#decision-{first_wrong.n}'>decision "
                             f"{first_wrong.n}</a></b> at t={first_wrong.t:.1f} s, "
                             f"{_esc(first_wrong.record.get('landmark'))}: {_esc('; '.join(first_wrong.flags))}.</p>")
        else:
            out_parts.append("<p class='warn'>No decision is flagged as wrong (none led away from the goal by the "
                             "true path or failed its skill); look at what was read and the failure cause.</p>")
    if note:
        out_parts.append(f"<p><i>{_esc(note)}</i></p>")

    out_parts.append("<h2>Final map and path</h2><div style='display:flex;gap:1em;flex-wrap:wrap'>")
    final = _rel(str(run_dir / "map_final.png"), run_dir)
    if final:
        out_parts.append(f"<figure id='final-map'><img src='{_esc(final)}' width='560' alt='final map'>"
                         "<figcaption>The robot's own map at the end, its path and the numbered landmarks."
                         "</figcaption></figure>")
    out_parts.append(f"<figure id='path-plot'>{_svg_paths(records)}<figcaption>Estimated (odometry/SLAM) and true "
                     "path, map frame, North up.</figcaption></figure></div>")

    out_parts.append(f"<h2>Decision timeline ({len(views)})</h2><p>Flagged decisions (red) led away from the goal by "
                     f"more than {AWAY_MARGIN_M:.0f} m of true path, were made by the fallback, or their skill failed."
                     "</p>")
    for v in views:
        r = v.record
        img = _rel(r.get("image"), run_dir)
        tag = "vlm" if v.source == "VLM" else ("fallback" if v.source.startswith("fallback") else "offline")
        pos = r.get("position") or []
        where = f"({float(pos[0]):.1f}, {float(pos[1]):.1f})" if len(pos) >= 2 else ""
        dist = ""
        if v.d_robot is not None and v.d_choice is not None:
            dist = f"<br>true path to goal: robot {v.d_robot:.0f} m, chosen landmark {v.d_choice:.0f} m"
        outcome = ""
        if v.outcome is not None:
            ok = v.outcome.get("success")
            outcome = (f"<br>skill {_esc(v.outcome.get('skill'))}: " +
                       ("<span class='ok'>succeeded</span>" if ok else
                        f"<span class='fail'>failed</span> {_esc(v.outcome.get('reason', ''))}"))
        read = "".join(f"<li>t={float(a.get('t', 0)):.1f} s {_esc(a.get('landmark'))}: {_read_text(a)}</li>"
                       for a in v.read)
        rec_text = "".join(f"<li>recovery: {_esc(x.get('problem'))} → {_esc(x.get('used'))}</li>" for x in v.recoveries)
        flags = "".join(f"<li class='fail'>{_esc(f)}</li>" for f in v.flags)
        pic = (f"<figure><img src='{_esc(img)}' alt='decision {v.n} map'><figcaption>what the decider saw"
               "</figcaption></figure>" if img else "<p><i>no map picture (this ablation sends none)</i></p>")
        out_parts.append(
            f"<div class='card{' flag' if v.flags else ''}' id='decision-{v.n}'>{pic}<div>"
            f"<b>Decision {v.n}</b> at t={v.t:.1f} s — chose [{_esc(r.get('index'))}] "
            f"<b>{_esc(r.get('landmark'))}</b> ({_esc(r.get('category'))}) {where} "
            f"<span class='tag {tag}'>{_esc(v.source)}</span>{dist}{outcome}"
            f"<pre>{_esc(r.get('reasoning', ''))}</pre><ul>{flags}{rec_text}{read}</ul></div></div>")

    reads = [r for r in records if r.get("kind") == "attach"]
    out_parts.append(f"<h2>What was read ({len(reads)})</h2>")
    out_parts.append(_table([[f"{float(r.get('t', 0)):.1f}", _esc(r.get("landmark")), _read_text(r)] for r in reads],
                            ["t (s)", "landmark", "read"]) if reads else "<p>nothing</p>")
    talk = [r for r in records if r.get("kind") == "dialogue"]
    if talk:
        out_parts.append("<h2>Dialogue</h2>" + _table(
            [[f"{float(r.get('t', 0)):.1f}", _esc(r.get("speaker")), _esc(r.get("text") or "(no answer)")]
             for r in talk], ["t (s)", "who", "said"]))
    problems = [r for r in records
                if r.get("kind") in ("recovery", "retry", "error", "leaf_failure", "approach_moved")]
    out_parts.append(f"<h2>Recoveries and errors ({len(problems)})</h2>")
    out_parts.append(_table([[f"{float(r.get('t', 0)):.1f}", _esc(r.get("kind")),
                              _esc(r.get("leaf") or r.get("subtree") or ""),
                              _esc(r.get("problem") or r.get("error") or r.get("reason")
                                   or (f"{r.get('failed')} failed" if r.get("kind") == "retry" else ""))
                              + (f" → {_esc(r.get('used') or r.get('recovery'))}"
                                 if r.get("used") or r.get("recovery") else "")] for r in problems],
                            ["t (s)", "kind", "leaf", "what"]) if problems else "<p>none</p>")
    out_parts.append("<p style='color:#777;font-size:.85em'>Written by <code>reasonnav report</code> from "
                     "episode.jsonl.</p></body></html>")
    page.write_text("\n".join(out_parts), encoding="utf-8")
    return page


def write_suite_report(records: list[Any], out_dir: str | Path) -> Path:
    """The suite page ``out_dir/index.html``: tables, plots, one row per episode linking its page.

    Each episode's page is (re)written when its folder holds a log.

    Args:
        records: :class:`reasonnav.evaluation.EpisodeRecord` objects.
        out_dir: the bench results folder.
    """
    from reasonnav.evaluation import FAILURE_COLUMNS, MAIN_COLUMNS, failure_table, summarise

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    def table(rows: list[dict[str, Any]], cols: list[tuple[str, str, str]]) -> str:
        return _table([[_esc(format(r.get(k, ""), f) if f and isinstance(r.get(k), int | float) else r.get(k, ""))
                        for k, _, f in cols] for r in rows], [h for _, h, _ in cols])

    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>reasonnav suite "
             f"{_esc(records[0].suite if records else '')}</title><style>{CSS}</style></head><body>",
             f"<h1>Suite {_esc(records[0].suite if records else '')}: {len(records)} episodes</h1>",
             "<h2>Navigation results</h2>", table(summarise(records), MAIN_COLUMNS),
             "<h2>Failure causes (top 3 per failed episode)</h2>", table(failure_table(records), FAILURE_COLUMNS)]
    figs = []
    if (out_dir / "success_rate.png").is_file():
        figs.append("<figure><img src='success_rate.png' width='480' alt='success rate'>"
                    "<figcaption>Success rate per ablation</figcaption></figure>")
    for r in dict.fromkeys(r.task for r in records):
        if (out_dir / "trajectories" / f"{r}.png").is_file():
            figs.append(f"<figure><img src='trajectories/{_esc(r)}.png' width='360' alt='task {_esc(r)}'>"
                        f"<figcaption>task {_esc(r)}</figcaption></figure>")
    if figs:
        parts.append("<h2>Plots</h2><div style='display:flex;flex-wrap:wrap;gap:1em'>" + "".join(figs) + "</div>")
    rows = []
    for r in records:
        ep = Path(r.log_path).parent if Path(r.log_path).parent.is_dir() else out_dir / r.ablation / r.task
        link = "-"
        if (ep / "episode.jsonl").is_file():
            try:
                page = write_report(ep)
                link = f"<a href='{_esc(os.path.relpath(page, out_dir))}'>report</a>"
            except Exception as exc:  # one unreadable log must not lose the suite page; it shows why
                link = f"<span class='fail'>no report: {_esc(exc)}</span>"
        if (ep / "bag").is_dir():
            link += f" · <a href='{_esc(os.path.relpath(ep / 'bag', out_dir))}/'>bag</a>"
        verdict = "<span class='ok'>ok</span>" if r.success else "<span class='fail'>FAIL</span>"
        rows.append([_esc(r.ablation), _esc(r.task), verdict, f"{r.duration:.1f}", f"{r.distance:.1f}",
                     _esc(r.failure_reason), _esc(", ".join(r.causes)), link])
    parts.append("<h2>Episodes</h2>" + _table(rows, ["ablation", "task", "result", "duration (s)", "distance (m)",
                                                    "failure", "causes", "page"]))
    parts.append("</body></html>")
    page = out_dir / "index.html"
    page.write_text("\n".join(parts), encoding="utf-8")
    return page


# -- headless browser check ------------------------------------------------------------------
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run")


def find_chromium() -> str | None:
    """Debian's ``chromium`` (or ``chromium-browser``, ``google-chrome``) on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def browser_check(page: str | Path, screenshot: str | Path | None = None, timeout: float = 60.0,
                  width: int = 1200) -> dict[str, Any]:
    """Load ``page`` in headless Chromium and report what a reader would see.

    Chromium runs with a fresh profile and :data:`CHROMIUM_FLAGS`, its DevTools endpoint on
    loopback; the page is loaded from ``file://``.

    Returns:
        ``console_errors`` (console errors, uncaught exceptions, failed loads), ``images`` (src,
        loaded, naturalWidth), ``broken_images``, ``figures`` (figure elements holding a loaded
        image or an SVG), ``title``, ``text_length``, and ``screenshot`` (path) when asked.

    Raises:
        ReportError: no Chromium, or it did not start or load the page in ``timeout`` seconds.
    """
    from websockets.sync.client import connect

    exe = find_chromium()
    if exe is None:
        raise ReportError("no chromium on PATH: install Debian's chromium (make browser)")
    page = Path(page).resolve()
    if not page.is_file():
        raise ReportError(f"{page}: no such page")
    profile = tempfile.mkdtemp(prefix="reasonnav-chromium-")
    proc = subprocess.Popen([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--remote-debugging-address=127.0.0.1",
                             "--remote-debugging-port=0", "--remote-allow-origins=*", f"--window-size={width},900",
                             "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + timeout
        port_file = Path(profile) / "DevToolsActivePort"
        while not port_file.is_file() or len(port_file.read_text().splitlines()) < 2:
            if proc.poll() is not None or time.monotonic() > deadline:
                err = (proc.stderr.read() if proc.stderr and proc.poll() is not None else "")[-300:]
                raise ReportError(f"chromium did not start its DevTools endpoint: {err.strip() or 'timeout'}")
            time.sleep(0.1)
        port = int(port_file.read_text().splitlines()[0])
        import urllib.request

        targets = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10).read())
        ws_url = next(t["webSocketDebuggerUrl"] for t in targets if t.get("type") == "page")
        errors: list[str] = []
        with connect(ws_url, max_size=64 * 2**20, open_timeout=timeout) as ws:
            msg_id = 0

            def send(method: str, **params: Any) -> dict[str, Any]:
                nonlocal msg_id
                msg_id += 1
                ws.send(json.dumps({"id": msg_id, "method": method, "params": params}))
                want = msg_id
                while True:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        raise ReportError(f"chromium: no answer to {method} in {timeout:.0f} s")
                    ev = json.loads(ws.recv(timeout=left))
                    _collect(ev, errors)
                    if ev.get("id") == want:
                        if "error" in ev:
                            raise ReportError(f"chromium: {method}: {ev['error']}")
                        return dict(ev.get("result", {}))
                    if ev.get("method") == "Page.loadEventFired":
                        state["loaded"] = True

            state = {"loaded": False}
            for m in ("Page.enable", "Runtime.enable", "Log.enable"):
                send(m)
            send("Page.navigate", url=page.as_uri())
            while not state["loaded"]:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise ReportError(f"chromium: {page} did not finish loading in {timeout:.0f} s")
                ev = json.loads(ws.recv(timeout=left))
                _collect(ev, errors)
                if ev.get("method") == "Page.loadEventFired":
                    state["loaded"] = True
            probe = ("JSON.stringify({title: document.title, text: document.body.innerText.length, "
                     "images: [...document.images].map(i => ({src: i.getAttribute('src'), loaded: i.complete && "
                     "i.naturalWidth > 0, width: i.naturalWidth})), figures: [...document.querySelectorAll('figure')]"
                     ".filter(f => [...f.querySelectorAll('img')].some(i => i.complete && i.naturalWidth > 0) || "
                     "f.querySelector('svg')).length})")
            res = send("Runtime.evaluate", expression=probe, returnByValue=True)
            info = json.loads(res["result"]["value"])
            out: dict[str, Any] = {"title": info["title"], "text_length": info["text"], "images": info["images"],
                                   "broken_images": [i["src"] for i in info["images"] if not i["loaded"]],
                                   "figures": info["figures"], "console_errors": errors}
            if screenshot is not None:
                h = send("Runtime.evaluate", expression="document.documentElement.scrollHeight",
                         returnByValue=True)["result"]["value"]
                send("Emulation.setDeviceMetricsOverride", width=width, height=int(min(h, 6000)),
                     deviceScaleFactor=1, mobile=False)
                shot = send("Page.captureScreenshot", format="png", captureBeyondViewport=True)
                Path(screenshot).write_bytes(base64.b64decode(shot["data"]))
                out["screenshot"] = str(screenshot)
            try:
                send("Browser.close")
            except Exception:  # the browser may close the socket before it answers
                pass
        return out
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        shutil.rmtree(profile, ignore_errors=True)


def _collect(ev: dict[str, Any], errors: list[str]) -> None:
    """Console errors, uncaught exceptions and failed loads out of a DevTools event."""
    method = ev.get("method")
    p = ev.get("params", {})
    if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
        errors.append("console: " + " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
    elif method == "Runtime.exceptionThrown":
        errors.append("exception: " + str(p.get("exceptionDetails", {}).get("text", "")))
    elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
        e = p["entry"]
        errors.append(f"log: {e.get('text', '')} {e.get('url', '')}".strip())


def main(argv: list[str] | None = None) -> int:
    """``reasonnav report RUN_DIR``: write the page; ``--check`` loads it in headless Chromium."""
    p = argparse.ArgumentParser(prog="reasonnav report",
                                description="Write one static HTML page for an episode folder: final map and path, "
                                "decision timeline (map picture, landmark, reasoning, source), what was read, failure "
                                "cause and the first wrong decision.")
    p.add_argument("run_dir", help="an episode folder (reasonnav run --out DIR, or a bench episode folder)")
    p.add_argument("--world", help="floor plan to judge decisions against (default: the log's world)")
    p.add_argument("--check", action="store_true", help="load the page in headless Chromium and report console "
                   "errors and broken images (exit 1 when there are any)")
    p.add_argument("--screenshot", help="with --check: write a PNG screenshot of the page here")
    args = p.parse_args(argv)
    page = write_report(args.run_dir, world=args.world)
    print(f"report: {page}")
    if args.check or args.screenshot:
        res = browser_check(page, screenshot=args.screenshot)
        print(f"chromium: {len(res['images'])} images ({len(res['broken_images'])} broken), {res['figures']} figures, "
              f"{len(res['console_errors'])} console errors")
        for e in res["console_errors"] + [f"broken image: {b}" for b in res["broken_images"]]:
            print(f"  {e}")
        if res.get("screenshot"):
            print(f"screenshot: {res['screenshot']}")
        return 1 if res["console_errors"] or res["broken_images"] else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
