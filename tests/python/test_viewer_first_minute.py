"""The viewer's first minute (issue 25, item 6): the run waits for the page, the page says how it
ended, the panels leave the rig and the scopes in view at 1280x800, one kick is the rig's tap.

References: the track's ends are projected to the page's pixels with the camera the browser
reports (a pinhole in viser's OpenCV convention), not with the viewer's own framing; the stop
time is the log's first row past the track limit; the kick's size is the config's own tap.
"""

from __future__ import annotations

import math
import re
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import case_study, cli, config
from blockbridge.view import camera, mechanism
from blockbridge.view.viewer import default_kick, wait_until

viser = pytest.importorskip("viser")

VIEWPORT = {"width": 1280, "height": 800}
CHROMIUM = shutil.which("chromium")
CASE_STUDY_TAP = 0.05  # N s: case_study.toml's [[disturbances]] value (read again from the file below)
OLD_KICK = 0.2  # N s: the kick buttons' fixed size before they followed the rig


@pytest.fixture(scope="module")
def browser():  # type: ignore[no-untyped-def]
    playwright = pytest.importorskip("playwright.sync_api")
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is not installed (tools/apt-packages.txt lists it)")
    with playwright.sync_playwright() as p:
        try:
            chromium = p.chromium.launch(
                executable_path=CHROMIUM,
                args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"],
            )
        except Exception as err:
            pytest.skip(f"chromium does not start headless here: {err}")
        yield chromium
        chromium.close()


def case_config(tmp_path: Path, duration: float, disturbances: str | None = None) -> config.CaseConfig:
    """The built-in case study, run for `duration` s, its [[disturbances]] replaced if given."""
    text = (Path(case_study.__file__).parent / "case_study.toml").read_text()
    text = text.replace("duration = 10.0", f"duration = {duration}")
    if disturbances is not None:
        text = text[: text.index("[[disturbances]]")] + disturbances
    path = tmp_path / "case.toml"
    path.write_text(text)
    return config.load(path)


def kick_change(step: int, value: float) -> dict[str, Any]:
    return {"step": step, "kind": "kick", "block": "plant", "key": "tip", "value": value}


# -- the kick's size ------------------------------------------------------------------
def test_the_default_kick_is_the_configs_tap() -> None:
    text = (Path(case_study.__file__).parent / "case_study.toml").read_text()
    taps = [float(v) for v in re.findall(r'kind = "impulse".*?\nvalue = ([\d.]+)', text, re.S)]
    assert taps and max(taps) == CASE_STUDY_TAP
    assert default_kick(case_study.build_simulation(config.load(None)).plant) == CASE_STUDY_TAP
    lighter = [bb.impulse(1.0, 0.03, at="tip"), bb.impulse(2.0, 0.02, at="cart")]
    assert default_kick(bb.CartPole(disturbances=lighter)) == 0.03  # the run's own, not the case study's
    assert default_kick(bb.CartPole()) == CASE_STUDY_TAP  # no tap of its own: the case study's


def test_the_old_fixed_kick_ended_the_case_study_and_the_tap_does_not(tmp_path: Path) -> None:
    """Why the buttons follow the rig: 0.2 N s (their old size) drives the cart into the end stop."""
    cfg = case_config(tmp_path, 3.0)
    sim = case_study.build_simulation(cfg)
    runs = {
        value: sim.run(3.0, replay={"tunables": {}, "changes": [kick_change(500, value)]})
        for value in (OLD_KICK, default_kick(sim.plant))
    }
    assert runs[OLD_KICK].stop == "stop condition" and "track limit" in runs[OLD_KICK].reason
    assert runs[CASE_STUDY_TAP].completed
    assert np.abs(np.asarray(runs[CASE_STUDY_TAP]["x"])).max() < cfg.plant["track_limit"]


