"""The studio server: trame state and callbacks between the page, the model and the pipeline.

    studio = Studio(character, presets_folder, presets, animations=())
    studio.serve(host="127.0.0.1", port=8080, open_browser=True)   # blocks until Ctrl-C

Every edit from the page (a slider, the code, a click on the plane, a preset, a clip frame)
changes the :class:`~facer.studio.model.StudioModel` and marks the face dirty; one render task
on the server's event loop draws the newest state, pushes the picture, and draws again if more
edits came in meanwhile. Edits arriving faster than pictures are made are so coalesced (a fast
drag shows the latest pose, never a backlog). Videos render in a thread with their own scene;
their progress is pushed a few times a second.
"""

from __future__ import annotations

import asyncio
import math
import threading
import time
from pathlib import Path

from facer.emotion import METHODS
from facer.errors import FacerError
from facer.studio.layout import build_layout, state_key
from facer.studio.model import StudioModel

__all__ = ["Studio", "port_free", "busy_port"]

#: Arrow keys on the emotion plane move the point this far.
KEY_STEP = 0.05
#: Degrees of orbit per pixel dragged on the face.
ORBIT_PER_PX = 0.5


def port_free(host: str, port: int) -> bool:
    """True if a server could listen on ``host:port`` now."""
    import socket

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        # as the server will: a port whose last connections linger in TIME_WAIT is free
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def busy_port(host: str, port: int) -> FacerError:
    """The error for a port another server listens on."""
    return FacerError(f"port {port} on {host} is already in use (another facer studio, or "
                      f"another server); choose another with --port N")


class _Cancelled(Exception):
    pass


class _VideoProgress:
    """``update(n)`` counter for :func:`facer.render.video.render_clip`; raises to abort."""

    def __init__(self, total: int, stop: threading.Event) -> None:
        self.total, self.done, self.stop = total, 0, stop

    def update(self, n: int = 1) -> None:
        self.done += n
        if self.stop.is_set():
            raise _Cancelled


