"""``reasonnav run --view``: serve an episode's streams live to Foxglove over its WebSocket protocol.

:class:`LiveView` is a recorder sink (:mod:`reasonnav.record`): it starts a foxglove-sdk WebSocket
server on loopback and advertises one channel per recorded topic with the same ``ros2msg``
schema and CDR bytes as the bag, so Foxglove shows the same panels live as it does for a bag
(layout: ``docs/foxglove_layout.json``). The server announces the robot clock (``Time``
capability), so a simulated episode's time, which starts at 0, drives Foxglove's clock.
"""

from __future__ import annotations

from typing import Any

from reasonnav.errors import UserError


class LiveViewError(UserError, RuntimeError):
    """The live server could not start (a port in use, an address that is not loopback)."""


LOOPBACK = ("127.0.0.1", "localhost", "::1")


class LiveView:
    """A foxglove-sdk WebSocket server carrying the recorder's topics.

    Args:
        port: TCP port (0: any free port; :attr:`port` tells which).
        host: address to bind; loopback only (a live view is for this machine; tunnel with ssh -L).
        name: the server name Foxglove shows.

    Raises:
        LiveViewError: the server cannot start, or ``host`` is not a loopback address.
    """

    def __init__(self, port: int = 8765, host: str = "127.0.0.1", name: str = "reasonnav") -> None:
        if host not in LOOPBACK:
            raise LiveViewError(f"--view serves on loopback only (127.0.0.1), not {host!r}; use ssh -L to watch "
                                "from another machine")
        import foxglove

        self._fg = foxglove
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=int(port), context=self._context,
                                                 capabilities=[foxglove.Capability.Time])
        except Exception as exc:  # the SDK raises its own error types; say what to do in one line
            raise LiveViewError(f"cannot start the Foxglove server on {host}:{port}: {exc} (is the port in use? "
                                "pass another with --view-port)") from exc
        self._channels: dict[str, Any] = {}
        self._last_time = -1
        self.host = host
        self.counts: dict[str, int] = {}

    @property
    def port(self) -> int:
        """The TCP port the server listens on."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """The address to open in Foxglove (Open connection -> Foxglove WebSocket)."""
        return f"ws://{self.host}:{self.port}"

    def add_topic(self, topic: str, msgtype: str, msgdef: str) -> None:
        """Advertise ``topic`` with its ``ros2msg`` schema (CDR messages)."""
        schema = self._fg.Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode("utf-8"))
        self._channels[topic] = self._fg.Channel(topic, schema=schema, message_encoding="cdr",
                                                 context=self._context)
        self.counts[topic] = 0

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        """Send one CDR message to every subscribed client (dropped for slow clients, never blocks)."""
        self._channels[topic].log(data, log_time=int(stamp_ns))
        self.counts[topic] += 1
        if stamp_ns > self._last_time:
            self._last_time = stamp_ns
            self._server.broadcast_time(int(stamp_ns))

    def close(self) -> None:
        """Stop the server (clients see the connection close)."""
        if self._server is not None:
            for ch in self._channels.values():
                ch.close()
            self._server.stop()
            self._server = None  # type: ignore[assignment]
