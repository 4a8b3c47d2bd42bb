"""Build the Dash app and serve it on a local address (loopback by default).

The server is werkzeug's threaded WSGI server (the one Flask and Dash run on), started
without Flask's development banner; :func:`serve` prints the address, serves until Ctrl-C
and then closes the socket cleanly.

Every request is checked before Dash sees it (:func:`_check_request`):

* its ``Host`` header must name this server: a loopback name (``localhost``, ``127.0.0.1``,
  ``[::1]``) unless ``--host`` (and ``--allow-host``) say otherwise, so that a page of another
  site cannot reach the app through DNS rebinding (answer 400);
* a path with a ``..`` segment, or a file Dash does not serve, is answered 404;
* a body larger than :data:`MAX_REQUEST` is refused (413).

What a callback accepts is checked by :mod:`mera.app.guard` (docs/limits.md).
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
    from ..extras import require

    require("plotly", "app", "mera app")
    Dash = require("dash", "app", "mera app").Dash
    from .arm import callbacks as arm_callbacks
    from .arm import context as arm_context
    from .arm import layout as arm_layout
    from .designer import callbacks
    from .designer.form import MAX_SEGMENTS
    from .page import INDEX, page

    d = resolve_design(design)
    if d.n > MAX_SEGMENTS:
        raise MeraError(
            f"--design: {d.n} segments is more than the app's {MAX_SEGMENTS} "
            "(the mera CLI takes larger designs)"
        )
    app = Dash(
        __name__,
        title="mera",
        update_title=None,
        serve_locally=True,
        suppress_callback_exceptions=False,
        index_string=INDEX,
    )
    app.server.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST
    app.server.config["MERA_ALLOWED_HOSTS"] = allowed_hosts("127.0.0.1")
    _check_requests(app.server)
    context = arm_context.load_context(scene, strict=scene is not None)
    app.layout = page(d, arm_layout.layout(context))
    callbacks.register(app)
    arm_callbacks.register(app, context)
    # Warm the cache (and the imports) for the first page while the browser loads it.
    from .designer import compute

    threading.Thread(target=_warm, args=(compute, d), daemon=True).start()
    return app


def _warm(compute, design) -> None:
    """Solve the first page's extension and build its figures once (plotly's first figure
    costs a few tenths of a second)."""
    from .designer import figures

    try:
        ext = compute.extension(design, (0.0, 0.0))
        figures.torque_figure(design, ext, (0.0, 0.0))
        figures.margins_figure(design, ext, (0.0, 0.0))
    except Exception:  # noqa: BLE001  (the page will report it)
        pass


def is_loopback(host: str) -> bool:
    host = host.strip().lower().rstrip(".")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


#: Addresses that listen on every interface.
WILDCARDS = ("", "0.0.0.0", "::", "[::]")


def _own_names() -> set[str]:
    """This machine's host names and addresses (for a server on every interface)."""
    import socket

    names = {socket.gethostname(), socket.getfqdn()}
    for name in list(names):
        try:
            names |= {info[4][0] for info in socket.getaddrinfo(name, None)}
        except (OSError, UnicodeError):
            pass
    return {n.lower() for n in names if n}


def allowed_hosts(host: str, extra: tuple[str, ...] = ()) -> frozenset[str]:
    """Host names the server answers besides the loopback ones: the ``--host`` address (for a
    server on every interface, this machine's names and addresses) and ``extra``."""
    names = {h.strip().lower().rstrip(".").strip("[]") for h in extra if h.strip()}
    host = host.strip().lower()
    if host in WILDCARDS:
        names |= _own_names()
    elif not is_loopback(host):
        names.add(host.strip("[]"))
    return frozenset(names)


def host_name(header: str) -> str:
    """The host name of a ``Host`` header (no port, no brackets, lower case)."""
    header = header.strip().lower()
    if header.startswith("["):
        return header[1 : header.find("]")] if "]" in header else header
    if header.count(":") == 1:
        header = header.split(":", 1)[0]
    return header.rstrip(".")


def host_allowed(header: str, allowed: frozenset[str]) -> bool:
    name = host_name(header)
    return bool(name) and (is_loopback(name) or name in allowed)


def _check_requests(server) -> None:
    """Attach the request checks of the module notes to the Flask server."""
    from flask import request
    from dash.exceptions import DependencyException

    @server.before_request
    def _check_request():
        if not host_allowed(request.host or "", server.config["MERA_ALLOWED_HOSTS"]):
            return (
                "mera app: this server answers only requests addressed to it (Host "
                "header not allowed); see docs/limits.md\n",
                400,
                {"Content-Type": "text/plain; charset=utf-8"},
            )
        if ".." in request.path.split("/") or "\\" in request.path:
            return "not found\n", 404, {"Content-Type": "text/plain; charset=utf-8"}
        return None

    server.register_error_handler(
        DependencyException,
        lambda err: ("not found\n", 404, {"Content-Type": "text/plain; charset=utf-8"}),
    )


def make_server(app, host: str = "127.0.0.1", port: int = 8050, allow_hosts: tuple[str, ...] = ()):
    """A threaded WSGI server for the app, bound now (``port`` 0: a free port).

    The socket is bound here, so that a port in use is one ``MeraError`` line rather than
    werkzeug's own messages and exit. Requests are answered only when their ``Host`` header
    is a loopback name, ``host`` itself or one of ``allow_hosts``.
    """
    import socket

    app.server.config["MERA_ALLOWED_HOSTS"] = allowed_hosts(host, allow_hosts)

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


def serve(
    app,
    host: str = "127.0.0.1",
    port: int = 8050,
    out: TextIO | None = None,
    allow_hosts: tuple[str, ...] = (),
) -> None:
    """Serve until Ctrl-C (then return normally)."""
    out = out or sys.stdout
    server = make_server(app, host, port, allow_hosts)
    url_host = f"[{host}]" if ":" in host else host
    address = f"http://{url_host}:{server.socket.getsockname()[1]}/"
    if is_loopback(host):
        scope = "listening on the loopback interface only: reachable from this computer alone"
    else:
        scope = (
            f"WARNING: listening on {host}, not loopback: other computers on the network "
            "can reach this page (it has no login)"
        )
    print(f"mera app: {address}", file=out)
    print(f"  {scope}", file=out)
    print("  press Ctrl-C to stop", file=out, flush=True)
    from ..errors import Interrupted

    try:
        server.serve_forever()
    except (KeyboardInterrupt, Interrupted):  # Ctrl-C (or SIGTERM): stop, status 0
        pass
    finally:
        server.server_close()
    print("mera app: stopped", file=out, flush=True)