class Studio:
    """One face in the studio; see the module docstring.

    Parameters
    ----------
    character : the face.        presets_folder : where presets are read and saved.
    presets : ``{name: Preset}`` of that folder.      animations : the face file's own ones.
    size : (width, height) of the pictures.      warnings : messages to show on the page.
    """

    def __init__(self, character, presets_folder: Path | None, presets, animations=(),
                 size=(640, 480), warnings=()) -> None:
        from trame.app import get_server

        from facer.render.options import CAMERAS
        from facer.studio.pipeline import FacePipeline

        self.model = StudioModel(character, presets_folder, presets, animations)
        self.pipe = FacePipeline(character, size=size)
        self.server = server = get_server(f"facer-studio-{id(self)}", client_type="vue3")
        self.state = state = server.state
        self._dirty = False
        self._render_task = None
        self._play_task = None
        self._video_stop = threading.Event()
        self._video_thread = None
        self.last_push = 0.0  # perf_counter of the last picture pushed
        self._cameras = dict(CAMERAS)

        m = self.model
        state.update({
            "image": "", "status": "", "code": m.code(), "code_error": "",
            "au_text": {k: m.letter(k) for k in m.values},
            "cameras": list(CAMERAS), "camera": "front", "azimuth": 0, "elevation": 0,
            "methods": list(METHODS),
            "method": m.method, "plane_points": m.plane_points(), "plane_mark": None,
            "plane_text": "click or drag on the plane", "plane_weights": [],
            "preset_names": sorted(m.presets), "preset": None, "variant_names": [],
            "variant": None, "preset_name": "", "valence": "0", "arousal": "0",
            "preset_source": "", "preset_description": "",
            "preset_error": "\n".join(str(w) for w in warnings), "preset_message": "",
            "clip_path": "", "clip_error": "", "clip_frames": 0, "clip_frame": 0,
            "clip_info": "", "clip_playing": False, "animation_names": sorted(m.animations),
            "animation": None, "video_path": "", "video_progress": 0, "video_busy": False,
            "video_message": "",
        })
        for key, value in m.values.items():
            state[state_key(key)] = value
        for key, split in m.split.items():
            state[f"split_{key}"] = split
        self._bind()
        build_layout(server, m)

    # -- binding -------------------------------------------------------------------------
    def _bind(self) -> None:
        state, ctrl, m = self.state, self.server.controller, self.model
        au_states = [state_key(k) for k in m.values]

        @state.change(*au_states)
        def _on_sliders(**kw):
            changed = False
            for key in m.values:
                v = kw.get(state_key(key))
                if isinstance(v, (int, float)) and float(v) != m.values[key]:
                    changed |= m.set_value(key, float(v))
            if changed:
                self._leave_plane()
                self._sync_aus()
                self._touch()

        @state.change(*[f"split_{k}" for k in m.split])
        def _on_split(**kw):
            for key in m.split:
                want = bool(kw.get(f"split_{key}"))
                if want != m.split[key]:
                    m.set_split(key, want)
                    self._sync_aus()
                    self._touch()

        @state.change("code")
        def _on_code(code, **_):
            try:
                changed = m.set_code(code or "")
            except FacerError as err:
                state.code_error = str(err)
                return
            state.code_error = ""
            if changed:
                self._leave_plane()
                self._sync_aus(keep_code=True)
                self._touch()

        @state.change("camera")
        def _on_camera(camera, **_):
            az, el = self._cameras.get(camera, (state.azimuth, state.elevation))
            state.azimuth, state.elevation = az, el

        @state.change("azimuth", "elevation")
        def _on_orbit(azimuth, elevation, **_):
            try:
                az, el = float(azimuth), float(elevation)
            except (TypeError, ValueError):
                return
            if (az, el) != tuple(self.pipe.scene.camera):
                self.pipe.set_camera((az, min(80.0, max(-80.0, el))))
                self._touch()

        @ctrl.trigger("orbit")
        def _orbit(dx, dy):
            az = (float(state.azimuth) + ORBIT_PER_PX * float(dx) + 180.0) % 360.0 - 180.0
            el = min(80.0, max(-80.0, float(state.elevation) + ORBIT_PER_PX * float(dy)))
            state.azimuth, state.elevation = round(az, 1), round(el, 1)

        @state.change("method")
        def _on_method(method, **_):
            if method != m.method:
                m.set_method(method)
                if m.source == "plane":
                    self._sync_plane()
                    self._touch()

        @ctrl.trigger("plane_pick")
        def _pick(x, y, width, height):  # pixels from the plane's top left corner
            try:
                v, a = 2.0 * float(x) / float(width) - 1.0, 1.0 - 2.0 * float(y) / float(height)
            except (TypeError, ValueError, ZeroDivisionError):
                return
            self._pick(v, a)

        @ctrl.trigger("plane_key")
        def _key(key):
            v, a = m.point or (0.0, 0.0)
            dv, da = {"ArrowLeft": (-1, 0), "ArrowRight": (1, 0), "ArrowUp": (0, 1),
                      "ArrowDown": (0, -1)}.get(key, (0, 0))
            if dv or da:
                self._pick(v + dv * KEY_STEP, a + da * KEY_STEP)

        @state.change("preset", "variant")
        def _on_preset(preset, variant, **_):
            if not preset or preset not in m.presets:
                state.variant_names = []
                return
            p = m.presets[preset]
            names = list(p.variants)
            if state.variant_names != names:
                state.variant_names = names
            try:
                m.load_preset(preset, variant if variant in p.variants else None)
            except FacerError as err:
                state.preset_error = str(err)
                return
            state.preset_name, state.preset_source = p.name, p.source
            state.preset_description = p.description
            state.valence, state.arousal = f"{p.at[0]:g}", f"{p.at[1]:g}"
            self._leave_plane()
            state.plane_mark = list(p.at)
            state.plane_text = f"{p.name}: valence {p.at[0]:+.2f}  arousal {p.at[1]:+.2f}"
            state.preset_error = ""
            self._sync_aus()
            self._touch()

        @ctrl.trigger("save_preset")
        def _save():
            state.preset_message = ""
            try:
                at = (_number(state.valence, "valence"), _number(state.arousal, "arousal"))
                preset = m.new_preset(state.preset_name or "", at, state.preset_source or "",
                                      state.preset_description or "")
                path = m.save_preset(preset)
            except FacerError as err:
                state.preset_error = str(err)
                return
            state.preset_error = ""
            state.preset_message = f"wrote {path}: {preset.name} at {preset.at}: {preset.code}"
            state.preset_names = sorted(m.presets)
            state.plane_points = m.plane_points()

        @ctrl.trigger("open_clip")
        def _open():
            self._open_clip(state.clip_path or "")

        @state.change("animation")
        def _on_animation(animation, **_):
            if animation:
                self._open_clip(animation)

        @state.change("clip_frame")
        def _on_frame(clip_frame, **_):
            if m.player is None or not isinstance(clip_frame, (int, float)):
                return
            if int(clip_frame) != m.frame or m.source != "clip":
                m.set_frame(int(clip_frame))
                self._touch()

        @ctrl.trigger("play")
        def _play():
            if m.player is None:
                return
            if state.clip_playing:
                state.clip_playing = False
                return
            state.clip_playing = True
            self._play_task = asyncio.get_event_loop().create_task(self._play())

        @ctrl.trigger("render_video")
        def _video():
            self._start_video()

        ctrl.on_client_connected.add(self._touch)
        ctrl.on_server_exited.add(self._shutdown)

    # -- state sync ------------------------------------------------------------------------
    def _sync_aus(self, keep_code: bool = False) -> None:
        """Push the model's sliders (and, unless the user's own text says it, the code)."""
        state, m = self.state, self.model
        for key, value in m.values.items():
            if state[state_key(key)] != value:
                state[state_key(key)] = value
        for key, split in m.split.items():
            if state[f"split_{key}"] != split:
                state[f"split_{key}"] = split
        state.au_text = {k: m.letter(k) for k in m.values}
        if not keep_code:
            try:
                same = m.parse_code(state.code or "") == m.aus()
            except FacerError:
                same = False
            if not same:
                state.code = m.code()
                state.code_error = ""

    def _leave_plane(self) -> None:
        """The face no longer shows a point of the plane: its marker and weights go."""
        self.state.plane_mark = None
        self.state.plane_text = "click or drag on the plane"
        self.state.plane_weights = []

    def _sync_plane(self) -> None:
        state, m = self.state, self.model
        v, a = m.point
        state.plane_mark = [v, a]
        state.plane_text = f"valence {v:+.2f}  arousal {a:+.2f}"
        state.valence, state.arousal = f"{v:g}", f"{a:g}"
        self._sync_aus()
        state.plane_weights = [[n, f"{w:.2f}"] for n, w in
                               sorted(m.weights.items(), key=lambda kv: -kv[1])]

    def _pick(self, v, a) -> None:
        try:
            self.model.pick((float(v), float(a)))
        except (FacerError, TypeError, ValueError):
            return
        self._sync_plane()
        self._touch()

    def _open_clip(self, what: str) -> None:
        state, m = self.state, self.model
        state.clip_playing = False
        try:
            player = m.open_clip(what)
        except FacerError as err:
            state.clip_error = str(err)
            return
        state.clip_error = ""
        self._leave_plane()
        state.clip_frames = len(player)
        state.clip_frame = 0
        state.clip_info = (f"{player.clip.name}: {len(player)} frames at {player.fps:g} fps "
                           f"({player.duration:.2f} s)")
        if not state.video_path:
            state.video_path = str(Path.cwd() / f"{player.clip.name}.mp4")
        self._touch()

    # -- rendering -------------------------------------------------------------------------
    def _touch(self, **_) -> None:
        """Mark the face dirty and make sure the render task runs."""
        self._dirty = True
        if self._render_task is None or self._render_task.done():
            self._render_task = asyncio.get_event_loop().create_task(self._render_loop())

    async def _render_loop(self) -> None:
        while self._dirty:
            self._dirty = False
            t0 = time.perf_counter()
            try:
                url = self.pipe.image_url(self.model.dof_values())
            except FacerError as err:
                with self.state:
                    self.state.status = f"error: {err}"
                break
            t = self.pipe.timings
            with self.state:
                self.state.image = url
                self.state.status = (f"rig {t['rig'] * 1e3:.0f} ms  render "
                                     f"{t['render'] * 1e3:.0f} ms  jpeg "
                                     f"{t['encode'] * 1e3:.0f} ms  total "
                                     f"{(time.perf_counter() - t0) * 1e3:.0f} ms")
            self.last_push = time.perf_counter()
            await asyncio.sleep(0)  # let the page's newer edits in before the next picture

    async def _play(self) -> None:
        state, m = self.state, self.model
        player = m.player
        start_frame = m.frame if m.frame < len(player) - 1 else 0
        t0 = time.perf_counter()
        while state.clip_playing and m.player is player:
            i = start_frame + int((time.perf_counter() - t0) * player.fps)
            if i >= len(player):
                if not player.clip.loop:
                    i = len(player) - 1
                    with state:
                        state.clip_frame, state.clip_playing = i, False
                    m.set_frame(i)
                    self._touch()
                    break
                i %= len(player)
            if i != m.frame:
                m.set_frame(i)
                with state:
                    state.clip_frame = i
                self._touch()
            await asyncio.sleep(max(0.005, 0.5 / player.fps))

    def _start_video(self) -> None:
        state, m = self.state, self.model
        if m.player is None:
            state.video_message = "open a clip first"
            return
        if self._video_thread is not None and self._video_thread.is_alive():
            return
        from facer.render.video import video_format

        path = (state.video_path or "").strip()
        try:
            video_format(path)
        except FacerError as err:
            state.video_message = f"error: {err}"
            return
        from facer.player import Player

        player = Player(m.character, m.clip)
        progress = _VideoProgress(len(player), self._video_stop)
        result: dict = {}

        def work():
            from facer.render.scene import Scene
            from facer.render.video import render_clip, video_size

            try:
                size = video_size(self.pipe.size, video_format(path))
                with Scene(m.character, camera=self.pipe.scene.camera, size=size) as scene:
                    result["path"] = render_clip(scene, player.chunks(1), path, player.fps,
                                                 progress=progress)
            except _Cancelled:
                result["error"] = "cancelled"
            except FacerError as err:
                result["error"] = str(err)
            except OSError as err:
                result["error"] = f"{path}: {err.strerror or err}"

        self._video_thread = threading.Thread(target=work, name="facer-studio-video",
                                              daemon=True)
        state.video_busy, state.video_progress = True, 0
        state.video_message = f"rendering {len(player)} frames ..."
        self._video_thread.start()

        async def watch():
            t0 = time.perf_counter()
            while self._video_thread.is_alive():
                await asyncio.sleep(0.2)
                with state:
                    state.video_progress = 100.0 * progress.done / max(progress.total, 1)
            with state:
                state.video_busy = False
                if "path" in result:
                    state.video_progress = 100
                    state.video_message = (f"wrote {result['path']} ({progress.total} frames "
                                           f"in {time.perf_counter() - t0:.1f} s)")
                else:
                    state.video_message = f"error: {result.get('error', 'failed')}"

        asyncio.get_event_loop().create_task(watch())

    # -- life cycle ------------------------------------------------------------------------
    def serve(self, host: str = "127.0.0.1", port: int = 8080, open_browser: bool = True,
              on_ready=None) -> None:
        """Serve the page on ``host:port`` until Ctrl-C (or SIGTERM); ``on_ready(url)`` is called
        once the server listens."""
        import os
        import signal

        if not port_free(host, port):
            raise busy_port(host, port)
        os.environ.setdefault("TRAME_ARGS", "")  # trame must not parse facer's own arguments
        server = self.server

        def ready(**_):
            url = f"http://{host if ':' not in host else f'[{host}]'}:{server.port}/"
            if on_ready is not None:
                on_ready(url)
            if open_browser:
                import webbrowser

                webbrowser.open(url)

        server.controller.on_server_ready.add(ready)

        def stop(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGTERM, stop)
        try:
            server.start(host=host, port=port, open_browser=False, show_connection_info=False,
                         disable_logging=True, timeout=0)
        except KeyboardInterrupt:
            pass
        except OSError as err:
            raise FacerError(f"cannot serve on {host}:{port}: {err.strerror or err}") from None
        finally:
            signal.signal(signal.SIGTERM, previous)
            self._shutdown()

    def _shutdown(self, **_) -> None:
        """Stop a playing clip and a rendering video (its partial file removed), free the
        scene."""
        self.state.clip_playing = False
        self._video_stop.set()
        if self._video_thread is not None:
            self._video_thread.join(timeout=30)
        if self.pipe is not None:
            self.pipe.close()
            self.pipe = None


def _number(text, what: str) -> float:
    from facer.errors import FormatError

    try:
        value = float(str(text).strip())
    except ValueError:
        raise FormatError(f"{what}: expected a number in [-1, 1], got {text!r}") from None
    if not math.isfinite(value):
        raise FormatError(f"{what}: expected a number in [-1, 1], got {text!r}")
    return value

