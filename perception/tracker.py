"""Greedy multi-object tracker that feeds the landmark memory bank (paper appendix).

Source: the paper's appendix "Object Detection Details": "For each incoming frame, the filtered
detections are greedily matched with existing objects based on center distance and aggregated if
the distance is within 1m. Only the objects with 3 or more detections within the last 20 frames
are added to the memory bank." Matching is per category; a confirmed track keeps its landmark id
and updates the landmark's position, normal and approach pose on later hits.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from reasonnav.perception.filters import Observation, approach_pose
from reasonnav.perception.landmarks import Landmark, MemoryBank, move_with


@dataclass
class TrackerConfig:
    """Tracker settings (paper appendix defaults).

    Attributes:
        match_radius: metres; an observation joins a track whose centre is closer (paper: 1 m).
        min_hits: detections needed to enter the memory bank (paper: 3).
        window: frames those hits must fall within (paper: last 20 frames).
        window_s: when set, the hits must instead fall within this many seconds (frame stamps on
            the robot clock) before the newest frame, so the window spans the same time whatever
            the stream's rate and whichever frames the stream leaf skipped (the paper's 20 frames at
            15 FPS are 1.33 s; :func:`reasonnav.realism.tune_tracker` sets it in the paper preset).
        max_weight: the running mean weighs a new hit at least 1/max_weight, so a track follows
            a slowly moving person instead of freezing.
        approach_distance: metres in front of the object for the approach pose, per category;
            categories missing here keep the observation's approach distance.
        door_plane_merge: a door observation also joins a door track lying on the same door plane:
            within ``door_opening`` of the track's centre along the plane, ``door_plane_depth`` across
            it, normals parallel or opposite (seen from the corridor or from inside the room), so a
            door is one landmark however often and from whichever side it is seen.
        door_opening: metres along the door plane (half a door's width plus the observations' spread).
        door_plane_depth: metres across the plane (wall thickness, and depth seen through the opening).
        door_normal_cos: least |cos| between the track's and the observation's normals.
    """

    match_radius: float = 1.0
    min_hits: int = 3
    window: int = 20
    window_s: float | None = None
    max_weight: int = 30
    approach_distance: dict[str, float] = field(default_factory=dict)
    door_plane_merge: bool = False
    door_opening: float = 0.8
    door_plane_depth: float = 1.5
    door_normal_cos: float = 0.7


@dataclass
class Track:
    """One object being tracked.

    Attributes:
        category: landmark category.
        label: detector label.
        position: running mean (x, y, z), metres.
        normal: running mean of the unit normal (x, y); its angle is the normal yaw.
        size: running mean (width, height), metres.
        hit_frames: frame indices of recent hits (only the last ``window`` matter).
        hits: all hits ever.
        confidence: best detector score seen.
        approach_distance: metres, from the first observation's approach pose.
        landmark_id: memory-bank id once confirmed.
        last_stamp: robot-clock time of the last hit.
        source_ids: simulator body ids seen (evaluation only).
    """

    category: str
    label: str
    position: np.ndarray
    normal: np.ndarray
    size: np.ndarray
    hit_frames: deque[int]
    hit_stamps: deque[float] = field(default_factory=deque)
    hits: int = 1
    confidence: float = 0.0
    approach_distance: float = 1.2
    landmark_id: str | None = None
    last_stamp: float = 0.0
    source_ids: dict[int, int] = field(default_factory=dict)

    @property
    def normal_yaw(self) -> float:
        """Map-frame yaw of the mean normal, radians."""
        return math.atan2(float(self.normal[1]), float(self.normal[0]))

    def recent_hits(self, frame_index: int, window: int) -> int:
        """Hits within the last ``window`` frames up to ``frame_index``."""
        return sum(1 for f in self.hit_frames if f > frame_index - window)

    def recent_hits_s(self, now: float, window_s: float) -> int:
        """Hits stamped within the last ``window_s`` seconds up to ``now`` (robot clock)."""
        return sum(1 for s in self.hit_stamps if s > now - window_s - 1e-6)


class Tracker:
    """Matches observations to tracks and writes confirmed tracks to a :class:`MemoryBank`."""

    def __init__(self, bank: MemoryBank, config: TrackerConfig | None = None) -> None:
        self.bank = bank
        self.config = config or TrackerConfig()
        self.tracks: list[Track] = []
        self.frame_index = -1
        self.floor: int | None = None
        self.now: float | None = None  # newest frame stamp seen (robot clock), for window_s

    def reset(self) -> None:
        """Forget every track (the bank is left alone)."""
        self.tracks = []
        self.floor = None

    def _approach_distance(self, obs: Observation) -> float:
        if obs.category in self.config.approach_distance:
            return self.config.approach_distance[obs.category]
        if obs.approach is not None:
            return math.hypot(obs.approach.x - obs.position[0], obs.approach.y - obs.position[1])
        return 1.2

    def _drop_orphans(self) -> None:
        """Drop confirmed tracks whose landmark left the bank (removed, or the bank was reset)."""
        keep = []
        for t in self.tracks:
            if t.landmark_id is not None:
                try:
                    self.bank.get(t.landmark_id)
                except KeyError:
                    continue
            keep.append(t)
        self.tracks = keep

    def update(self, observations: list[Observation], floor: int = 0, stamp: float | None = None) -> list[Landmark]:
        """Process one frame's observations (call once per frame, also with none).

        Args:
            observations: this frame's filtered observations.
            floor: the building floor; a change of floor clears the tracks.
            stamp: the frame's time, robot-clock seconds (default: the newest observation's stamp,
                else the last one seen); only ``window_s`` uses it.

        Returns:
            Landmarks created or updated in the bank by this frame.
        """
        cfg = self.config
        self.frame_index += 1
        fi = self.frame_index
        if stamp is None and observations:
            stamp = max(o.stamp for o in observations)
        if stamp is not None:
            self.now = stamp if self.now is None else max(self.now, stamp)
        if self.floor is not None and floor != self.floor:
            self.tracks = []
        self.floor = floor
        self._drop_orphans()
        self._follow_anchors()
        if cfg.window_s is not None:  # forget stale tentative tracks before they can absorb a new sighting
            self.tracks = [t for t in self.tracks if t.landmark_id is not None or self._recent(t, fi) > 0]

        # Greedy matching: all (observation, track) pairs of one category within the radius,
        # closest first, each used once.
        pairs: list[tuple[float, int, int]] = []
        for oi, obs in enumerate(observations):
            p = np.asarray(obs.position)
            for ti, t in enumerate(self.tracks):
                if t.category != obs.category:
                    continue
                d = float(np.linalg.norm(t.position[:2] - p[:2]))
                if d <= cfg.match_radius:
                    pairs.append((d, oi, ti))
                elif cfg.door_plane_merge and t.category == "door" and self._on_door_plane(t, obs):
                    pairs.append((d, oi, ti))
        pairs.sort()
        used_o: set[int] = set()
        used_t: set[int] = set()
        touched: list[Track] = []
        for _, oi, ti in pairs:
            if oi in used_o or ti in used_t:
                continue
            used_o.add(oi)
            used_t.add(ti)
            self._aggregate(self.tracks[ti], observations[oi], fi)
            touched.append(self.tracks[ti])
        for oi, obs in enumerate(observations):
            if oi not in used_o:
                t = self._new_track(obs, fi)
                self.tracks.append(t)
                touched.append(t)

        changed = []
        for t in touched:
            if t.landmark_id is None and self._recent(t, fi) >= cfg.min_hits:
                lm = Landmark(id=self.bank.new_id(t.category), category=t.category, position=(0.0, 0.0, 0.0),
                              floor=floor)
                t.landmark_id = lm.id
                self._write(t, lm)
                self.bank.upsert(lm)
                changed.append(lm)
            elif t.landmark_id is not None:
                lm = self.bank.get(t.landmark_id)
                self._write(t, lm)
                changed.append(lm)
        # Unconfirmed tracks with no hit in the window are forgotten.
        self.tracks = [t for t in self.tracks if t.landmark_id is not None or self._recent(t, fi) > 0]
        return changed

    def _recent(self, t: Track, fi: int) -> int:
        """Hits of ``t`` inside the hit window: the last ``window_s`` seconds when set, else ``window`` frames."""
        if self.config.window_s is not None and self.now is not None:
            return t.recent_hits_s(self.now, self.config.window_s)
        return t.recent_hits(fi, self.config.window)

    def _on_door_plane(self, t: Track, obs: Observation) -> bool:
        """Whether a door observation lies in a door track's opening (either side of its plane)."""
        cfg = self.config
        n = t.normal / max(float(np.linalg.norm(t.normal)), 1e-9)
        v = np.asarray(obs.position[:2], dtype=float) - t.position[:2]
        along = abs(float(v @ np.array([-n[1], n[0]])))
        across = abs(float(v @ n))
        cos = abs(math.cos(obs.normal_yaw) * n[0] + math.sin(obs.normal_yaw) * n[1])
        return along <= cfg.door_opening and across <= cfg.door_plane_depth and cos >= cfg.door_normal_cos

    def _follow_anchors(self) -> None:
        """Move confirmed tracks with their landmarks when SLAM re-placed them (``bank.reanchor``)."""
        if getattr(self.bank, "anchor_source", None) is None:
            return
        moved = self.bank.reanchor()
        if not moved:
            return
        for t in self.tracks:
            if t.landmark_id in moved:
                old, new = moved[t.landmark_id]
                t.position[:2] = move_with(old, new, (float(t.position[0]), float(t.position[1])))
                c, s = math.cos(new.yaw - old.yaw), math.sin(new.yaw - old.yaw)
                t.normal = np.array([c * t.normal[0] - s * t.normal[1], s * t.normal[0] + c * t.normal[1]])

    def _new_track(self, obs: Observation, fi: int) -> Track:
        t = Track(
            category=obs.category,
            label=obs.label,
            position=np.asarray(obs.position, dtype=float),
            normal=np.array([math.cos(obs.normal_yaw), math.sin(obs.normal_yaw)]),
            size=np.asarray(obs.size, dtype=float),
            hit_frames=deque([fi], maxlen=max(self.config.window, self.config.min_hits)),
            hit_stamps=deque([obs.stamp], maxlen=max(self.config.window, self.config.min_hits)),
            confidence=obs.confidence,
            approach_distance=self._approach_distance(obs),
            last_stamp=obs.stamp,
        )
        if obs.source_id is not None:
            t.source_ids[obs.source_id] = 1
        return t

    def _aggregate(self, t: Track, obs: Observation, fi: int) -> None:
        t.hits += 1
        w = 1.0 / min(t.hits, self.config.max_weight)
        t.position = (1.0 - w) * t.position + w * np.asarray(obs.position, dtype=float)
        n = np.array([math.cos(obs.normal_yaw), math.sin(obs.normal_yaw)])
        if t.category == "door" and self.config.door_plane_merge and float(n @ t.normal) < 0.0:
            n = -n  # seen from the other side: the same plane, the track keeps the side it was first seen from
        t.normal = (1.0 - w) * t.normal + w * n
        if np.linalg.norm(t.normal) < 1e-6:
            t.normal = n
        t.size = (1.0 - w) * t.size + w * np.asarray(obs.size, dtype=float)
        t.hit_frames.append(fi)
        t.hit_stamps.append(obs.stamp)
        t.confidence = max(t.confidence, obs.confidence)
        t.last_stamp = obs.stamp
        if obs.source_id is not None:
            t.source_ids[obs.source_id] = t.source_ids.get(obs.source_id, 0) + 1

    def _write(self, t: Track, lm: Landmark) -> None:
        yaw = t.normal_yaw
        pos = (float(t.position[0]), float(t.position[1]), float(t.position[2]))
        lm.position = pos
        lm.normal = yaw
        lm.approach = approach_pose(pos, yaw, t.approach_distance)
        lm.hits = t.hits
        lm.last_seen = t.last_stamp
        lm.size = (float(t.size[0]), float(t.size[1]))

    def track_for(self, landmark_id: str) -> Track | None:
        """The track behind a landmark id, if it is tracked here."""
        for t in self.tracks:
            if t.landmark_id == landmark_id:
                return t
        return None
