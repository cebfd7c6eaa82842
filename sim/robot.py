"""The simulated robot: a kinematic holonomic base with a 2D lidar and a pan-tilt RGB-D camera.

:class:`SimRobot` implements :class:`reasonnav.robot.Robot` on a :class:`reasonnav.sim.world.SimWorld`.
Nothing here reads wall time: the clock advances only in :meth:`SimRobot.spin_once`, in steps of
``SimConfig.step`` seconds. Each step integrates the base command (from the
:class:`~reasonnav.navigation.navigator.Navigator`, or a raw :meth:`SimRobot.drive` command), limited in
speed and acceleration and checked for collisions against the world (pybullet closest points between
the robot's cylinder and the walls, doors, people and elevator doors of its floor: a motion that would
penetrate slides along what the base touches, as a round base brushing a jamb does, and when even
that penetrates it is not made and the base stops); then the world (people, elevators) advances, and the lidar and
the camera fire at their rates. The lidar scans feed the robot's own occupancy mapper;
:meth:`SimRobot.occupancy` returns that map, and navigation plans on it.

Conventions: ``pose()`` is the robot's own estimate (the map frame is the odometry frame at start):
raw odometry, which drifts with configurable noise (``SimConfig.odometry_noise`` presets), or with
``SimConfig.slam`` the SLAM estimate (:mod:`reasonnav.navigation.slam`: scan matching, a keyframe pose
graph with loop closures; the map is then SLAM's, rebuilt from corrected keyframes when a loop closes);
``odometry_pose()`` is always raw odometry, ``truth_pose()`` the simulator's truth (evaluation only).
The camera head pans counter-clockwise for positive pan and looks up for positive tilt (radians,
relative to the base); frames carry ``world_T_cam`` in the optical convention (x right, y down,
z forward) in the map frame with z the height above the floor.

People: :meth:`SimRobot.say` addresses the present person nearest in front of the camera within
``address_range`` (or a person inside the same elevator car); after the robot has finished speaking
the person thinks for ``reply_delay`` seconds and answers (``People.answer``); the transcript is
ready when they finish speaking. Inside an elevator car, saying a floor number ("floor 4", "press 4")
has the person inside (or, with ``elevator_helper``, an assumed rider) press that floor's button.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from reasonnav.sim.floorplan import FloorPlan, Start
from reasonnav.sim.world import SimWorld
from reasonnav.types import CameraFrame, LaserScan, NavState, NavStatus, OccupancyGrid, Pose2D, wrap_angle


class SimRobotError(ValueError):
    """Bad input to the simulated robot (unknown button, start in a wall, bad time step...)."""


@dataclass
class SimConfig:
    """Simulated robot settings (defaults: the paper's AgileX Ranger Mini + RealSense D455 setup).

    Attributes:
        step: physics/control step, seconds.
        camera_width: detection-stream width, pixels (160x120 by default: the detector sees the same
            objects as at 320x240 for a quarter of the render cost, ``reasonnav bench perception
            --stream``; labels and signs are read from the full-resolution frame).
        camera_height: detection-stream height, pixels.
        camera_rate: detection-stream rate, Hz (0 disables the stream; on-demand frames still work).
        full_width: on-demand full-resolution frame width, pixels (same field of view).
        full_height: on-demand full-resolution frame height, pixels.
        hfov: horizontal field of view, radians (D455 colour: about 69 deg).
        camera_z: camera height above the floor, metres.
        camera_forward: camera ahead of the base centre, metres.
        near: render near plane, metres.
        far: render far plane, metres (depth beyond is inf).
        pan_rate: rad/s.
        tilt_rate: rad/s.
        pan_limit: +- radians (170 deg).
        tilt_limit: +- radians (45 deg).
        lidar_rays: rays per scan over 360 deg.
        lidar_rate: Hz.
        lidar_range: metres.
        lidar_z: lidar height above the floor, metres.
        lidar_noise: range noise standard deviation, metres.
        max_speed: m/s.
        max_accel: m/s^2.
        max_yaw_rate: rad/s.
        max_yaw_accel: rad/s^2.
        radius: robot footprint radius, metres.
        body_height: collision cylinder height, metres.
        odom_trans_noise: odometry translation error std per metre travelled.
        odom_rot_noise: odometry heading error std (rad) per radian turned.
        odom_drift_noise: odometry heading error std (rad) per metre travelled.
        odom_slip_rate: wheel-slip events per metre travelled (0: none); in a slip step the wheels
            turn more than the base moves, so odometry over-counts that step's translation.
        odom_slip_frac: a slip step's odometry over-count, uniform in [0, odom_slip_frac] of its motion.
        odometry_noise: a named preset of the ``odom_*`` fields (:data:`ODOMETRY_PRESETS`: "default"
            is the values above, "harsh" four times the drift, three times the rest, plus wheel slip);
            a preset overrides those fields. None keeps the fields as given.
        slam: estimate the pose and map with the robot's own SLAM
            (:class:`reasonnav.navigation.slam.Slam2D`: scan matching, keyframe pose graph, loop
            closures) instead of raw odometry.
        speech_rate: words per second, robot and people.
        reply_delay: seconds a person thinks before answering.
        address_range: metres within which the robot can talk to someone in front.
        address_half_angle: radians either side of the camera axis that count as in front.
        press_range: metres from a call panel within which ``press("call")`` works.
        elevator_helper: assume a rider inside each car presses the floor the robot says.
        map_bounds: fixed mapper bounds (x0, y0, x1, y1) metres; None lets the map grow.
        map_rate: Hz at which the occupancy grid is republished from the mapper (slam_toolbox's
            /map updates at about 1-2 Hz); scans are integrated at the lidar rate regardless.
        reuse_frames: re-use the last rendered pixels when nothing in the scene moved and the camera
            pose, floor and size are exactly the same (bit-identical frames, counted in
            :attr:`SimRobot.render_stats`); likewise the lidar's ray cast when the robot and every
            body are where they were (range noise is drawn afresh; ``scans_cast`` / ``scans_reused``).
        depth_noise: apply the RealSense-like depth error model (:mod:`reasonnav.sim.depth_noise`)
            to every frame, re-used ones included (fresh noise each frame; the ``paper`` realism).
        people_style: how people answer: ``exact`` (routes with distances) or ``paper`` (relative,
            partial, spoken answers, wanderers and passers-by; see ``reasonnav.sim.npc.People``).
    """

    step: float = 0.05
    camera_width: int = 160
    camera_height: int = 120
    camera_rate: float = 5.0
    full_width: int = 960
    full_height: int = 720
    hfov: float = math.radians(69.0)
    camera_z: float = 1.45
    camera_forward: float = 0.10
    near: float = 0.05
    far: float = 40.0
    pan_rate: float = 2.0
    tilt_rate: float = 2.0
    pan_limit: float = math.radians(170.0)
    tilt_limit: float = math.radians(45.0)
    lidar_rays: int = 360
    lidar_rate: float = 10.0
    lidar_range: float = 12.0
    lidar_z: float = 0.3
    lidar_noise: float = 0.005
    max_speed: float = 0.7
    max_accel: float = 1.0
    max_yaw_rate: float = 1.2
    max_yaw_accel: float = 2.5
    radius: float = 0.3
    body_height: float = 1.2
    odom_trans_noise: float = 0.005
    odom_rot_noise: float = 0.005
    odom_drift_noise: float = 0.001
    odom_slip_rate: float = 0.0
    odom_slip_frac: float = 0.0
    odometry_noise: str | None = None
    slam: bool = False
    speech_rate: float = 2.5
    reply_delay: float = 1.0
    address_range: float = 2.5
    address_half_angle: float = math.radians(50.0)
    press_range: float = 1.5
    elevator_helper: bool = True
    map_bounds: tuple[float, float, float, float] | None = None
    map_rate: float = 2.0
    reuse_frames: bool = True
    depth_noise: bool = False
    people_style: str = "exact"

    def __post_init__(self) -> None:
        if self.odometry_noise is not None and self.odometry_noise in ODOMETRY_PRESETS:
            for name, value in ODOMETRY_PRESETS[self.odometry_noise].items():
                setattr(self, name, value)

    def validate(self) -> None:
        """Raise :class:`SimRobotError` naming the first bad field."""
        if self.odometry_noise is not None and self.odometry_noise not in ODOMETRY_PRESETS:
            raise SimRobotError(f"SimConfig.odometry_noise: unknown preset {self.odometry_noise!r} "
                                f"(presets: {', '.join(ODOMETRY_PRESETS)})")
        for name in ("odom_trans_noise", "odom_rot_noise", "odom_drift_noise", "odom_slip_rate", "odom_slip_frac"):
            if not getattr(self, name) >= 0:
                raise SimRobotError(f"SimConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        positive = ["step", "camera_width", "camera_height", "full_width", "full_height", "hfov", "near", "far",
                    "pan_rate", "tilt_rate", "lidar_rays", "lidar_rate", "lidar_range", "max_speed", "max_accel",
                    "max_yaw_rate", "max_yaw_accel", "radius", "body_height", "speech_rate", "map_rate"]
        for name in positive:
            if not getattr(self, name) > 0:
                raise SimRobotError(f"SimConfig.{name} must be > 0, got {getattr(self, name)!r}")
        if self.people_style not in ("exact", "paper"):
            raise SimRobotError(f"SimConfig.people_style must be 'exact' or 'paper', got {self.people_style!r}")
        if self.camera_rate < 0:
            raise SimRobotError(f"SimConfig.camera_rate must be >= 0, got {self.camera_rate}")
        if not self.hfov < math.pi:
            raise SimRobotError(f"SimConfig.hfov must be < pi rad, got {self.hfov}")


#: Named odometry noise models (``SimConfig.odometry_noise``, ``reasonnav run --odometry-noise``).
#: "default" is today's model; "harsh" has four times its heading drift per metre, three times its
#: translation and turn noise, and wheel slip (0.2 slip steps per metre, each over-counting its motion by
#: up to 30 %).
ODOMETRY_PRESETS: dict[str, dict[str, float]] = {
    "default": {"odom_trans_noise": 0.005, "odom_rot_noise": 0.005, "odom_drift_noise": 0.001,
                "odom_slip_rate": 0.0, "odom_slip_frac": 0.0},
    "harsh": {"odom_trans_noise": 0.015, "odom_rot_noise": 0.015, "odom_drift_noise": 0.004,
              "odom_slip_rate": 0.2, "odom_slip_frac": 0.3},
}


@dataclass
class _Speech:
    text: str
    start: float
    end: float
    addressee: str | None
    answer: str | None = None
    answer_ready: float | None = None


@dataclass
class _Dialogue:
    t: float
    speaker: str
    text: str
    to: str | None = None
    extra: dict = field(default_factory=dict)


#: Fields of a ``rayTestBatch`` hit: body unique id and hit fraction.
_FIRST, _THIRD = operator.itemgetter(0), operator.itemgetter(2)
_FLOOR_RE = re.compile(r"\b(?:floor|level|press|button|storey|story)\s*(?:number\s*)?(-?\d+)\b", re.IGNORECASE)
_ORDINAL_RE = re.compile(r"\b(\d+)(?:st|nd|rd|th)\s+floor\b", re.IGNORECASE)


def spoken_floor(text: str) -> int | None:
    """The floor number in an utterance ("floor 4", "press 4", "the 4th floor"), or None."""
    m = _FLOOR_RE.search(text) or _ORDINAL_RE.search(text)
    return int(m.group(1)) if m else None


class SimRobot:
    """A simulated robot in a pybullet building (see the module docstring).

    Attributes:
        plan: the floor plan.
        config: settings.
        world: the pybullet world (sim-only: never for the agent).
        people: the NPC model (``reasonnav.sim.npc.People``).
        elevators: the elevator model (``reasonnav.sim.elevator.ElevatorBank``).
        mapper: the robot's own occupancy mapper.
        navigator: the path planner/follower on the robot's own map.
        dialogue: transcript of everything said, as dicts ``t, speaker, text, to``.
        distance_travelled: metres driven (truth, sim-only).
    """

    def __init__(self, plan: FloorPlan, config: SimConfig | None = None, seed: int = 0, start: Start | None = None,
                 task_goal: str | None = None, world: SimWorld | None = None) -> None:
        """Create the robot (and the world, people and elevators when not given).

        Args:
            plan: the floor plan.
            config: settings; defaults when None.
            seed: seeds odometry and lidar noise and the people's answers.
            start: start pose (floor plan units: degrees); the plan's start when None.
            task_goal: what people answer to "How can I help you?" (passed to ``People``).
            world: an existing world of the same plan to drive in.
        """
        from reasonnav.navigation.mapping import MappingConfig, OccupancyMapper
        from reasonnav.sim.elevator import ElevatorBank
        from reasonnav.sim.npc import People

        self.plan = plan
        self.config = config or SimConfig()
        self.config.validate()
        self._rng = np.random.default_rng(seed)
        self._depth_rng = np.random.default_rng([seed, 13])  # own stream: the easy preset's draws stay as they were
        self.world = world if world is not None else SimWorld(plan)
        if self.world.people is None:
            self.world.attach(people=People(plan, seed=seed, task_goal=task_goal, style=self.config.people_style))
        if self.world.elevators is None and plan.elevators:
            self.world.attach(elevators=ElevatorBank(plan))
        self.people = self.world.people
        self.elevators = self.world.elevators
        self.client = self.world.client
        start = start or plan.start
        if start.floor not in self.world.levels:
            raise SimRobotError(
                f"start floor {start.floor} is not in world {plan.name!r} (floors: {self.world.levels})")
        if not self.world.is_free(start.x, start.y, start.floor, clearance=self.config.radius * 0.5):
            raise SimRobotError(f"start ({start.x}, {start.y}) on floor {start.floor} is not in free space")
        c = self.config
        self._level = start.floor
        self._truth = np.array([start.x, start.y, wrap_angle(math.radians(start.yaw))], dtype=float)
        self._odom = self._truth.copy()
        self._vel = np.zeros(3)  # body-frame vx, vy, wz of the last step
        self._drive: tuple[float, float, float] | None = None
        self._steps = 0
        self._pending = 0.0
        self._pan = 0.0
        self._tilt = 0.0
        self._pan_cmd = 0.0
        self._tilt_cmd = 0.0
        self._scan: LaserScan | None = None
        self._frame: CameraFrame | None = None
        self._full: CameraFrame | None = None
        self._next_lidar = 0.0
        self._next_camera = 0.0
        self._grid: OccupancyGrid | None = None
        self._grid_dirty = True
        self._speech: _Speech | None = None
        self._listen_until: float | None = None
        self._heard: str | None = None
        self.dialogue: list[dict] = []
        self.distance_travelled = 0.0
        self.blocked = False
        #: Frames rendered and re-used (stream and full resolution), and the renderer's CPU seconds.
        self.render_stats: dict[str, float] = {"rendered": 0, "reused": 0, "full_rendered": 0, "full_reused": 0,
                                               "scans_cast": 0, "scans_reused": 0}
        self._last_cast: tuple[tuple, np.ndarray, np.ndarray] | None = None
        self._last_render: dict[tuple[int, int], tuple[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=c.radius, height=c.body_height,
                                     physicsClientId=self.client)
        vis = self.world.visual_shape(p.GEOM_CYLINDER, radius=c.radius, length=c.body_height,
                                      rgbaColor=[0.15, 0.15, 0.18, 1.0])
        self.world.set_active_level(self._level)
        self.body = p.createMultiBody(0, col, vis, basePosition=self._body_pos(self._truth),
                                      physicsClientId=self.client)
        self.world.track_body(self.body, vis)
        self.mapper = OccupancyMapper(config=MappingConfig(max_range=c.lidar_range), bounds=c.map_bounds)
        #: The robot's own SLAM (``SimConfig.slam``), or None when the pose is raw odometry.
        self.slam: Any | None = None
        if c.slam:
            from reasonnav.navigation.slam import Slam2D, SlamConfig

            # The odometry's stated noise model, as a real base states it in its odometry covariance.
            self.slam = Slam2D(self.mapper, SlamConfig.for_odometry(
                c.odom_trans_noise, c.odom_rot_noise, c.odom_drift_noise, c.odom_slip_rate, c.odom_slip_frac))
        self.navigator: Any | None = None
        try:
            from reasonnav.navigation.navigator import NavConfig, Navigator

            self.navigator = Navigator(NavConfig())
        except ImportError:  # navigation package not installed/complete: raw drive() still works
            self.navigator = None
        if self._penetration(self._truth) < -0.01:
            raise SimRobotError(f"start ({start.x}, {start.y}) on floor {start.floor} collides with the world")
        self.world.update(0.0)
        self._sense(force=True)

    # -- time -------------------------------------------------------------------------------
    def clock(self) -> float:
        """Simulated seconds since the start."""
        return self._steps * self.config.step

    def spin_once(self, dt: float) -> None:
        """Advance the simulation by ``dt`` seconds in steps of ``config.step`` (remainders carry over)."""
        if not math.isfinite(dt) or dt < 0:
            raise SimRobotError(f"spin_once: dt must be a finite number >= 0, got {dt}")
        self._pending += dt
        n = int(math.floor(self._pending / self.config.step + 1e-9))
        self._pending -= n * self.config.step
        for _ in range(n):
            self._step()

    # -- state --------------------------------------------------------------------------------
    def pose(self) -> Pose2D:
        """The pose estimate in the map frame: SLAM's when enabled, else raw odometry."""
        odom = Pose2D(float(self._odom[0]), float(self._odom[1]), float(self._odom[2]))
        return odom if self.slam is None else self.slam.estimate(odom)

    def odometry_pose(self) -> Pose2D:
        """The raw odometry pose (map frame = odometry frame at start), whatever estimates the pose."""
        return Pose2D(float(self._odom[0]), float(self._odom[1]), float(self._odom[2]))

    def truth_pose(self) -> Pose2D:
        """True pose (sim-only, evaluation)."""
        return Pose2D(float(self._truth[0]), float(self._truth[1]), float(self._truth[2]))

    def floor(self) -> int:
        """The floor the robot is on."""
        return self._level

    def occupancy(self) -> OccupancyGrid:
        """The robot's own occupancy map, as last published (at ``map_rate``, on the robot's schedule).

        Publication happens in the sensing step, at the first scan ``1 / map_rate`` seconds after the
        last one, whoever reads the map and however often: reading it (the agent, a recorder, a
        live view) never changes what the agent sees later. Before the first publication of a map
        (start, a map reset) the mapper's grid of the moment is returned, not kept.
        """
        if self._grid is None:
            return self.mapper.grid(self.clock())
        return self._grid

    def _publish_map(self, now: float) -> None:
        """Publish the mapper's grid when ``1 / map_rate`` seconds have passed since the last one."""
        if self._grid is None or (self._grid_dirty and now - self._grid.stamp >= 1.0 / self.config.map_rate - 1e-9):
            self._grid = self.mapper.grid(now)
            self._grid_dirty = False

    def reset_map(self) -> None:
        """Forget the map (e.g. on a new floor); with SLAM, a new map and pose graph."""
        if self.slam is not None:
            self.slam.reset()
        else:
            self.mapper.reset()
        self._grid = None
        self._grid_dirty = True

    def scan(self) -> LaserScan | None:
        """The latest lidar scan."""
        return self._scan

    def camera_frame(self, full_resolution: bool = False) -> CameraFrame | None:
        """The latest stream frame, or a full-resolution frame rendered now."""
        if not full_resolution:
            return self._frame
        if self._full is None or self._full.stamp != self.clock():
            self._full = None  # let the old frame go before the new one is rendered (peak memory)
            self._full = self._render(self.config.full_width, self.config.full_height)
        return self._full

    # -- camera head --------------------------------------------------------------------------
    def set_pan_tilt(self, pan: float, tilt: float) -> None:
        """Command the head (radians; clamped to the limits)."""
        if not (math.isfinite(pan) and math.isfinite(tilt)):
            raise SimRobotError(f"set_pan_tilt: pan and tilt must be finite, got {pan}, {tilt}")
        c = self.config
        self._pan_cmd = float(np.clip(wrap_angle(pan) if abs(pan) > math.pi else pan, -c.pan_limit, c.pan_limit))
        self._tilt_cmd = float(np.clip(tilt, -c.tilt_limit, c.tilt_limit))

    def pan_tilt(self) -> tuple[float, float]:
        """Current (pan, tilt), radians."""
        return (self._pan, self._tilt)

    def pan_tilt_reached(self, tolerance: float = 0.02) -> bool:
        """Whether the head is within ``tolerance`` rad of the command."""
        return abs(self._pan - self._pan_cmd) <= tolerance and abs(self._tilt - self._tilt_cmd) <= tolerance

    # -- base ---------------------------------------------------------------------------------
    def _require_navigator(self) -> Any:
        if self.navigator is None:
            raise SimRobotError("navigation is unavailable: reasonnav.navigation.navigator could not be imported")
        return self.navigator

    def navigate_to(self, goal: Pose2D, tolerance: float = 0.3) -> None:
        """Start navigating to ``goal`` (map frame) on the robot's own map."""
        self._drive = None
        self._require_navigator().set_goal(goal, tolerance, self.clock())

    def rotate(self, angle: float) -> None:
        """Start an in-place turn by ``angle`` radians (CCW positive)."""
        self._drive = None
        self._require_navigator().rotate(angle, self.clock())

    def navigation_status(self) -> NavStatus:
        """Status of the current or last base motion."""
        if self.navigator is None:
            return NavStatus(NavState.IDLE)
        return self.navigator.status()

    def cancel(self) -> None:
        """Stop any base motion."""
        self._drive = None
        if self.navigator is not None:
            self.navigator.cancel()

    def drive(self, vx: float, vy: float, wz: float) -> None:
        """Sim-only teleop: hold a body-frame velocity command (m/s, m/s, rad/s) until cancel().

        Any navigation goal is cancelled. The command is still speed/acceleration limited and
        collision checked.
        """
        if self.navigator is not None:
            self.navigator.cancel()
        self._drive = (float(vx), float(vy), float(wz))

    # -- people and buttons -------------------------------------------------------------------
    def say(self, text: str) -> None:
        """Start saying ``text``; it lasts len(words) / speech_rate seconds."""
        now = self.clock()
        words = max(len(text.split()), 1)
        addressee = self._addressee()
        self._speech = _Speech(text, now, now + words / self.config.speech_rate, addressee)
        self._log("robot", text, addressee)
        eid = self._car_of_robot()
        level = spoken_floor(text)
        if eid is not None and level is not None and self.elevators is not None:
            spec = self.elevators.spec(eid)
            rider = addressee if addressee is not None and self._in_car(addressee, eid) else None
            if rider is not None or self.config.elevator_helper:
                if level in spec.floors:
                    self.elevators.request(eid, level, now)
                    self._speech.answer = f"Sure, floor {level}."
                else:
                    self._speech.answer = f"This elevator doesn't go to floor {level}."
                self._speech.addressee = rider or "elevator rider"

    def speaking(self) -> bool:
        """Whether the robot is still speaking."""
        return self._speech is not None and self.clock() < self._speech.end

    def listen(self, timeout: float) -> None:
        """Start listening for at most ``timeout`` seconds."""
        if not math.isfinite(timeout) or timeout < 0:
            raise SimRobotError(f"listen: timeout must be a finite number >= 0, got {timeout}")
        start = max(self.clock(), self._speech.end) if self._speech is not None else self.clock()
        self._listen_until = start + timeout
        self._heard = None

    def heard(self) -> str | None:
        """The reply once listening ended: text, "" for silence, None while still listening."""
        if self._heard is not None:
            return self._heard
        if self._listen_until is None:
            return ""
        now = self.clock()
        sp = self._speech
        if sp is not None and sp.answer_ready is not None and sp.answer_ready <= min(now, self._listen_until):
            if sp.addressee is not None and sp.addressee in self.world.npc_bodies and \
                    not self.world.npc_present(sp.addressee):
                self._heard = ""  # walked away before finishing
            else:
                self._heard = sp.answer or ""
            self._speech = None
            self._listen_until = None
            return self._heard
        if now >= self._listen_until:
            self._heard = ""
            self._listen_until = None
            return ""
        return None

    def press(self, target: str) -> bool:
        """Press ``"call"`` (nearest corridor panel within press_range) or ``"floor:N"`` (inside a car)."""
        if self.elevators is None:
            return False
        now = self.clock()
        x, y = float(self._truth[0]), float(self._truth[1])
        if target == "call":
            best: tuple[float, str] | None = None
            for (eid, lvl), door in self.world.elevator_doors.items():
                if lvl != self._level:
                    continue
                d = math.hypot(door.panel_xy[0] - x, door.panel_xy[1] - y)
                if d <= self.config.press_range and (best is None or d < best[0]):
                    best = (d, eid)
            if best is None:
                return False
            self.elevators.call(best[1], self._level, now)
            self._log("robot", "[pressed call button]", None, elevator=best[1])
            return True
        m = re.fullmatch(r"floor:(-?\d+)", target.strip())
        if m is None:
            raise SimRobotError(f"press: unknown button {target!r} (use 'call' or 'floor:N')")
        eid = self._car_of_robot()
        level = int(m.group(1))
        if eid is None or level not in self.elevators.spec(eid).floors:
            return False
        self.elevators.request(eid, level, now)
        self._log("robot", f"[pressed floor {level}]", None, elevator=eid)
        return True

    # -- internals ----------------------------------------------------------------------------
    def _log(self, speaker: str, text: str, to: str | None, **extra: Any) -> None:
        self.dialogue.append({"t": round(self.clock(), 3), "speaker": speaker, "text": text, "to": to, **extra})

    def _body_pos(self, state: np.ndarray) -> list[float]:
        return [float(state[0]), float(state[1]), self.world.floor_z(self._level) + self.config.body_height / 2 + 0.01]

    def _penetration(self, state: np.ndarray) -> float:
        """Smallest signed distance (metres, negative = penetrating) from the robot at ``state`` to obstacles."""
        pos = self._body_pos(state)
        p.resetBasePositionAndOrientation(self.body, pos, (0, 0, 0, 1), physicsClientId=self.client)
        r = self.config.radius + 0.05
        lo = [pos[0] - r, pos[1] - r, pos[2] - self.config.body_height / 2]
        hi = [pos[0] + r, pos[1] + r, pos[2] + self.config.body_height / 2]
        near = {b for b, _ in (p.getOverlappingObjects(lo, hi, physicsClientId=self.client) or [])}
        best = 1.0
        for body in self.world.obstacles.get(self._level, []):
            if body not in near:
                continue
            for pt in p.getClosestPoints(self.body, body, 0.0, physicsClientId=self.client):
                best = min(best, float(pt[8]))
        return best

    def _slide(self, dx: float, dy: float, margin: float = 0.02) -> tuple[float, float] | None:
        """The motion (dx, dy) less its part into whatever the robot touches now, or None."""
        p.resetBasePositionAndOrientation(self.body, self._body_pos(self._truth), (0, 0, 0, 1),
                                          physicsClientId=self.client)
        normals = []
        for body in self.world.obstacles.get(self._level, []):
            for pt in p.getClosestPoints(self.body, body, margin, physicsClientId=self.client):
                n = np.array(pt[7][:2], dtype=float)  # contact normal on the obstacle, towards the robot
                if float(np.linalg.norm(n)) > 1e-6:
                    normals.append(n / np.linalg.norm(n))
        if not normals:
            return None
        d = np.array([dx, dy], dtype=float)
        for n in normals:
            into = float(d @ n)
            if into < 0:
                d = d - into * n
        if float(np.linalg.norm(d)) < 1e-6:
            return None
        return float(d[0]), float(d[1])

    def _car_of_robot(self) -> str | None:
        if self.elevators is None:
            return None
        return self.elevators.car_at(self._level, float(self._truth[0]), float(self._truth[1]))

    def _in_car(self, npc_id: str, eid: str) -> bool:
        pose = self.world.npc_pose(npc_id)
        if pose is None or self.elevators is None:
            return False
        return self.elevators.car_at(pose[0], pose[1], pose[2]) == eid

    def _addressee(self) -> str | None:
        """The present person nearest in front of the camera within address range (or in our car)."""
        x, y, yaw = self._truth
        heading = yaw + self._pan
        car = self._car_of_robot()
        best: tuple[float, str] | None = None
        for nid in self.world.npc_bodies:
            pose = self.world.npc_pose(nid)
            if pose is None or pose[0] != self._level:
                continue
            d = math.hypot(pose[1] - x, pose[2] - y)
            bearing = abs(wrap_angle(math.atan2(pose[2] - y, pose[1] - x) - heading))
            in_front = d <= self.config.address_range and (d < 0.3 or bearing <= self.config.address_half_angle)
            if in_front or (car is not None and self._in_car(nid, car)):
                if best is None or d < best[0]:
                    best = (d, nid)
        return best[1] if best else None

    def _command(self, now: float) -> tuple[float, float, float]:
        if self._drive is not None:
            return self._drive
        nav = self.navigator
        if nav is None:
            return (0.0, 0.0, 0.0)
        if nav.status().state != NavState.ACTIVE:
            return (0.0, 0.0, 0.0)
        cmd = nav.update(self.pose(), self.occupancy(), now)
        return (float(cmd[0]), float(cmd[1]), float(cmd[2]))

    def _step(self) -> None:
        c = self.config
        dt = c.step
        now_before = self.clock()
        vx, vy, wz = self._command(now_before)
        # Velocity and acceleration limits.
        sp = math.hypot(vx, vy)
        if sp > c.max_speed:
            vx, vy = vx * c.max_speed / sp, vy * c.max_speed / sp
        wz = float(np.clip(wz, -c.max_yaw_rate, c.max_yaw_rate))
        dv = np.array([vx - self._vel[0], vy - self._vel[1]])
        dvn = float(np.linalg.norm(dv))
        if dvn > c.max_accel * dt:
            dv *= c.max_accel * dt / dvn
        vx, vy = self._vel[0] + dv[0], self._vel[1] + dv[1]
        wz = self._vel[2] + float(np.clip(wz - self._vel[2], -c.max_yaw_accel * dt, c.max_yaw_accel * dt))
        # Integrate (body frame -> map frame at the mid-step heading).
        yaw = self._truth[2]
        mid = yaw + wz * dt / 2
        dx = (vx * math.cos(mid) - vy * math.sin(mid)) * dt
        dy = (vx * math.sin(mid) + vy * math.cos(mid)) * dt
        new = np.array([self._truth[0] + dx, self._truth[1] + dy, wrap_angle(yaw + wz * dt)])
        self.blocked = False
        if abs(dx) + abs(dy) > 0:
            cur_pen = self._penetration(self._truth)
            new_pen = self._penetration(new)
            if new_pen < -1e-3 and new_pen < cur_pen - 1e-6:
                # Touching something: slide along it (drop the part of the motion into the contact),
                # as a round base brushing a door jamb does, instead of wedging there.
                slid = self._slide(dx, dy)
                if slid is not None:
                    cand = np.array([self._truth[0] + slid[0], self._truth[1] + slid[1], new[2]])
                    pen = self._penetration(cand)
                    if pen >= -1e-3 or pen >= cur_pen - 1e-6:
                        scale = math.hypot(*slid) / max(math.hypot(dx, dy), 1e-9)
                        dx, dy = slid
                        vx, vy = vx * scale, vy * scale
                        new = cand
                        new_pen = pen
            if new_pen < -1e-3 and new_pen < cur_pen - 1e-6:
                # Blocked: no translation, the base stops (rotation of a round base is always free).
                new = np.array([self._truth[0], self._truth[1], new[2]])
                vx = vy = 0.0
                dx = dy = 0.0
                self.blocked = True
                p.resetBasePositionAndOrientation(self.body, self._body_pos(new), (0, 0, 0, 1),
                                                  physicsClientId=self.client)
        dist = math.hypot(dx, dy)
        dyaw = wrap_angle(new[2] - yaw)
        self.distance_travelled += dist
        # Odometry: the true body-frame increment plus noise growing with the motion.
        if dist > 0 or dyaw != 0:
            bx = dx * math.cos(mid) + dy * math.sin(mid)
            by = -dx * math.sin(mid) + dy * math.cos(mid)
            n = self._rng.standard_normal(3)
            bx += n[0] * c.odom_trans_noise * dist
            by += n[1] * c.odom_trans_noise * dist
            dth = dyaw + n[2] * (c.odom_rot_noise * abs(dyaw) + c.odom_drift_noise * dist)
            if c.odom_slip_rate > 0 and dist > 0 and self._rng.random() < c.odom_slip_rate * dist:
                # Wheel slip: the wheels turned further than the base moved.
                over = 1.0 + self._rng.random() * c.odom_slip_frac
                bx, by = bx * over, by * over
            om = self._odom[2] + dth / 2
            self._odom = np.array([self._odom[0] + bx * math.cos(om) - by * math.sin(om),
                                   self._odom[1] + bx * math.sin(om) + by * math.cos(om),
                                   wrap_angle(self._odom[2] + dth)])
        self._truth = new
        self._vel = np.array([vx, vy, wz])
        # Camera head.
        self._pan += float(np.clip(self._pan_cmd - self._pan, -c.pan_rate * dt, c.pan_rate * dt))
        self._tilt += float(np.clip(self._tilt_cmd - self._tilt, -c.tilt_rate * dt, c.tilt_rate * dt))
        self._steps += 1
        now = self.clock()
        # World: people, elevators (with the door sensor seeing the robot), riding a car.
        if self.elevators is not None:
            for eid in self.elevators.ids:
                if self._level in self.elevators.spec(eid).floors:
                    self.elevators.hold(eid, self.elevators.in_doorway(eid, new[0], new[1]))
        self.world.update(now)
        self._ride_elevator()
        self._update_speech(now)
        self._sense()

    def _ride_elevator(self) -> None:
        eid = self._car_of_robot()
        if eid is None or self.elevators is None:
            return
        car = self.elevators.car(eid)
        if int(car.floor) != self._level and car.floor in self.world.levels:
            self._level = int(car.floor)
            self.world.set_active_level(self._level)
            p.resetBasePositionAndOrientation(self.body, self._body_pos(self._truth), (0, 0, 0, 1),
                                              physicsClientId=self.client)
            self._log("sim", f"[elevator {eid} arrived at floor {self._level}]", None)

    def _update_speech(self, now: float) -> None:
        sp = self._speech
        if sp is None or now < sp.end or sp.answer_ready is not None:
            return
        if sp.answer is None and sp.addressee is not None and self.people is not None and \
                self.world.npc_present(sp.addressee):
            sp.answer = self.people.answer(sp.addressee, sp.text, self.truth_pose(), self._level, now)
        if sp.answer:
            sp.answer_ready = now + self.config.reply_delay + len(sp.answer.split()) / self.config.speech_rate
            self._log(sp.addressee or "someone", sp.answer, "robot")
        else:
            sp.answer_ready = now

    def _sense(self, force: bool = False) -> None:
        c = self.config
        now = self.clock()
        eps = 1e-9
        if force or now + eps >= self._next_lidar:
            self._scan = self._lidar(now)
            if self.slam is not None:
                corrected = self.slam.update(self._scan, self.odometry_pose())
                self._scan = dataclasses.replace(self._scan, pose=corrected)
            else:
                self.mapper.integrate(self._scan)
            self._grid_dirty = True
            self._publish_map(now)
            self._next_lidar = now + 1.0 / c.lidar_rate
        if c.camera_rate > 0 and (force or now + eps >= self._next_camera):
            self._frame = self._render(c.camera_width, c.camera_height)
            self._next_camera = now + 1.0 / c.camera_rate

    def _lidar(self, now: float) -> LaserScan:
        c = self.config
        x, y, yaw = self._truth
        z = self.world.floor_z(self._level) + c.lidar_z
        inc = 2 * math.pi / c.lidar_rays
        angles = -math.pi + inc * np.arange(c.lidar_rays)
        dirs = np.stack([np.cos(yaw + angles), np.sin(yaw + angles)], axis=1)
        starts = np.column_stack([np.full(c.lidar_rays, x), np.full(c.lidar_rays, y), np.full(c.lidar_rays, z)])
        ends = starts.copy()
        ends[:, :2] += dirs * c.lidar_range
        # Like the camera: when the robot has not moved and no body has, the rays hit the same
        # points, so the last cast is exact (the range noise below is drawn afresh either way).
        key = (x, y, yaw, z, c.lidar_rays, c.lidar_range, self.world.scene_version, self._level)
        if c.reuse_frames and self._last_cast is not None and self._last_cast[0] == key:
            body, frac = self._last_cast[1], self._last_cast[2]
            self.render_stats["scans_reused"] += 1
        else:
            hits = p.rayTestBatch(starts, ends, physicsClientId=self.client)
            body = np.fromiter(map(_FIRST, hits), dtype=np.int64, count=len(hits))  # C loops, no generator
            frac = np.fromiter(map(_THIRD, hits), dtype=np.float64, count=len(hits))
            self._last_cast = (key, body, frac)
            self.render_stats["scans_cast"] += 1
        hit = (body >= 0) & (body != self.body)
        ranges = np.where(hit, frac * c.lidar_range, np.inf).astype(np.float32)
        if c.lidar_noise > 0:
            finite = np.isfinite(ranges)
            ranges[finite] += (self._rng.standard_normal(int(finite.sum())) * c.lidar_noise).astype(np.float32)
        return LaserScan(angle_min=-math.pi, angle_increment=inc, ranges=ranges, range_max=c.lidar_range,
                         pose=self.odometry_pose() if self.slam is not None else self.pose(), stamp=now)

    def _cam_pose(self, base: np.ndarray, z: float) -> np.ndarray:
        """Optical camera pose for a base (x, y, yaw) with the camera at height z."""
        c = self.config
        x, y, yaw = base
        cyaw = yaw + self._pan
        fwd = np.array([math.cos(cyaw) * math.cos(self._tilt), math.sin(cyaw) * math.cos(self._tilt),
                        math.sin(self._tilt)])
        right = np.array([math.sin(cyaw), -math.cos(cyaw), 0.0])
        down = np.cross(fwd, right)
        T = np.eye(4)
        T[:3, 0], T[:3, 1], T[:3, 2] = right, down, fwd
        T[:3, 3] = [x + c.camera_forward * math.cos(yaw), y + c.camera_forward * math.sin(yaw), z]
        return T

    def _render(self, width: int, height: int) -> CameraFrame:
        c = self.config
        T_truth = self._cam_pose(self._truth, self.world.floor_z(self._level) + c.camera_z)
        full = (width, height) != (c.camera_width, c.camera_height)
        # The pixels depend only on the camera pose and size and on where every body is: when none of
        # them changed (the robot waits, speaks or rides with its head still) the last frame is exact.
        body_pose = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        key = (T_truth.tobytes(), self.world.scene_version, self._level, body_pose)
        last = self._last_render.get((width, height))
        if c.reuse_frames and last is not None and last[0] == key:
            rgb, depth, seg = last[1]
            self.render_stats["full_reused" if full else "reused"] += 1
        else:
            # The old frame of this size is no use any more: free it (the cache's reference and this
            # function's) before rendering the new one (peak memory).
            self._last_render.pop((width, height), None)
            last = None
            rgb, depth, seg = self.world.render(T_truth, width, height, c.hfov, c.near, c.far)
            for a in (rgb, depth, seg):
                a.flags.writeable = False  # frames may be shared between re-uses: read-only
            self._last_render[(width, height)] = (key, (rgb, depth, seg))
            self.render_stats["full_rendered" if full else "rendered"] += 1
        if c.depth_noise:  # after the re-use decision: a re-used frame gets fresh noise
            from reasonnav.sim.depth_noise import noisy_depth

            depth = noisy_depth(depth, self._depth_rng)
        fx = (width / 2.0) / math.tan(c.hfov / 2.0)
        fy = fx
        intr = (fx, fy, (width - 1) / 2.0, (height - 1) / 2.0)
        est = np.array(self.pose().as_tuple())  # the robot's own estimate (SLAM or odometry), not the truth
        return CameraFrame(rgb=rgb, depth=depth, intrinsics=intr, world_T_cam=self._cam_pose(est, c.camera_z),
                           stamp=self.clock(), segmentation=seg, floor=self._level)

    def close(self) -> None:
        """Release the world's pybullet client."""
        self.world.close()