def test_the_kick_box_takes_a_new_size_and_refuses_one_out_of_its_range() -> None:
    sim = bb.Simulation(bb.CartPole(phi0=0.05, dt=1e-3))
    pid = sim.close_loop(bb.blocks.PID(kp=60.0, kd=5.0))
    sim.log(pid.output("force"), "u")
    with bb.Viewer(quiet=True, kick=0.04) as viewer:
        seen: dict[str, Any] = {}

        def user() -> None:  # the page's box typed into, as its callback sees it
            assert wait_until(lambda: viewer._link is not None and viewer._kick_size is not None, 20)
            size = viewer._kick_size
            assert size is not None
            seen["initial"] = size.value
            size.handle.value = 5.0  # past 10 x 0.04
            assert wait_until(lambda: len(viewer.refusals) == 1, 10)
            seen["after refusal"] = size.value
            size.handle.value = 0.1
            assert wait_until(lambda: size.value == 0.1, 10)
            viewer._link.request_stop()  # type: ignore[union-attr]

        helper = threading.Thread(target=user)
        helper.start()
        sim.run(30.0, realtime=1.0, view=viewer)
        helper.join()
    assert seen == {"initial": 0.04, "after refusal": 0.04}
    assert list(viewer.refusals) == ["kick [N s] = 5: outside the box's range [0, 0.4]"]
    with pytest.raises(bb.ParameterError, match=r"Viewer: kick = -1 N s must be a finite number > 0"):
        bb.Viewer(quiet=True, kick=-1)


# -- the first camera ------------------------------------------------------------------
@pytest.mark.parametrize("aspect", [0.74, 1.6])
def test_the_first_camera_frames_every_point_with_the_margin(aspect: float) -> None:
    points = np.array([[-0.56, 0.1, -0.12], [0.56, -0.1, 0.7], [0.0, 0.0, 0.3], [0.3, 0.12, 0.7]])
    fov = math.radians(75.0)
    position, look_at = camera.framing(points, fov, aspect)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - position
    depth = rel @ forward
    ndc_x = (rel @ right) / depth / (math.tan(fov / 2) * aspect)
    ndc_y = (rel @ up) / depth / math.tan(fov / 2)
    assert np.all(depth > 0)
    extreme = max(np.abs(ndc_x).max(), np.abs(ndc_y).max())
    assert extreme == pytest.approx(1 - camera.MARGIN, abs=1e-9)  # inside, and no farther than needed


# -- waiting for the page ---------------------------------------------------------------
def test_blockbridge_view_waits_for_a_page_and_runs_when_one_opens(browser, capsys) -> None:  # type: ignore[no-untyped-def]
    codes: list[int] = []
    runner = threading.Thread(
        target=lambda: codes.append(cli.main(["view", "--once", "--duration", "0.5", "--realtime", "0"]))
    )
    runner.start()
    seen = ""

    def printed(text: str) -> bool:
        nonlocal seen
        seen += capsys.readouterr().out
        return text in seen

    try:
        assert wait_until(lambda: printed("waiting for the page"), 60), seen
        assert "the run starts when the URL above is opened" in seen
        # the one URL printed is the one to open: viser's own banner (no token: 403) is not shown
        assert [u for u in re.findall(r"\w+://\S+", seen) if "?token=" not in u] == [], seen
        url = re.search(r"blockbridge viewer: (http://\S+)", seen)
        assert url is not None, seen
        # A 0.5 s run flat out takes milliseconds: given a second, it has not started.
        assert not wait_until(lambda: printed("at t ="), 1.0), seen
        assert runner.is_alive()
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(url.group(1))
        runner.join(60)
        page.close()
    finally:
        runner.join(60)
    printed("")
    assert codes == [0]
    assert "blockbridge view: completed at t = 0.500 s" in seen


def test_ctrl_c_while_waiting_for_the_page_ends_cleanly() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "blockbridge.cli", "view"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if "waiting for the page" in line:
                break
        assert any("waiting for the page" in line for line in lines), lines
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "blockbridge view: closed before a page opened" in err
    assert "Traceback" not in err and "at t =" not in out


def test_wait_for_page_times_out_without_a_page() -> None:
    with bb.Viewer(quiet=True) as viewer:
        assert viewer.wait_for_page(timeout=0.3) is False


