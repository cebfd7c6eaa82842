"""Typed configuration of the behaviour tree, with the paper's numbers as defaults."""

from __future__ import annotations

from dataclasses import dataclass, field

#: The paper's ablations (Sec. 4 and appendix Table "Additional Ablations").
ABLATIONS: tuple[str, ...] = ("full", "no-signs-people", "no-map-image", "no-json", "closest", "random")


class TreeConfigError(ValueError):
    """A tree configuration value is out of range or unknown."""


@dataclass
class TreeConfig:
    """Everything the leaves and skills are tuned by.

    Attributes:
        ablation: one of :data:`ABLATIONS`.
        goal: the task (room number or staff name); None asks the nearest person first (appendix).
        time_limit: episode limit, robot seconds (paper: 15 minutes).
        decision_latency: modelled seconds of robot time per backend call (None: measured latency).
        approach_tolerance: metres, goal tolerance of approach navigation.
        frontier_tolerance: metres, goal tolerance when driving to a frontier.
        door_standoff: metres in front of a door to stand while searching for its label.
        sign_standoff: metres in front of a sign to stop when approaching it.
        sign_read_distance: metres in front of a sign, facing it, to read it (bench vlm: rows read
            98 % right at 1.2 m, 84 % at 1.5 m).
        person_standoff: metres in front of a person to talk.
        elevator_standoff: metres in front of an elevator door to wait.
        closer_distance: metres in front of a label / sign for reading (paper: move closer).
        label_search_radius: metres; a room label this close to the door belongs to it.
        pan_pattern: (pan, tilt) radians the head sweeps while looking for a room label.
        dwell: robot seconds to hold each head pose so the tracker confirms detections.
        listen_timeout: robot seconds to wait for a reply (long directions take ~10 s to say).
        door_open_depth: metres; the centre depth above this means the elevator door is open.
        door_wait_timeout: robot seconds to wait for an elevator door.
        nav_retries: bounded retries of an approach (each after a recovery spin).
        scan_steps: in-place turns making up a 360-degree scan.
        frontier_refresh: robot seconds between frontier refreshes in the low-level stream.
        max_reasks: re-asks of the decider after an invalid / visited index before falling back.
    """

    ablation: str = "full"
    goal: str | None = None
    time_limit: float = 900.0
    decision_latency: float | None = 2.0
    approach_tolerance: float = 0.35
    frontier_tolerance: float = 0.6
    door_standoff: float = 1.6
    sign_standoff: float = 1.6
    sign_read_distance: float = 1.2
    person_standoff: float = 1.1
    elevator_standoff: float = 1.0
    closer_distance: float = 1.15
    label_search_radius: float = 1.6
    pan_pattern: list[tuple[float, float]] = field(
        default_factory=lambda: [
            (0.0, 0.1),
            (0.45, 0.1),
            (-0.45, 0.1),
            (0.8, 0.1),
            (-0.8, 0.1),
            (0.45, 0.3),
            (-0.45, 0.3),
        ]
    )
    dwell: float = 0.8
    listen_timeout: float = 20.0
    door_open_depth: float = 2.0
    door_wait_timeout: float = 90.0
    nav_retries: int = 2
    scan_steps: int = 4
    frontier_refresh: float = 1.0
    max_reasks: int = 1

    def __post_init__(self) -> None:
        if self.ablation not in ABLATIONS:
            raise TreeConfigError(f"unknown ablation {self.ablation!r}; choose one of {', '.join(ABLATIONS)}")
        if not self.time_limit > 0:
            raise TreeConfigError(f"time_limit must be > 0 s (got {self.time_limit})")
        if self.decision_latency is not None and self.decision_latency < 0:
            raise TreeConfigError(f"decision_latency must be >= 0 s or None (got {self.decision_latency})")
        if self.nav_retries < 0:
            raise TreeConfigError(f"nav_retries must be >= 0 (got {self.nav_retries})")

    @property
    def use_map_image(self) -> bool:
        """False in the No Map Image ablation."""
        return self.ablation != "no-map-image"

    @property
    def use_json(self) -> bool:
        """False in the No JSON ablation."""
        return self.ablation != "no-json"

    @property
    def hidden_categories(self) -> set[str]:
        """Categories kept out of the decider's view (No Signs/People ablation)."""
        return {"sign", "person"} if self.ablation == "no-signs-people" else set()

    @property
    def allow_visited(self) -> bool:
        """Whether a visited pick is executed as is (No JSON: the decider cannot know what it visited)."""
        return self.ablation == "no-json"
