"""The viewer's door: which connections to its port may open the page and drive the run.

viser serves the page and its websocket on one port and lets every
connection in: a local process, or a web page in the user's browser that
finds the port, could move the sliders and press Stop. The door, put in
front of viser's own handling of each HTTP request and websocket handshake,
lets a request in only if it shows the viewer's token (as Jupyter does):

- ``?token=`` in its URL: the URL the viewer prints, or a script's websocket;
- or the cookie the page got when it was opened with that URL: viser's page
  opens its websocket without the URL's query, and a browser sends a site's
  cookies with it (``SameSite=Strict``: never with a request from another site).

A browser's websocket must also come from the viewer's own page: its
``Origin`` names the host the request is addressed to (``Host``), and, for a
viewer on a loopback address, that host is the loopback one and the viewer's
port (a page of another site whose name resolves to 127.0.0.1, "DNS
rebinding", names its own). Anything else gets 403 in the handshake, before
the websocket opens: no message of it is read.
"""

from __future__ import annotations

import contextlib
import hmac
import http
import secrets
import threading
from collections.abc import Callable, Iterator
from http.cookies import CookieError, SimpleCookie
from typing import Any
from urllib.parse import parse_qs, urlsplit

LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1"})
WILDCARD_HOSTS = frozenset({"", "0.0.0.0", "::"})

ProcessRequest = Callable[[Any, Any], Any]  # websockets' (ServerConnection, Request) -> Response | None


class Door:
    """The token of one viewer and the checks of each request to its port.

    Args:
        host: the address the server is bound to (its loopback names are the only hosts a
            browser may address it by; for another address, any host: the token decides).
    """

    def __init__(self, host: str) -> None:
        self.host = host
        self.token = secrets.token_urlsafe(24)
        self.installed = False  # set once viser's server has the door in front (see guarding())

    # -- the checks -------------------------------------------------------
    def refusal(self, port: int, path: str, headers: Any) -> str | None:
        """Why a request for `path` with `headers` (websockets' Headers) to `port` is refused, or None."""
        if not self._has_token(port, path, headers):
            return "no valid token: open the URL the viewer printed (it ends in ?token=...)"
        if [u.lower() for u in headers.get_all("Upgrade")] != ["websocket"]:
            return None  # the page's files hold nothing of the run (websockets refuses an odd upgrade)
        hosts, origins = headers.get_all("Host"), headers.get_all("Origin")
        if len(hosts) != 1 or len(origins) > 1:
            return f"the websocket request names {len(hosts)} Host and {len(origins)} Origin headers"
        host = hosts[0]
        if self.host in LOOPBACK_HOSTS and not _names_loopback(host, port):
            return f"Host {host!r} is not this viewer (127.0.0.1:{port})"
        if origins:  # a browser's: it must be the viewer's own page
            origin = origins[0]
            parts = urlsplit(origin)
            if parts.scheme not in ("http", "https") or parts.netloc.lower() != host.lower():
                return f"Origin {origin!r} is not the viewer's page (http://{host})"
        return None

    def _has_token(self, port: int, path: str, headers: Any) -> bool:
        given = parse_qs(urlsplit(path).query).get("token", [])
        cookie = SimpleCookie()
        with contextlib.suppress(CookieError):
            cookie.load("; ".join(headers.get_all("Cookie")))
        if self.cookie_name(port) in cookie:
            given.append(cookie[self.cookie_name(port)].value)
        return any(hmac.compare_digest(g.encode(), self.token.encode()) for g in given)

    @staticmethod
    def cookie_name(port: int) -> str:
        """The page's cookie: one per port (a browser keeps cookies per host, not per port)."""
        return f"blockbridge-viewer-{port}"

    # -- in front of viser ------------------------------------------------
    def wrap(self, inner: ProcessRequest) -> ProcessRequest:
        """`inner` (viser's request handling) behind the door; a page opened with the token gets a cookie."""

        def process_request(connection: Any, request: Any) -> Any:
            port = int(connection.local_address[1])
            refused = self.refusal(port, request.path, request.headers)
            if refused is not None:
                return connection.respond(http.HTTPStatus.FORBIDDEN, f"blockbridge viewer: {refused}\n")
            response = inner(connection, request)
            if response is not None and response.status_code == http.HTTPStatus.OK:
                response.headers["Set-Cookie"] = (
                    f"{self.cookie_name(port)}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return process_request


_STARTING = threading.Lock()  # one viewer's server starts at a time (the wrap below is module-wide)


@contextlib.contextmanager
def guarding(door: Door) -> Iterator[None]:
    """While a ``viser.ViserServer`` starts in this block, its server puts `door` first.

    viser has no hook for the handshake: its server thread hands its own
    request handling (``viser_http_server``) to websockets' ``serve`` as it
    starts, before ``ViserServer()`` returns. For that start only, ``serve`` is
    wrapped to put the door in front of it; ``door.installed`` says whether it
    was (a viser that starts its server differently does not ask).
    """
    import websockets.asyncio.server as ws_server

    original = ws_server.serve

    def serve(*args: Any, **kwargs: Any) -> Any:
        inner = kwargs.get("process_request")
        if getattr(inner, "__name__", "") == "viser_http_server":
            kwargs["process_request"] = door.wrap(inner)  # type: ignore[arg-type]
            door.installed = True
        return original(*args, **kwargs)

    with _STARTING:
        ws_server.serve = serve  # type: ignore[misc,assignment]
        try:
            yield
        finally:
            ws_server.serve = original  # type: ignore[misc]


def _names_loopback(host: str, port: int) -> bool:
    """Whether a Host header (``name:port``) names a loopback address and `port`."""
    parts = urlsplit(f"//{host}")
    try:
        return parts.hostname in LOOPBACK_HOSTS and parts.port == port
    except ValueError:  # a port that is not a number
        return False