# -- in the page ------------------------------------------------------------------------
def run_with_page(browser, sim: bb.Simulation, seconds: float, *, user=None, **run: Any):  # type: ignore[no-untyped-def]
    """(result, page, viewer) of `sim` run for `seconds` with a 1280x800 page open; `user(page, viewer)`
    acts during the run. The page and the viewer stay open: close them (page.close, viewer.close)."""
    viewer = bb.Viewer(quiet=True)
    page = browser.new_page(viewport=VIEWPORT)
    page.goto(viewer.url)
    assert viewer.wait_for_page(timeout=60)
    results: list[bb.Result] = []
    runner = threading.Thread(target=lambda: results.append(sim.run(seconds, view=viewer, **run)))
    runner.start()
    try:
        if user is not None:
            user(page, viewer)
    except BaseException:
        if viewer._link is not None:
            viewer._link.request_stop()  # a failed step must not leave the run going
        raise
    finally:
        runner.join(120)
    return results[0], page, viewer


def test_the_page_says_when_and_why_the_run_ended(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    cfg = case_config(tmp_path, 3.0)
    sim = case_study.build_simulation(cfg)
    result, page, viewer = run_with_page(
        browser, sim, 3.0, replay={"tunables": {}, "changes": [kick_change(200, OLD_KICK)]}
    )
    try:
        line = viewer.show_end(result, verdict="diverged")
        x = np.asarray(result["x"])
        first_out = float(result.t[np.argmax(np.abs(x) > cfg.plant["track_limit"])])  # the log says when
        assert result.stop == "stop condition"
        assert result.reason.startswith("track limit: |x| = ")
        assert line == f"stopped at t = {first_out:.3f} s: {result.reason}; verdict: diverged"
        shown = page.get_by_text("stopped at t = ")
        shown.wait_for(timeout=20_000)
        assert shown.inner_text().strip() == line  # the Markdown shows |x| and the rest literally
        page.screenshot(path=str(tmp_path / "viewer_ended.png"))
    finally:
        page.close()
        viewer.close()


def _largest_box(page, selector: str, **kwargs: Any) -> dict[str, float]:  # type: ignore[no-untyped-def]
    boxes = [b for b in (el.bounding_box() for el in page.locator(selector, **kwargs).all()) if b]
    assert boxes, selector
    return max(boxes, key=lambda b: b["width"] * b["height"])


def _inside(point: tuple[float, float], box: dict[str, float]) -> bool:
    x, y = point
    return box["x"] <= x <= box["x"] + box["width"] and box["y"] <= y <= box["y"] + box["height"]


def _project(client_camera: Any, point: np.ndarray, canvas: dict[str, float]) -> tuple[float, float]:
    """A world point on the page, px: viser's camera (OpenCV: +z forward, +y down), vertical fov."""
    w, x, y, z = client_camera.wxyz
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    cam = rotation.T @ (np.asarray(point) - client_camera.position)
    assert cam[2] > 0, "behind the camera"
    focal = (canvas["height"] / 2) / math.tan(client_camera.fov / 2)
    return (
        canvas["x"] + canvas["width"] / 2 + focal * cam[0] / cam[2],
        canvas["y"] + canvas["height"] / 2 + focal * cam[1] / cam[2],
    )


def test_the_panels_leave_the_track_ends_in_view_and_every_scope_fits_1280x800(
    browser, tmp_path: Path
) -> None:  # type: ignore[no-untyped-def]
    from PIL import Image

    cfg = case_config(tmp_path, 60.0)
    sim = case_study.build_simulation(cfg)
    shot = tmp_path / "viewer_1280x800.png"
    measured: dict[str, Any] = {}

    def user(page, viewer) -> None:  # type: ignore[no-untyped-def]
        assert wait_until(lambda: viewer.history.shape[0] > 50, 30)
        scopes = len(viewer._scopes)
        page.locator(".u-wrap").nth(scopes - 1).wait_for(timeout=20_000)
        (client,) = viewer.server.get_clients().values()
        wanted = viewer.server.initial_camera.position
        assert wait_until(lambda: np.allclose(client.camera.position, wanted, atol=1e-3), 20)
        measured["canvas"] = _largest_box(page, "canvas")
        measured["controls"] = _largest_box(
            page, ".mantine-Paper-root", has=page.get_by_role("button", name="Stop")
        )
        measured["scopes_panel"] = _largest_box(page, ".mantine-Paper-root", has=page.locator(".u-wrap"))
        measured["scopes"] = [el.bounding_box() for el in page.locator(".u-wrap").all()]
        measured["n_scopes"] = scopes
        measured["camera"] = client.camera
        viewer._link.request_stop()

    result, page, viewer = run_with_page(browser, sim, 60.0, user=user, realtime=1.0)
    assert result.reason == "stopped from the viewer"
    half = cfg.plant["track_limit"] + mechanism.CART_BOX[0] / 2
    posts = [
        _project(measured["camera"], np.array([sign * half, 0.0, 0.0]), measured["canvas"])
        for sign in (-1, 1)
    ]

    def red_pixels() -> list[int]:
        """The red pixels around each post's centre on the page (the scene fades in: shoot until drawn)."""
        page.screenshot(path=str(shot), timeout=120_000)
        image = np.asarray(Image.open(shot).convert("RGB")).astype(int)
        counts = []
        for u, v in ((round(x), round(y)) for x, y in posts):
            patch = image[v - 6 : v + 7, u - 6 : u + 7]
            counts.append(int((patch[:, :, 0] - patch[:, :, 1:].max(axis=2) > 40).sum()))  # lit or shaded
        return counts

    try:
        # the run is over and the page says so (why: viewer.show_end, the other test)
        assert re.fullmatch(r"ended at t = \d+\.\d{3} s", viewer.status), viewer.status
        page.get_by_text(viewer.status).wait_for(timeout=20_000)
        drawn = wait_until(lambda: min(red_pixels()) > 20, 60)
        counts = red_pixels()
    finally:
        page.close()
        viewer.close()
    assert drawn, f"no red post at {posts} ({counts} red pixels)"
    viewport = {"x": 0, "y": 0, **VIEWPORT}
    # every scope whole inside the window, none scrolled away
    assert len(measured["scopes"]) == measured["n_scopes"] == 5
    for box in measured["scopes"]:
        assert box is not None and _inside((box["x"], box["y"]), viewport)
        assert _inside((box["x"] + box["width"], box["y"] + box["height"]), viewport), box
    # the track's end posts: on the canvas, under neither panel (and drawn there, red: above)
    for sign in (-1.0, 1.0):
        for z in (-0.12, 0.12):
            end = _project(measured["camera"], np.array([sign * half, 0.0, z]), measured["canvas"])
            assert _inside(end, measured["canvas"]) and _inside(end, viewport), (sign, z, end)
            assert not _inside(end, measured["controls"]), (end, measured["controls"])
            assert not _inside(end, measured["scopes_panel"]), (end, measured["scopes_panel"])


def test_one_default_kick_keeps_the_case_study_going(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    cfg = case_config(tmp_path, 5.0)  # its own taps at 2 s (and 6 s, past the end)
    sim = case_study.build_simulation(cfg)
    shown: dict[str, str] = {}

    def user(page, viewer) -> None:  # type: ignore[no-untyped-def]
        assert wait_until(lambda: viewer._link is not None and viewer.history.shape[0] > 15, 30)  # > 0.3 s
        link = viewer._link
        assert link is not None
        link.paused = True  # the click lands mid-run however slowly a loaded browser draws the page
        box = page.locator("xpath=//*[normalize-space(text())='kick [N s]']/following::input[1]")
        box.wait_for(timeout=30_000)
        shown["kick"] = box.input_value()
        page.locator(
            "xpath=//*[normalize-space(text())='kick tip']/following::button[normalize-space()='+x'][1]"
        ).click()
        link.paused = False
        assert wait_until(lambda: len(link.applied()) == 1, 20)

    result, page, viewer = run_with_page(browser, sim, 5.0, user=user, realtime=1.0)
    page.close()
    viewer.close()
    assert float(shown["kick"]) == CASE_STUDY_TAP  # the box starts at the config's tap
    (kick,) = result.metadata["changes"]
    assert (kick["kind"], kick["key"], kick["value"], kick["direction"]) == (
        "kick",
        "tip",
        CASE_STUDY_TAP,
        [1.0, 0.0, 0.0],
    )
    assert result.completed, result.reason  # one click of it and the run goes on to the end
    assert np.abs(np.asarray(result["x"])).max() < cfg.plant["track_limit"]
