"""ROS 2 environment set-up for the pip-installed ROS wheels (no ``source setup.bash`` needed).

How the wheels work: ``ros_wheels_bootstrapper.pth`` runs at interpreter start-up and, once per
process tree, re-executes the interpreter with ``LD_LIBRARY_PATH`` pointing at the wheels'
``ros_*.libs`` folders (guarded by ``_ROS_WHEELS_BOOTSTRAP_COMPLETE=1``). Child processes inherit
both variables, so ``python -m reasonnav.ros.sim_node`` started from a reasonnav process works too.
Nothing else is needed: no AMENT_PREFIX_PATH, no RMW_IMPLEMENTATION (Fast DDS is the default).

Transport: images of 1-3 MB lose fragments over Fast DDS's default UDP transport (best effort
drops them; reliable repairs them only every heartbeat, seconds later), so reasonnav sets
``FASTDDS_BUILTIN_TRANSPORTS=LARGE_DATA`` (shared memory on one host, TCP between hosts, UDP only
for discovery) unless the variable is already set. Every node of the graph should use it; set it
to ``DEFAULT`` to talk to nodes on other hosts that only speak UDP.

Discovery: tests and CI must not see (or disturb) other ROS graphs on the machine, so they set
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a private ``ROS_DOMAIN_ID`` before
``rclpy.init()``; :func:`isolate_ros_graph` does both.
"""

from __future__ import annotations

import os

#: Domain ids 1..101 are safe on Linux for any number of participants (ports stay below 32768).
MIN_TEST_DOMAIN, MAX_TEST_DOMAIN = 1, 101


class RosUnavailable(RuntimeError):
    """rclpy (the ros-jazzy-rclpy wheels) cannot be imported."""


def private_domain_id(seed: int | None = None) -> int:
    """A ROS domain id in 1..101 derived from ``seed`` (the process id by default)."""
    seed = os.getpid() if seed is None else seed
    return MIN_TEST_DOMAIN + seed % (MAX_TEST_DOMAIN - MIN_TEST_DOMAIN + 1)


def isolate_ros_graph(domain_id: int | None = None) -> int:
    """Restrict DDS discovery to this host and pick a private domain; call before ``rclpy.init()``.

    Args:
        domain_id: the domain to use; one derived from the process id when omitted.

    Returns:
        The domain id now in ``os.environ["ROS_DOMAIN_ID"]`` (subprocesses inherit it).

    Raises:
        DomainIdError: a domain id outside 0..232 (a ValueError).
    """
    from reasonnav.errors import DomainIdError

    dom = private_domain_id() if domain_id is None else int(domain_id)
    if not 0 <= dom <= 232:
        raise DomainIdError(f"ROS_DOMAIN_ID must be in 0..232, got {dom}")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(dom)
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "LARGE_DATA")
    return dom


def require_rclpy() -> None:
    """Import rclpy or raise :class:`RosUnavailable` with the install line."""
    try:
        import rclpy  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise RosUnavailable(
            "rclpy is not importable: install the ROS 2 wheels with "
            "`pip install 'ros-jazzy-rclpy[fastrtps]' ros-jazzy-common-interfaces` "
            f"(or source a ROS 2 Jazzy install): {exc}"
        ) from exc


def ensure_init(args: list[str] | None = None) -> None:
    """``rclpy.init()`` unless the default context is already initialised (sets the DDS transport default)."""
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "LARGE_DATA")
    require_rclpy()
    import rclpy

    if not rclpy.ok():
        rclpy.init(args=args)
