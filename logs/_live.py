"""The live view: the recorder's channels served over the Foxglove WebSocket protocol.

``foxglove-sdk`` runs the server (in its own Rust threads); each :class:`ChannelSpec` the
recorder writes becomes a Foxglove channel with the same topic, encoding and schema, so the
Foxglove app connected to ``ws://127.0.0.1:PORT`` shows the drill as it happens, exactly as it
will show the file afterwards. The server binds to 127.0.0.1 only.
"""

from __future__ import annotations

import threading
from typing import Any

from logs._recorder import ChannelSpec

DEFAULT_FOXGLOVE_PORT = 8765


class FoxgloveLive:
    """A Foxglove WebSocket server fed with recorder messages. A context manager.

    ``port=0`` picks a free port; :attr:`port` tells which.
    """

    def __init__(self, *, port: int = DEFAULT_FOXGLOVE_PORT, name: str = "fireline") -> None:
        import foxglove

        self._foxglove = foxglove
        self._context = foxglove.Context()
        self._server = foxglove.start_server(
            name=name, host="127.0.0.1", port=port, context=self._context
        )
        self._channels: dict[ChannelSpec, Any] = {}
        self._lock = threading.Lock()
        self._closed = False

    @property
    def port(self) -> int:
        return int(self._server.port)

    def send(self, spec: ChannelSpec, data: bytes, *, log_time_ns: int) -> None:
        with self._lock:
            if self._closed:
                return
            channel = self._channels.get(spec)
            if channel is None:
                schema = None
                if spec.schema_encoding:
                    schema = self._foxglove.Schema(
                        name=spec.schema_name, encoding=spec.schema_encoding, data=spec.schema_data
                    )
                channel = self._foxglove.Channel(
                    spec.topic,
                    schema=schema,
                    message_encoding=spec.message_encoding,
                    context=self._context,
                    metadata=dict(spec.metadata),
                )
                self._channels[spec] = channel
            channel.log(data, log_time=log_time_ns)

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            for channel in self._channels.values():
                channel.close()
            self._server.stop()

    def __enter__(self) -> FoxgloveLive:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
