"""Build the Dash app and serve it on a local address (loopback by default).

The server is werkzeug's threaded WSGI server (the one Flask and Dash run on), started
without Flask's development banner; :func:`serve` prints the address, serves until Ctrl-C
and then closes the socket cleanly.
"""

from __future__ import annotations

import ipaddress
import logging
import sys
import threading
from typing import TextIO

from ..design import ScissorDesign, resolve_design
from ..errors import MeraError

#: Largest request body the server reads (uploads are at most 256 kB of TOML).
MAX_REQUEST = 1024 * 1024


def create_app(design: str | ScissorDesign = "iros2019", scene: str | None = None):
    """The Dash app for a design (preset name, TOML path or object) and an arm scene."""
    from dash import Dash

    from . import arm_tab, callbacks
    from .form import MAX_SEGMENTS
    from .layout import INDEX, page

    d = resolve_design(design)
    if d.n > MAX_SEGMENTS:
        raise MeraError(f"--design: {d.n} segments is more than the app's {MAX_SEGMENTS} "
                        "(the mera CLI takes larger designs)")
    app = Dash(__name__, title="mera", update_title=None, serve_locally=True,
               suppress_callback_exceptions=False,
               index_string=INDEX)
    app.server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST
    context = arm_tab.load_context(scene, strict=scene is not None)
    app.layout = page(d, arm_tab.layout(context))
    callbacks.register(app)
    arm_tab.register(app, context)
    # Warm the cache (and the imports) for the first page while the browser loads it.
    from . import compute

    threading.Thread(target=_warm, args=(compute, d), daemon=True).start()
    return app


def _warm(compute, design) -> None:
    """Solve the first page's extension and build its figures once (plotly's first figure
    costs a few tenths of a second)."""
    from . import figures

    try:
        ext = compute.extension(design, (0.0, 0.0))
        figures.torque_figure(design, ext, (0.0, 0.0))
        figures.margins_figure(design, ext, (0.0, 0.0))
    except Exception:  # noqa: BLE001  (the page will report it)
        pass


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def make_server(app, host: str = "127.0.0.1", port: int = 8050):
    """A threaded WSGI server for the app, bound now (``port`` 0: a free port).

    The socket is bound here, so that a port in use is one ``MeraError`` line rather than
    werkzeug's own messages and exit.
    """
    import socket

    from werkzeug.serving import make_server as _make

    logging.getLogger("werkzeug").setLevel(logging.WARNING)  # no line per request
    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
        sock = socket.socket(family, socket.SOCK_STREAM)
    except (OSError, UnicodeError) as err:
        reason = getattr(err, "strerror", None) or err
        raise MeraError(f"--host: cannot use {host!r}: {reason}") from None
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(128)
    except OSError as err:
        sock.close()
        raise MeraError(f"cannot listen on {host}:{port}: {err.strerror or err}") from None
    sock.set_inheritable(True)
    try:
        server = _make(host, port, app.server, threaded=True, fd=sock.fileno())
    except (OSError, SystemExit, ValueError) as err:
        sock.close()
        raise MeraError(f"cannot listen on {host}:{port}: {err}") from None
    sock.detach()  # the server's socket object owns the descriptor now
    return server


def serve(app, host: str = "127.0.0.1", port: int = 8050, out: TextIO | None = None) -> None:
    """Serve until Ctrl-C (then return normally)."""
    out = out or sys.stdout
    server = make_server(app, host, port)
    url_host = f"[{host}]" if ":" in host else host
    address = f"http://{url_host}:{server.socket.getsockname()[1]}/"
    if is_loopback(host):
        scope = "listening on the loopback interface only: reachable from this computer alone"
    else:
        scope = (f"WARNING: listening on {host}, not loopback: other computers on the network "
                 "can reach this page (it has no login)")
    print(f"mera app: {address}", file=out)
    print(f"  {scope}", file=out)
    print("  press Ctrl-C to stop", file=out, flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    print("mera app: stopped", file=out, flush=True)
