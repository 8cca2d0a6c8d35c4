"""The viewer's door and its checked values (issue 23): who may drive a run, and with what.

A websocket client of the test's own plays the attacker: a local process
(no token, forged Host) and a web page of another site (its Origin), then,
holding the token, a page sending values no slider offers. References: a
P controller's output is -kp * phi exactly, so a run nobody changed is
bit-identical to a plain run; refused values leave no change in the log.
"""

from __future__ import annotations

import contextlib
import http.client
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any
from urllib.parse import urlsplit

import numpy as np
import pytest

import blockbridge as bb
from blockbridge.view.viewer import wait_until

viser = pytest.importorskip("viser")
msgpack = pytest.importorskip("msgspec.msgpack")
ws_client = pytest.importorskip("websockets.sync.client")
from viser import _messages  # noqa: E402  (after the importorskip of viser)

DT = 1e-3
SUBPROTOCOL = f"viser-v{viser.__version__}"


def p_loop(kp: float = 60.0) -> tuple[bb.Simulation, Any]:
    """The cart-pole under a pure P controller: force = -kp * phi."""
    sim = bb.Simulation(bb.CartPole(phi0=0.05, dt=DT))
    pid = sim.close_loop(bb.blocks.PID(kp=kp))
    sim.log(pid.output("force"), "u")
    return sim, pid


def table(result: bb.Result) -> np.ndarray:
    return np.column_stack([result.t] + [np.asarray(result[name]) for name in result.signals])


def port_of(viewer: bb.Viewer) -> int:
    return int(urlsplit(viewer.url).port or 0)


def handshake(port: int, path: str = "/", **headers: str) -> tuple[int, dict[str, str], str]:
    """A websocket opening handshake with these headers (Host forged at will): status, headers, body."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.putrequest("GET", path, skip_host=True, skip_accept_encoding=True)
        sent = {
            "Host": f"127.0.0.1:{port}",
            "Upgrade": "websocket",
            "Connection": "Upgrade",
            "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
            "Sec-WebSocket-Version": "13",
            "Sec-WebSocket-Protocol": SUBPROTOCOL,
        }
        sent.update({name.replace("_", "-"): value for name, value in headers.items()})
        for name, value in sent.items():
            conn.putheader(name, value)
        conn.endheaders()
        response = conn.getresponse()
        body = response.read().decode() if response.status != 101 else ""
        return response.status, dict(response.getheaders()), body
    finally:
        conn.close()


def get(port: int, path: str, cookie: str | None = None) -> tuple[int, dict[str, str], str]:
    """A plain HTTP GET of the page."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.request("GET", path, headers={"Cookie": cookie} if cookie else {})
        response = conn.getresponse()
        return response.status, dict(response.getheaders()), response.read().decode(errors="replace")
    finally:
        conn.close()


@contextmanager
def page_client(viewer: bb.Viewer, origin: str | None = None) -> Iterator[Any]:
    """A websocket client with the viewer's token that registers as a page (its first camera message)."""
    port = port_of(viewer)
    before = len(viewer.server.get_clients())
    with ws_client.connect(
        f"ws://127.0.0.1:{port}/?token={viewer.token}",
        subprotocols=[SUBPROTOCOL],
        origin=origin,
        max_queue=None,  # the server's messages pile up unread: never hold the server back
        open_timeout=10,
    ) as ws:
        send(
            ws,
            _messages.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0),
                position=(0.0, -3.0, 1.0),
                fov=1.0,
                near=0.01,
                far=100.0,
                image_height=600,
                image_width=800,
                look_at=(0.0, 0.0, 0.0),
                up_direction=(0.0, 0.0, 1.0),
            ),
        )
        assert wait_until(lambda: len(viewer.server.get_clients()) > before, 10)
        yield ws


def send(ws: Any, message: Any) -> None:
    ws.send(msgpack.encode(message.as_serializable_dict()))


def forge(ws: Any, handle: Any, **updates: Any) -> None:
    """What a page sends when a control changes: any of its properties, any value."""
    send(ws, _messages.GuiUpdateMessage(handle._impl.uuid, updates))


def control(viewer: bb.Viewer, label: str) -> Any:
    """A control of the page (its viser handle), by its label."""
    gui = viewer.server.gui
    found = [h for h in gui._gui_input_handle_from_uuid.values() if getattr(h, "label", None) == label]
    assert len(found) == 1, label
    return found[0]


