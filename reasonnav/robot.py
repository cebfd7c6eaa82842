"""The one interface between the agent and the world.

Two implementations: :class:`reasonnav.sim.robot.SimRobot` (pybullet) and
:class:`reasonnav.ros.robot.RosRobot` (ROS 2). Leaves talk only to this protocol.

Every method returns at once. Long operations (``navigate_to``, ``rotate``, ``set_pan_tilt``,
``say``, ``listen``, ``press``) are started by one call and polled by another, so a behaviour
tree keeps ticking while the robot moves or talks.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from reasonnav.types import CameraFrame, LaserScan, NavStatus, OccupancyGrid, Pose2D


@runtime_checkable
class Robot(Protocol):
    """What a reasonnav agent needs from a robot, simulated or real."""

    # -- time -----------------------------------------------------------------------------
    def clock(self) -> float:
        """Robot time in seconds (simulated time in the simulator). Leaves never read wall time."""
        ...

    def spin_once(self, dt: float) -> None:
        """Advance the world by ``dt`` seconds (simulator) or process callbacks for ``dt`` (ROS)."""
        ...

    # -- state ----------------------------------------------------------------------------
    def pose(self) -> Pose2D:
        """The robot's localised pose in the map frame (odometry / SLAM estimate, not truth)."""
        ...

    def floor(self) -> int:
        """The building floor the robot believes it is on."""
        ...

    def occupancy(self) -> OccupancyGrid:
        """The map the robot built itself (slam_toolbox's /map on a real robot)."""
        ...

    def scan(self) -> LaserScan | None:
        """The latest 2D lidar scan, or None before the first one."""
        ...

    def camera_frame(self, full_resolution: bool = False) -> CameraFrame | None:
        """The latest pan-tilt RGB-D frame, or None before the first one.

        The detection stream uses the low-resolution stream (default). Reading leaves pass
        ``full_resolution=True`` for a frame fit for OCR (the simulator renders one on demand;
        a real camera returns its latest full-size frame).
        """
        ...

    # -- camera head ----------------------------------------------------------------------
    def set_pan_tilt(self, pan: float, tilt: float) -> None:
        """Start moving the camera head to (pan, tilt) radians relative to the base."""
        ...

    def pan_tilt(self) -> tuple[float, float]:
        """Current (pan, tilt) of the camera head in radians."""
        ...

    def pan_tilt_reached(self, tolerance: float = 0.02) -> bool:
        """Whether the head is within ``tolerance`` radians of its last command."""
        ...

    # -- base -----------------------------------------------------------------------------
    def navigate_to(self, goal: Pose2D, tolerance: float = 0.3) -> None:
        """Start navigating to ``goal`` on the robot's own map (Nav2's NavigateToPose)."""
        ...

    def rotate(self, angle: float) -> None:
        """Start an in-place turn by ``angle`` radians (positive is counter-clockwise)."""
        ...

    def navigation_status(self) -> NavStatus:
        """Poll the current or last base motion (navigate_to or rotate)."""
        ...

    def cancel(self) -> None:
        """Cancel the current base motion; the base stops."""
        ...

    # -- people and buttons ---------------------------------------------------------------
    def say(self, text: str) -> None:
        """Start saying ``text`` to whoever is in front of the robot."""
        ...

    def speaking(self) -> bool:
        """Whether speech started by :meth:`say` is still playing."""
        ...

    def listen(self, timeout: float) -> None:
        """Start listening for a reply for at most ``timeout`` seconds of robot time."""
        ...

    def heard(self) -> str | None:
        """The transcript of the reply once listening ended.

        Returns:
            The reply's text, "" for silence (nobody answered), or None while still listening.
        """
        ...

    def press(self, target: str) -> bool:
        """Press a button (``"call"`` on the nearest elevator panel, or ``"floor:N"`` inside a car).

        Returns:
            True if a reachable button was pressed.
        """
        ...
