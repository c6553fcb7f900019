"""``facer studio`` end to end: the server as a subprocess, the page driven in headless Chromium.

One server and one browser page for the module; each test sets up what it needs on the page.
Screenshots go to the module's temporary folder (``studio-*.png``).
"""

from __future__ import annotations

import base64
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

# `make test` installs all of these (the studio extra, playwright, Debian's chromium): a missing
# one is a failure that says how to install it, never a silent skip.
try:
    import trame  # noqa: F401  (the studio extra: imported by the server the tests start)
    from playwright import sync_api as _sync_api
except ImportError as err:
    pytest.fail(f"the studio tests need the studio extra and playwright ({err}): "
                f"pip install -e '.[test,studio]' (make install does)", pytrace=False)
playwright = _sync_api
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.fail("the studio tests need a chromium browser: make browser (or apt-get install "
                "chromium)", pytrace=False)

pytestmark = pytest.mark.render

ROOT = Path(__file__).resolve().parents[2]
START_TIMEOUT = 180.0  # s: the face and the scene are built before the server listens
WAIT = 30_000          # ms: for a picture to change in the page


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.pop("TRAME_ARGS", None)
    return env


class Server:
    """``facer studio`` in a subprocess; its stdout and stderr collected by threads."""

    def __init__(self, cwd: Path, presets: Path, port: int) -> None:
        self.port = port
        self.lines: list[str] = []
        self.errors: list[str] = []
        self.url: str | None = None
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "facer", "studio", "--no-browser", "--port", str(port),
             "--presets", str(presets)],
            cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self._ready = threading.Event()
        threading.Thread(target=self._read, args=(self.proc.stdout, self.lines),
                         daemon=True).start()
        threading.Thread(target=self._read, args=(self.proc.stderr, self.errors),
                         daemon=True).start()

    def _read(self, stream, into) -> None:
        for line in stream:
            into.append(line)
            if "serving http" in line:
                self.url = line.split("serving ", 1)[1].split()[0]
                self._ready.set()

    def wait_ready(self) -> str:
        t0 = time.monotonic()
        while not self._ready.wait(0.2):
            if self.proc.poll() is not None or time.monotonic() - t0 > START_TIMEOUT:
                self.stop()
                raise AssertionError("facer studio did not start:\n" + "".join(self.errors))
        return self.url

    def stop(self, timeout: float = 30.0) -> int:
        """Ctrl-C (SIGINT), then wait; kill only if it does not stop."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        return self.proc.returncode


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("studio")
    shutil.copytree(ROOT / "presets" / "emotions", d / "presets")
    (d / "short.toml").write_text(
        'name = "short"\nfps = 30\nrange = [0.0, 0.3]\n\n[[channel]]\ntarget = "AU12"\n'
        'keys = [[0.0, 0.0], [0.3, 1.0]]\n')
    return d


@pytest.fixture(scope="module")
def server(workdir):
    srv = Server(workdir, workdir / "presets", free_port())
    srv.wait_ready()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def page(server):
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        pg = browser.new_page(viewport={"width": 1400, "height": 950})
        pg.goto(server.url)
        pg.wait_for_function("() => (document.querySelector('img[alt=face]') || {src: ''})"
                             ".src.startsWith('data:image/jpeg')", timeout=60_000)
        yield pg
        browser.close()


def face_src(page) -> str:
    return page.get_by_role("img", name="face").get_attribute("src")


def wait_new_face(page, before: str) -> str:
    page.wait_for_function("s => document.querySelector('img[alt=face]').src !== s", arg=before,
                           timeout=WAIT)
    # a drag or typing may send several edits: wait until the picture settles
    while True:
        src = face_src(page)
        time.sleep(0.3)
        if face_src(page) == src:
            return src


def picture(src: str) -> np.ndarray:
    from PIL import Image

    data = base64.b64decode(src.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.float64)


def changed(a: str, b: str) -> float:
    """The fraction of pixels that differ by more than 16 levels in some channel between two
    pictures (JPEG noise stays well below that)."""
    return float((np.abs(picture(a) - picture(b)).max(axis=2) > 16).mean())


def wait_until(condition, timeout: float = WAIT / 1000) -> None:
    t0 = time.monotonic()
    while not condition():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("the page did not get there in time")
        time.sleep(0.1)


def save(workdir: Path, name: str, src: str) -> None:
    (workdir / f"studio-{name}.jpg").write_bytes(base64.b64decode(src.split(",", 1)[1]))


def set_code(page, code: str) -> None:
    page.get_by_label("FACS code").fill(code)


def test_page_loads_and_shows_a_face(page, workdir):
    img = picture(face_src(page))
    assert img.shape == (480, 640, 3)
    h, w = img.shape[:2]
    centre = img[h // 3: 2 * h // 3, w // 3: 2 * w // 3]
    corner = img[:40, :40]
    # skin in the middle (warm: red over blue), the cool grey backdrop in the corner
    warmth = lambda a: a[..., 0].mean() - a[..., 2].mean()  # noqa: E731
    assert warmth(centre) > 25 and warmth(corner) < 0
    assert centre.std() > 10  # shaded, not a flat fill
    for label in ("emotion plane", "FACS code", "preset name", "clip file", "AU12", "AU1",
                  "azimuth", "elevation", "distance", "key light", "view and light"):
        assert page.get_by_label(label, exact=True).count() == 1, label
    assert page.get_by_role("button", name="save preset").count() == 1
    page.screenshot(path=workdir / "studio-loaded.png")


def test_moving_au12_changes_the_face_and_the_code(page, workdir):
    set_code(page, "0")
    before = face_src(page)
    page.get_by_label("AU12", exact=True).fill("0.75")
    after = wait_new_face(page, before)
    save(workdir, "au12-before", before)
    save(workdir, "au12-after", after)
    assert changed(before, after) > 0.003
    # the lower half (the mouth) changed more than the upper (the brows)
    a, b = picture(before), picture(after)
    assert np.abs(a - b)[240:].mean() > np.abs(a - b)[:200].mean()
    wait_until(lambda: page.get_by_label("FACS code").input_value() == "12D")
    page.screenshot(path=workdir / "studio-au12.png")


def test_left_right_split(page, workdir):
    set_code(page, "12D")
    wait_until(lambda: page.get_by_label("AU12", exact=True).input_value() == "0.75")
    assert page.get_by_label("AU12L", exact=True).count() == 0
    page.get_by_label("split AU12 left/right").first.check()
    left = page.get_by_label("AU12L", exact=True)
    left.wait_for(state="visible", timeout=WAIT)
    # both halves start at the bilateral value
    wait_until(lambda: page.get_by_label("AU12R", exact=True).input_value() == "0.75")
    assert left.input_value() == "0.75"
    before = face_src(page)
    left.fill("0.2")
    after = wait_new_face(page, before)
    wait_until(lambda: page.get_by_label("FACS code").input_value() == "L12:0.2+R12D")
    # the subject's left is the picture's right: that side of the mouth changed most
    diff = np.abs(picture(before) - picture(after))[240:]
    assert diff[:, 320:].mean() > diff[:, :320].mean()
    page.screenshot(path=workdir / "studio-split.png")
    set_code(page, "12D")  # a bilateral code joins the halves again
    page.get_by_label("AU12", exact=True).wait_for(state="visible", timeout=WAIT)


def test_typing_a_code_sets_the_sliders(page, workdir):
    before = face_src(page)
    set_code(page, "6C+12D+25")
    page.wait_for_function("() => document.querySelector('input[aria-label=AU25]').value === '1'",
                           timeout=WAIT)
    assert page.get_by_label("AU6", exact=True).input_value() == "0.55"
    assert page.get_by_label("AU12", exact=True).input_value() == "0.75"
    assert page.get_by_label("AU1", exact=True).input_value() == "0"
    wait_new_face(page, before)
    assert page.get_by_label("code error").is_hidden()
    page.screenshot(path=workdir / "studio-code.png")


def test_a_bad_code_shows_its_error_at_the_column(page, workdir):
    set_code(page, "6C+12X")
    error = page.get_by_label("code error")
    error.wait_for(state="visible", timeout=WAIT)
    text = error.inner_text()
    assert "column 6" in text and "unknown intensity letter 'X'" in text
    assert text.rstrip().endswith("^")
    page.screenshot(path=workdir / "studio-bad-code.png")
    # the sliders kept the last good code
    assert page.get_by_label("AU12", exact=True).input_value() == "0.75"
    set_code(page, "6C+12D")
    error.wait_for(state="hidden", timeout=WAIT)


def test_a_click_on_the_plane_changes_the_face(page, workdir):
    set_code(page, "0")
    page.wait_for_function("() => document.querySelector('input[aria-label=AU12]').value === '0'",
                           timeout=WAIT)
    time.sleep(0.5)
    before = face_src(page)
    plane = page.get_by_label("emotion plane")
    box = plane.bounding_box()
    # valence -0.6, arousal +0.6: between anger and fear
    plane.click(position={"x": box["width"] * 0.2, "y": box["height"] * 0.2})
    after = wait_new_face(page, before)
    assert changed(before, after) > 0.003
    weights = page.get_by_label("preset weights").inner_text()
    assert "anger" in weights or "fear" in weights
    assert page.get_by_label("FACS code").input_value() not in ("", "0")
    assert page.get_by_label("valence", exact=True).input_value() == "-0.6"
    page.screenshot(path=workdir / "studio-plane.png")


def choose(page, label: str, option: str) -> None:
    """Pick ``option`` in the Vuetify select labelled ``label``."""
    page.locator(".v-select", has=page.get_by_label(label, exact=True)).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_a_preset_and_its_variant_load_onto_the_sliders(page, workdir):
    choose(page, "preset", "happiness")
    wait_until(lambda: page.get_by_label("FACS code").input_value() == "6C+12E+25+26B")
    assert page.get_by_label("AU25", exact=True).input_value() == "1"
    assert page.get_by_label("preset name").input_value() == "happiness"
    assert page.get_by_label("valence", exact=True).input_value() == "0.8"
    assert page.get_by_label("point").inner_text().startswith("happiness: valence +0.80")
    assert page.get_by_label("preset weights").inner_text().strip() == ""
    choose(page, "variant", "closed_smile")
    wait_until(lambda: page.get_by_label("FACS code").input_value() == "6C+12D")
    assert page.get_by_label("AU25", exact=True).input_value() == "0"
    page.screenshot(path=workdir / "studio-preset-variant.png")


def test_camera_views_and_orbit(page, workdir):
    before = face_src(page)
    choose(page, "camera", "profile")
    profile = wait_new_face(page, before)
    assert changed(before, profile) > 0.05
    assert page.get_by_label("azimuth", exact=True).input_value() == "90"
    page.get_by_label("azimuth", exact=True).fill("-40")
    wait_new_face(page, profile)
    page.screenshot(path=workdir / "studio-orbit.png")
    choose(page, "camera", "front")
    wait_until(lambda: page.get_by_label("azimuth", exact=True).input_value() == "0")


def test_save_preset_writes_a_file_preset_validate_accepts(page, workdir):
    set_code(page, "1B+2B+5A+25")
    page.get_by_label("preset name").fill("wonder")
    page.get_by_label("valence", exact=True).fill("0.3")
    page.get_by_label("arousal", exact=True).fill("0.6")
    page.get_by_role("button", name="save preset").click()
    message = page.get_by_label("preset message")
    message.wait_for(state="visible", timeout=WAIT)
    path = workdir / "presets" / "wonder.toml"
    assert "wrote" in message.inner_text() and path.is_file()
    done = subprocess.run([sys.executable, "-m", "facer", "preset", "validate", str(path)],
                          env=_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'aus = "1B+2B+5A+25"' in path.read_text()
    # the same name again is refused on the page, with the message
    page.get_by_label("arousal", exact=True).fill("0.65")
    page.get_by_role("button", name="save preset").click()
    error = page.get_by_label("preset error")
    error.wait_for(state="visible", timeout=WAIT)
    assert "exists" in error.inner_text()
    # a point off the plane
    page.get_by_label("preset name").fill("far")
    page.get_by_label("valence", exact=True).fill("1.5")
    page.get_by_role("button", name="save preset").click()
    page.wait_for_function("() => document.querySelector('[aria-label=\"preset error\"]')"
                           ".innerText.includes('[-1, 1]')", timeout=WAIT)
    assert not (workdir / "presets" / "far.toml").exists()
    page.screenshot(path=workdir / "studio-preset.png")


def test_save_acts_on_the_fields_the_click_sends(page, workdir):
    """The button sends the fields as the page shows them: a click that overtakes the fields'
    own updates on a busy server still saves what was typed (here the fields are not touched
    at all: only the click's values reach the server)."""
    page.evaluate("() => window.trame.trigger('save_preset', ['sent', '0.25', '-0.5', "
                  "'a citation', 'sent with the click'])")
    path = workdir / "presets" / "sent.toml"
    wait_until(path.is_file)
    text = path.read_text()
    assert 'at = [0.25, -0.5]' in text and 'source = "a citation"' in text, text
    wait_until(lambda: page.get_by_label("preset name").input_value() == "sent")
    assert page.get_by_label("arousal", exact=True).input_value() == "-0.5"


def test_opening_and_scrubbing_a_clip_changes_the_frame(page, workdir):
    page.get_by_label("clip file").fill(str(ROOT / "clips" / "smile.toml"))
    page.get_by_role("button", name="open clip").click()
    frame = page.get_by_label("clip frame")
    frame.wait_for(state="visible", timeout=WAIT)
    time.sleep(0.5)
    before = face_src(page)
    frame.fill("45")
    after = wait_new_face(page, before)
    assert changed(before, after) > 0.003
    page.screenshot(path=workdir / "studio-clip.png")
    page.get_by_role("button", name="play").click()
    wait_until(lambda: int(frame.input_value()) > 50)
    page.get_by_role("button", name="pause").click()
    time.sleep(0.5)
    stopped = frame.input_value()
    time.sleep(0.5)
    assert frame.input_value() == stopped


def test_render_a_clip_to_video_from_the_page(page, workdir):
    page.get_by_label("clip file").fill(str(workdir / "short.toml"))
    page.get_by_role("button", name="open clip").click()
    page.get_by_label("video file").fill(str(workdir / "short.mp4"))
    page.get_by_role("button", name="render video").click()
    page.wait_for_function("() => document.querySelector('[aria-label=\"video message\"]')"
                           ".innerText.startsWith('wrote')", timeout=120_000)
    assert (workdir / "short.mp4").stat().st_size > 1000
    assert not [p for p in workdir.iterdir() if p.name.startswith(".short")]


def view_text(page) -> str:
    """The server's account of what the picture was drawn with."""
    return page.get_by_label("view", exact=True).inner_text()


def test_view_and_light_controls_reach_the_server(page, workdir):
    page.get_by_label("azimuth", exact=True).fill("0")
    wait_until(lambda: view_text(page).startswith("azimuth 0,"))
    before = face_src(page)
    page.get_by_label("azimuth", exact=True).fill("25")
    turned = wait_new_face(page, before)
    wait_until(lambda: view_text(page).startswith("azimuth 25, elevation 0,"))
    assert changed(before, turned) > 0.02
    save(workdir, "view-azimuth", turned)
    page.get_by_label("key light", exact=True).fill("0.3")
    dim = wait_new_face(page, turned)
    wait_until(lambda: view_text(page).endswith("key light 0.30"))
    centre = (slice(160, 320), slice(220, 420))            # the face, lit by the key
    assert picture(dim)[centre].mean() < picture(turned)[centre].mean() - 5
    page.get_by_label("distance", exact=True).fill("2")
    far = wait_new_face(page, dim)
    wait_until(lambda: "distance 2.00" in view_text(page))
    assert changed(dim, far) > 0.02
    page.screenshot(path=workdir / "studio-view.png")
    page.get_by_label("key light", exact=True).fill("1")
    page.get_by_label("distance", exact=True).fill("1")
    page.get_by_label("azimuth", exact=True).fill("0")
    wait_until(lambda: view_text(page) == "azimuth 0, elevation 0, distance 1.00, key light 1.00")
    # a clip keying render DOFs plays with them, as in facer play
    (workdir / "lights.toml").write_text(
        'name = "lights"\nfps = 10\nrange = [0.0, 1.0]\n\n[[channel]]\ntarget = "light.key"\n'
        'keys = [[0.0, 1.0], [1.0, 0.3]]\n\n[[channel]]\ntarget = "camera.azimuth"\n'
        'keys = [[0.0, 0.0], [1.0, 30.0]]\n')
    page.get_by_label("clip file").fill(str(workdir / "lights.toml"))
    page.get_by_role("button", name="open clip").click()
    wait_until(lambda: page.get_by_text("lights: 11 frames").count() == 1)
    time.sleep(0.5)
    before = face_src(page)
    page.get_by_label("clip frame").fill("10")
    wait_until(lambda: view_text(page) == "azimuth 30, elevation 0, distance 1.00, key light 0.30")
    assert changed(before, face_src(page)) > 0.02


def test_a_second_studio_on_the_port_gets_a_clear_error(server, workdir):
    done = subprocess.run([sys.executable, "-m", "facer", "studio", "--no-browser", "--port",
                           str(server.port)], cwd=workdir, env=_env(), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    assert f"port {server.port}" in done.stderr and "already in use" in done.stderr


def test_ctrl_c_stops_the_server_cleanly(server, page):
    assert server.stop() == 0
    assert any("stopped" in line for line in server.errors), "".join(server.errors)
    assert not any("Traceback" in line for line in server.errors), "".join(server.errors)
    with socket.socket() as s:  # the port is free again (for a server, which reuses it)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", server.port))