# -- the door -----------------------------------------------------------------------
def test_a_connection_without_the_token_or_from_another_site_is_refused_in_the_handshake() -> None:
    with bb.Viewer(quiet=True) as viewer:
        port = port_of(viewer)
        assert viewer.url == f"http://127.0.0.1:{port}/?token={viewer.token}"
        assert len(viewer.token) >= 32
        token = f"/?token={viewer.token}"
        own = f"http://127.0.0.1:{port}"
        refused = {
            "no token": handshake(port, "/"),
            "a wrong token": handshake(port, "/?token=" + "x" * len(viewer.token)),
            "another site's page": handshake(port, token, Origin="http://evil.example"),
            "another port's page": handshake(port, token, Origin=f"http://127.0.0.1:{port + 1}"),
            # a page of evil.example resolved to 127.0.0.1 (DNS rebinding): its Host and Origin agree
            "a rebound name": handshake(
                port, token, Host=f"evil.example:{port}", Origin=f"http://evil.example:{port}"
            ),
        }
        for what, (status, _, body) in refused.items():
            assert status == 403, what
            assert body.startswith("blockbridge viewer: "), (what, body)
        assert "no valid token" in refused["no token"][2]
        assert "Origin 'http://evil.example' is not the viewer's page" in refused["another site's page"][2]
        assert "Host 'evil.example:" in refused["a rebound name"][2]
        # with the token: a script (no Origin), and the viewer's own page (as 127.0.0.1 or localhost)
        assert handshake(port, token)[0] == 101
        assert handshake(port, token, Origin=own)[0] == 101
        assert handshake(port, token, Host=f"localhost:{port}", Origin=f"http://localhost:{port}")[0] == 101
        assert viewer.server.get_clients() == {}  # none of them got in as a page


def test_the_page_needs_the_token_once_then_its_cookie() -> None:
    with bb.Viewer(quiet=True) as viewer:
        port = port_of(viewer)
        status, _, body = get(port, "/")
        assert status == 403 and "open the URL the viewer printed" in body
        status, headers, body = get(port, f"/?token={viewer.token}")
        assert status == 200 and "<html" in body.lower()
        cookie = headers["Set-Cookie"]
        assert cookie.startswith(f"blockbridge-viewer-{port}={viewer.token};")
        assert "HttpOnly" in cookie and "SameSite=Strict" in cookie
        jar = cookie.split(";")[0]
        assert get(port, "/", cookie=jar)[0] == 200  # a reload without the query
        # the page's websocket (viser's page drops the query): the cookie lets it in, from its own page only
        own = f"http://127.0.0.1:{port}"
        assert handshake(port, "/", Cookie=jar, Origin=own)[0] == 101
        assert handshake(port, "/", Cookie=jar, Origin="http://evil.example")[0] == 403
        assert handshake(port, "/", Cookie=f"blockbridge-viewer-{port + 1}={viewer.token}")[0] == 403
        assert handshake(port, "/", Cookie=f"blockbridge-viewer-{port}=nope")[0] == 403


def test_a_viewer_on_every_interface_takes_any_host_name_but_still_the_token() -> None:
    from websockets.datastructures import Headers

    from blockbridge.view.door import Door

    door = Door("0.0.0.0")  # the checks alone: the test opens no port to the network

    def ws_headers(**extra: str) -> Headers:
        return Headers(Host="lab-pc:8080", Upgrade="websocket", **extra)

    assert door.refusal(8080, f"/?token={door.token}", ws_headers(Origin="http://lab-pc:8080")) is None
    assert door.refusal(8080, "/", ws_headers(Origin="http://lab-pc:8080")) is not None
    assert door.refusal(8080, f"/?token={door.token}", ws_headers(Origin="http://evil.example")) is not None
    loopback = Door("127.0.0.1")
    assert "is not this viewer" in str(loopback.refusal(8080, f"/?token={loopback.token}", ws_headers()))
    two_hosts = Headers(Upgrade="websocket")
    two_hosts["Host"] = "127.0.0.1:8080"
    two_hosts["Host"] = "evil.example:8080"
    assert "2 Host" in str(loopback.refusal(8080, f"/?token={loopback.token}", two_hosts))


