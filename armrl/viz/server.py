"""The Meshcat server of a live viewer, listening on the loopback interface only.

Meshcat's own server (``meshcat.servers.zmqserver``) binds its ZeroMQ socket to 127.0.0.1 but
its web server to every address (``app.listen(port)`` takes none). This module runs the same
bridge with the web server's ``listen`` given ``address="127.0.0.1"``: ``python -m
armrl.viz.server`` prints ``zmq_url=…`` and ``web_url=…`` as Meshcat's does, and exits when
the process that started it is gone (a parent killed without a chance to stop it).
"""

from __future__ import annotations

import os
import sys

HOST = "127.0.0.1"
PARENT_CHECK_MS = 500  # [ms] between checks that the starting process still runs


def _bridge():
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """Meshcat's bridge, its web server listening on :data:`HOST` only."""

        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
            return app

    return LoopbackBridge(host=HOST)


def main() -> None:
    """Serve until terminated, or until the parent process exits."""
    parent = os.getppid()
    bridge = _bridge()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    quiet = os.open(os.devnull, os.O_WRONLY)  # the starter stops reading: nothing more goes there
    os.dup2(quiet, sys.stdout.fileno())

    def orphaned() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()
        else:
            bridge.ioloop.call_later(PARENT_CHECK_MS * 1e-3, orphaned)

    orphaned()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    sys.exit(0)


if __name__ == "__main__":
    main()