def test_a_viser_that_starts_its_server_without_the_door_is_not_served(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from blockbridge.view import door

    monkeypatch.setattr(door, "guarding", lambda _: contextlib.nullcontext())  # viser never asks the door
    with pytest.raises(RuntimeError, match="started its server without the viewer's token check"):
        bb.Viewer(quiet=True)


# -- the values ---------------------------------------------------------------------
def test_values_no_control_offers_are_refused_in_the_server_and_said_on_the_page() -> None:
    """kd below its slider, kp = 1e300, NaN, a crawling real-time factor, a string: none acts."""
    sim, pid = p_loop()
    results: list[bb.Result] = []
    with bb.Viewer(quiet=True) as viewer:
        runner = threading.Thread(target=lambda: results.append(sim.run(60.0, realtime=1.0, view=viewer)))
        runner.start()
        try:
            assert wait_until(lambda: viewer._link is not None and "pid.kd" in viewer.sliders, 20)
            kp, kd = viewer.sliders["pid.kp"], viewer.sliders["pid.kd"]
            with page_client(viewer) as ws:
                forge(ws, kd, value=-500.0)
                forge(ws, kp, value=1e300)
                forge(ws, kp, value=float("nan"))
                forge(ws, control(viewer, "real-time factor"), value=1e-9)
                forge(ws, kd, value="-400")  # a string: viser casts it to the slider's float
                assert wait_until(lambda: len(viewer.refusals) == 5, 10), list(viewer.refusals)
                assert viewer._link is not None
                link_realtime = viewer._link.realtime
                notice = viewer._notice.content
        finally:
            if viewer._link is not None and not results:
                viewer._link.request_stop()
            runner.join()
    result = results[0]
    assert list(viewer.refusals) == [
        "kd = -500: outside the slider's range [-3, 3]",
        "kp = 1e+300: outside the slider's range [0, 180]",
        "kp = nan: not a finite number",
        "real-time factor = 1e-09: a factor is 0 (as fast as possible) or at least 0.05",
        "kd = -400: outside the slider's range [-3, 3]",
    ]
    assert notice == "**refused:** kd = -400: outside the slider's range [-3, 3]"
    assert link_realtime == 1.0
    assert result.metadata["changes"] == []  # nothing reached the engine
    assert (pid.tunable_value("kp"), pid.tunable_value("kd")) == (60.0, 0.0)
    assert (kp.value, kd.value) == (60.0, 0.0)  # the page shows what is in effect
    plain = table(p_loop()[0].run(60.0))
    np.testing.assert_array_equal(table(result), plain[: result.t.size])  # the run was untouched till Stop


def test_an_accepted_value_still_lands_and_reset_restores_the_designed_ones() -> None:
    """kp = 75 from the page lands; Reset starts over at kp = 60, on the block and on the page."""
    plain_sim, _ = p_loop()
    plain = plain_sim.run(1.0)
    sim, pid = p_loop()
    results: list[bb.Result] = []
    with bb.Viewer(quiet=True) as viewer:
        runner = threading.Thread(target=lambda: results.append(sim.run(1.0, realtime=1.0, view=viewer)))
        runner.start()
        try:
            assert wait_until(lambda: viewer._link is not None and "pid.kp" in viewer.sliders, 20)
            kp = viewer.sliders["pid.kp"]
            with page_client(viewer, origin=viewer.url.split("/?")[0]) as ws:
                forge(ws, kp, value=75.0)
                assert wait_until(lambda: pid.tunable_value("kp") == 75.0, 10)
                forge(ws, control(viewer, "Reset"), value=True)
                # the run starts over: the block and its slider back at the designed kp
                assert wait_until(lambda: (pid.tunable_value("kp"), kp.value) == (60.0, 60.0), 10)
        finally:
            runner.join()
    result = results[0]
    assert result.completed and result.metadata["tunables"]["pid.kp"] == 60.0
    np.testing.assert_array_equal(table(result), table(plain))  # the last run: a plain one
    assert list(viewer.refusals) == []


def test_reset_between_runs_restores_the_designed_values_before_running_again() -> None:
    sim, pid = p_loop()
    reruns: list[float] = []
    with bb.Viewer(quiet=True) as viewer:
        viewer.on_rerun = lambda: reruns.append(pid.tunable_value("kp"))

        def user() -> None:
            assert wait_until(lambda: viewer._link is not None and viewer.history.shape[0] > 3, 10)
            viewer.sliders["pid.kp"].value = 80.0  # as the page's callback sees it

        helper = threading.Thread(target=user)
        helper.start()
        sim.run(0.5, realtime=1.0, view=viewer)
        helper.join()
        assert pid.tunable_value("kp") == 80.0  # kept after the run
        with page_client(viewer) as ws:
            forge(ws, control(viewer, "Reset"), value=True)
            assert wait_until(lambda: reruns, 10)
            # between runs a slider has no run to act on: refused, not silently dropped
            forge(ws, viewer.sliders["pid.kd"], value=1.0)
            assert wait_until(lambda: viewer.refusals, 10)
    assert reruns == [60.0]
    assert viewer.sliders["pid.kp"].value == 60.0
    assert list(viewer.refusals) == ["kd = 1: no run is going (Reset runs it again)"]
