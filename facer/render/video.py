"""Write images and videos: PNG stills, mp4 / webm / gif, or a folder of PNG frames.

Frames **stream** to the encoder: each ``(H, W, 3) uint8`` image is piped to ffmpeg (the static
binary imageio-ffmpeg ships; no system ffmpeg needed) as soon as it is rendered, so memory stays
flat however long the clip. Three things run at once, each bounded so memory stays flat:

    rig thread       chunks of frames evaluated ahead       (render_clip; PREFETCH_CHUNKS ahead)
    calling thread   scene update -> render -> read back
    writer thread    images piped to ffmpeg                 (VideoWriter; QUEUE_FRAMES queued)
    ffmpeg process   encoding

so a pipe write that waits for ffmpeg never stalls rendering, and the rig, the rasteriser and
the encoder share the cores. Frames keep their order (one FIFO each); an error in any stage
stops the others and is raised in the calling thread.

Outputs are written to a temporary file (or folder) beside the target and renamed only when
complete (:func:`facer.io.atomic.atomic_path`): a failed or interrupted render leaves any
previous file intact and no partial file behind.

Formats, chosen by the target's suffix (a path ending in ``/``, without a suffix, or naming an
existing folder is a folder of ``frame_000000.png`` ...):

    .mp4   H.264 (libx264, preset veryfast, yuv420p, +faststart); crf = 35 - 2*quality
    .webm  VP9 (libvpx-vp9, realtime, row-mt);                     crf = 50 - 3*quality
    .gif   a palette per frame (palettegen stats_mode=single + paletteuse), looping;
           colours = 32 + 224*(quality-1)/9
    folder PNG frames (lossless; quality ignored)

``quality`` is 1..10 (10 best), default 7. mp4 and webm need width and height that are
multiples of 16 (the codec's macro blocks; players mishandle other sizes): :func:`video_size`
rounds a requested size to the nearest multiple of 16 and callers render at that size, so the
encoder never rescales. GIF and PNG keep the exact size.

Determinism: the same frames give the same bytes (ffmpeg runs with ``-fflags +bitexact``, no
metadata, x264 and VP9 are deterministic with a fixed thread count).
"""

from __future__ import annotations

import contextlib
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import weakref
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from facer.errors import FacerError, RenderError, ShapeError

__all__ = ["VIDEO_FORMATS", "IMAGE_FORMATS", "video_format", "image_format", "video_size",
           "VideoWriter", "write_video", "write_png", "write_image", "render_clip"]

#: Still images by suffix: the format each is written in (through imageio's Pillow plugin).
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".webp": "WebP",
                 ".tif": "TIFF", ".tiff": "TIFF"}

VIDEO_FORMATS = ("mp4", "webm", "gif", "png")
QUEUE_FRAMES = 4      # images waiting for the pipe to ffmpeg, at most
PREFETCH_CHUNKS = 2   # chunks of frames evaluated ahead of the one rendering, at most
_MACRO = 16
_THREADS = "2"


def video_format(path: str | os.PathLike[str]) -> str:
    """The format a target path asks for: 'mp4', 'webm', 'gif' or 'png' (a folder of frames)."""
    text = os.fspath(path)
    p = Path(text)
    if text.endswith(("/", os.sep)) or p.is_dir() or not p.suffix:
        return "png"
    suffix = p.suffix.lower().lstrip(".")
    if suffix in ("mp4", "m4v", "mov"):
        return "mp4"
    if suffix in ("webm", "gif"):
        return suffix
    raise FacerError(f"{text}: expected a video file ending in .mp4, .webm or .gif, or a folder "
                     f"(ending in '/'), got suffix '.{suffix}'")


def video_size(size: tuple[int, int], fmt: str) -> tuple[int, int]:
    """The size frames must have for ``fmt``: mp4/webm round to the nearest multiple of 16."""
    w, h = int(size[0]), int(size[1])
    if fmt in ("mp4", "webm"):
        w = max(_MACRO, int(round(w / _MACRO)) * _MACRO)
        h = max(_MACRO, int(round(h / _MACRO)) * _MACRO)
    return w, h


def check_quality(quality: float) -> float:
    q = float(quality)
    if not 1.0 <= q <= 10.0:
        raise FacerError(f"quality: expected a number in 1..10 (10 best), got {quality!r}")
    return q


def _encoder_args(fmt: str, quality: float) -> list[str]:
    q = check_quality(quality)
    bitexact = ["-fflags", "+bitexact", "-flags:v", "+bitexact", "-map_metadata", "-1"]
    if fmt == "mp4":
        return ["-c:v", "libx264", "-preset", "veryfast", "-crf", f"{35 - 2 * q:g}",
                "-pix_fmt", "yuv420p", "-threads", _THREADS, "-movflags", "+faststart",
                *bitexact, "-f", "mp4"]
    if fmt == "webm":
        return ["-c:v", "libvpx-vp9", "-crf", f"{round(50 - 3 * q)}", "-b:v", "0",
                "-deadline", "realtime", "-cpu-used", "8", "-row-mt", "1",
                "-threads", _THREADS, "-pix_fmt", "yuv420p", *bitexact, "-f", "webm"]
    if fmt == "gif":
        colours = int(round(32 + 224 * (q - 1) / 9))
        graph = (f"split[a][b];[a]palettegen=stats_mode=single:max_colors={colours}[p];"
                 f"[b][p]paletteuse=new=1:dither=bayer:bayer_scale=3")
        return ["-filter_complex", graph, "-loop", "0", *bitexact, "-f", "gif"]
    if fmt == "png":
        return ["-c:v", "png", "-pix_fmt", "rgb24", "-start_number", "0", *bitexact,
                "-f", "image2"]
    raise FacerError(f"unknown video format {fmt!r}; known: {', '.join(VIDEO_FORMATS)}")


class VideoWriter:
    """Stream ``(H, W, 3) uint8`` frames to a video file or PNG folder, atomically.

        with VideoWriter("out.mp4", (640, 480), fps=30) as video:
            for image in images:
                video.write(image)

    ``size`` must already suit the format (see :func:`video_size`); a frame of another size is
    an error. Leaving the ``with`` block through an exception (or calling :meth:`abort`) stops
    the encoder and deletes the temporary output; the previous file, if any, is untouched.

    :meth:`write` queues the image (up to :data:`QUEUE_FRAMES`) for a writer thread that pipes
    it to ffmpeg, so the caller goes on rendering while ffmpeg takes the frame; an ffmpeg
    failure is raised by the next :meth:`write` or by :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike[str], size: tuple[int, int], fps: float,
                 quality: float = 7, fmt: str | None = None) -> None:
        self.path = Path(path)
        self.format = fmt or video_format(path)
        self.size = (int(size[0]), int(size[1]))
        if video_size(self.size, self.format) != self.size:
            raise ShapeError(f"{self.path}: {self.format} needs width and height that are "
                             f"multiples of 16, got {self.size[0]}x{self.size[1]}; "
                             f"use video_size() to round")
        self.fps = float(fps)
        if not (0.0 < self.fps <= 1000.0):
            raise FacerError(f"fps: expected a number in (0, 1000], got {fps!r}")
        self.frames = 0
        self._args = _encoder_args(self.format, quality)
        self._stack = contextlib.ExitStack()
        self._proc: subprocess.Popen | None = None
        self._log = None
        self._tmp: Path | None = None
        self._closed = False
        self._pipe: _Pipe | None = None
        try:
            self._open()
        except BaseException:
            self._stack.close()
            raise
        self._pipe = _Pipe(self._proc.stdin)
        # a writer dropped without close() or abort() still lets its thread (and so ffmpeg) end
        weakref.finalize(self, self._pipe.stop).atexit = False

    # -- opening: a temporary target beside the real one ----------------------------------

    def _open(self) -> None:
        import imageio_ffmpeg

        if self.format == "png":
            self._tmp = Path(self._stack.enter_context(_atomic_folder(self.path)))
            out = str(self._tmp / "frame_%06d.png")
        else:
            from facer.io.atomic import atomic_path

            self._tmp = self._stack.enter_context(atomic_path(self.path))
            _public(self._tmp, 0o666)
            out = str(self._tmp)
        w, h = self.size
        fps = _fps_arg(self.fps)
        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-hide_banner", "-loglevel", "error",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", fps, "-i", "-",
               "-an", *self._args, "-r", fps, out]
        self._log = self._stack.enter_context(tempfile.TemporaryFile())
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                      stderr=self._log)
        self._cmd = cmd

    # -- writing ----------------------------------------------------------------------------

    def write(self, image: np.ndarray, copy: bool = True) -> None:
        """Queue one ``(H, W, 3) uint8`` frame for the encoder.

        The image is copied unless ``copy=False`` says the caller will not change it again
        (what :meth:`Scene.render <facer.render.scene.Scene.render>` returns is new each time).
        """
        if self._closed:
            raise RenderError(f"{self.path}: the video is already closed")
        w, h = self.size
        if image.shape != (h, w, 3) or image.dtype != np.uint8:
            raise ShapeError(f"{self.path}: frame {self.frames}: expected a ({h}, {w}, 3) uint8 "
                             f"image, got {image.dtype} {image.shape}")
        if self._pipe.failed is not None:
            self._raise_failed()
        image = np.array(image, order="C", copy=True) if copy else np.ascontiguousarray(image)
        if not self._pipe.put(image):
            self._raise_failed()
        self.frames += 1

    def _raise_failed(self):
        self._proc.wait()
        raise RenderError(f"{self.path}: ffmpeg stopped at frame {self._pipe.piped}: "
                          f"{self._ffmpeg_said()}")

    def close(self) -> Path:
        """Finish encoding and move the output into place; returns the path written."""
        if self._closed:
            return self.path
        self._closed = True
        try:
            if self.frames == 0:
                raise RenderError(f"{self.path}: no frames were written")
            self._pipe.stop()  # every queued frame has been piped
            if self._pipe.failed is not None:
                self._raise_failed()
            self._proc.stdin.close()
            code = self._proc.wait()
            if code != 0:
                raise RenderError(f"{self.path}: ffmpeg failed (exit status {code}): "
                                  f"{self._ffmpeg_said()}")
        except BaseException as err:
            self._kill()
            self._stack.__exit__(type(err), err, err.__traceback__)
            raise
        self._stack.close()  # renames the temporary output onto the target
        return self.path

    def abort(self) -> None:
        """Stop the encoder and delete the temporary output; the target is left as it was."""
        if self._closed:
            return
        self._closed = True
        self._kill()
        err = RenderError("aborted")
        with contextlib.suppress(RenderError):
            self._stack.__exit__(RenderError, err, None)

    def _kill(self) -> None:
        proc = self._proc
        if proc is None:
            return
        if proc.poll() is None:
            proc.kill()  # a pipe write the writer thread is blocked in fails at once
        proc.wait()
        if self._pipe is not None:
            self._pipe.stop()
        with contextlib.suppress(OSError, ValueError):
            proc.stdin.close()

    def _ffmpeg_said(self) -> str:
        self._log.seek(0)
        text = self._log.read().decode("utf-8", "replace").strip()
        return " / ".join(text.splitlines()[-3:]) or "no message"

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, kind, err, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()


class _Pipe:
    """A writer thread: queued images -> a pipe (ffmpeg's stdin), in order.

    ``put`` waits while :data:`QUEUE_FRAMES` images are queued and returns False once the pipe
    has failed (``failed`` says why, ``piped`` counts the images written). ``stop`` lets the
    thread write what is queued and end. The thread holds only the queue and the pipe.
    """

    def __init__(self, stream) -> None:
        self.stream = stream
        self.queue: queue.Queue = queue.Queue(maxsize=QUEUE_FRAMES)
        self.piped = 0
        self.failed: str | None = None
        self.thread = threading.Thread(target=self._run, name="facer-video-writer",
                                       daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            image = self.queue.get()
            if image is None:
                return
            if self.failed is not None:
                continue  # the pipe is gone: drain, so put() never waits on a full queue
            try:
                self.stream.write(image.data)
                self.piped += 1
            except (OSError, ValueError) as err:  # BrokenPipeError, a closed stream
                self.failed = f"{type(err).__name__}: {err}"

    def put(self, image: np.ndarray) -> bool:
        while self.failed is None:
            try:
                self.queue.put(image, timeout=0.25)
                return True
            except queue.Full:
                if not self.thread.is_alive():
                    self.failed = "the writer thread ended"
        return False

    def stop(self) -> None:
        """Write what is queued, then end the thread (idempotent)."""
        while self.thread.is_alive():
            try:
                self.queue.put(None, timeout=0.25)
                break
            except queue.Full:
                continue
        self.thread.join()


def _public(path: Path, mode: int) -> None:
    """Give a temporary output the permissions a normally created file would have.

    (``mkstemp`` / ``mkdtemp`` create private files; the rename would keep that.)
    """
    umask = os.umask(0)
    os.umask(umask)
    with contextlib.suppress(OSError):
        os.chmod(path, mode & ~umask)


def _fps_arg(fps: float) -> str:
    from fractions import Fraction

    return str(Fraction(fps).limit_denominator(1001))


@contextlib.contextmanager
def _atomic_folder(target: Path) -> Iterator[Path]:
    """Like atomic_path, for a folder of frames: fill a temporary folder, then swap it in.

    An existing target is replaced only if it holds nothing but ``frame_*.png`` files (so a
    mistyped ``-o`` never deletes someone's folder).
    """
    target = Path(target)
    if target.exists():
        if not target.is_dir():
            raise FacerError(f"{target}: exists and is not a folder")
        other = [p.name for p in target.iterdir()
                 if not (p.name.startswith("frame_") and p.suffix == ".png")]
        if other:
            shown = ", ".join(sorted(other)[:5]) + (" ..." if len(other) > 5 else "")
            raise FacerError(f"{target}: refusing to replace a folder that holds other files "
                             f"({shown}); choose an empty or new folder")
    from facer.io.atomic import remove_stale_parts

    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_parts(target)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".part",
                                    dir=parent))
    except OSError as err:
        raise FacerError(f"{target}: cannot write: {err.strerror or err}") from None
    _public(tmp, 0o777)
    try:
        yield tmp
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=parent))
            old.rmdir()
            os.replace(target, old)
            try:
                os.replace(tmp, target)
            except BaseException:
                os.replace(old, target)
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_video(path: str | os.PathLike[str], images: Iterable[np.ndarray], fps: float,
                quality: float = 7, size: tuple[int, int] | None = None) -> Path:
    """Stream ``images`` (an iterable of ``(H, W, 3) uint8``) to ``path``; returns the path.

    ``size`` defaults to the first image's size, which must suit the format (see
    :func:`video_size`).
    """
    it = iter(images)
    try:
        first = next(it)
    except StopIteration:
        raise RenderError(f"{path}: no frames to write") from None
    if size is None:
        size = (first.shape[1], first.shape[0])
    with VideoWriter(path, size, fps, quality) as video:
        video.write(first)
        for image in it:
            video.write(image)
    return Path(path)


def image_format(path: str | os.PathLike[str]) -> str:
    """The still-image format a target's suffix names (:data:`IMAGE_FORMATS`); any other
    suffix, or none, is refused with the list."""
    from facer.errors import FormatError

    suffix = Path(path).suffix.lower()
    if suffix not in IMAGE_FORMATS:
        got = f"'{Path(path).suffix}'" if suffix else "no suffix"
        raise FormatError(f"expected an image file ending in {', '.join(IMAGE_FORMATS)}, got "
                          f"{got}", path)
    return IMAGE_FORMATS[suffix]


def write_image(path: str | os.PathLike[str], image: np.ndarray, quality: int = 92) -> Path:
    """Write one ``(H, W, 3) uint8`` image in the format its suffix names (PNG, JPEG, WebP,
    TIFF; ``quality`` 1..100 for JPEG and WebP), atomically; returns the path."""
    import imageio.v3 as iio

    from facer.io.atomic import atomic_path

    fmt = image_format(path)
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
        raise ShapeError(f"{path}: expected an (H, W, 3) uint8 image, got "
                         f"{image.dtype} {image.shape}")
    if fmt == "PNG":
        return write_png(path, image)
    options = {"quality": int(quality)} if fmt in ("JPEG", "WebP") else {}
    suffix = Path(path).suffix.lower()
    with atomic_path(path) as tmp:
        _public(tmp, 0o666)
        iio.imwrite(tmp, np.ascontiguousarray(image[..., :3] if fmt == "JPEG" else image),
                    extension=suffix, plugin="pillow", **options)
    return Path(path)


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> Path:
    """Write one ``(H, W, 3) uint8`` image as PNG, atomically; returns the path."""
    from PIL import Image

    from facer.io.atomic import atomic_path

    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4) or image.dtype != np.uint8:
        raise ShapeError(f"{path}: expected an (H, W, 3) uint8 image, got "
                         f"{image.dtype} {image.shape}")
    with atomic_path(path, suffix=".png") as tmp:
        _public(tmp, 0o666)
        Image.fromarray(np.ascontiguousarray(image)).save(tmp, format="PNG", compress_level=6)
    return Path(path)


def render_clip(scene, chunks: Iterable, path: str | os.PathLike[str], fps: float,
                quality: float = 7, progress=None, prefetch: int = PREFETCH_CHUNKS) -> Path:
    """Render a stream of ``(times, Frame)`` chunks through ``scene`` into a video.

    ``scene`` must already have the size the format needs (:func:`video_size`), and its
    ``render(frames, i)`` must return a new image each call (as ``Scene.render`` does: the
    image is queued for the encoder, not copied). ``chunks`` is iterated in a thread, up to
    ``prefetch`` chunks ahead of the one rendering (0: in the calling thread), so the rig
    evaluates the next frames while this one renders; each chunk's Frame must own its arrays
    (``Character.evaluate`` returns new ones each call). ``progress`` is an optional object with
    ``update(n)`` (e.g. :class:`facer.progress.Progress`).
    Returns the path written; on any error (or Ctrl-C) the previous file is left intact.
    """
    with VideoWriter(path, scene.size, fps, quality) as video, \
            _Prefetch(chunks, prefetch) as ahead:
        for _times, frames in ahead:
            for i in range(len(frames)):
                video.write(scene.render(frames, i), copy=False)
                if progress is not None:
                    progress.update(1)
    return Path(path)


class _Prefetch:
    """Iterate ``items`` in a thread, at most ``depth`` items ahead of the consumer.

        with _Prefetch(player.chunks(), 2) as ahead:
            for chunk in ahead: ...

    Items arrive in order; an exception raised by the iteration is raised in the consumer
    (with its traceback). Leaving the ``with`` block early stops the thread after the item it
    is working on. ``depth = 0`` iterates in the consumer's thread.
    """

    def __init__(self, items: Iterable, depth: int) -> None:
        self._items = iter(items)
        self.depth = max(0, int(depth))
        self._stop = threading.Event()
        self._queue: queue.Queue = queue.Queue(maxsize=max(1, self.depth))
        self._thread: threading.Thread | None = None

    def __enter__(self) -> _Prefetch:
        if self.depth:
            self._thread = threading.Thread(target=self._run, name="facer-prefetch",
                                            daemon=True)
            self._thread.start()
        return self

    def _run(self) -> None:
        try:
            for item in self._items:
                if not self._offer((True, item)):
                    return
        except BaseException as err:  # raised again in the consumer
            self._offer((False, err))
            return
        self._offer((False, None))

    def _offer(self, message) -> bool:
        while not self._stop.is_set():
            try:
                self._queue.put(message, timeout=0.25)
                return True
            except queue.Full:
                continue
        return False

    def __iter__(self) -> Iterator:
        if self._thread is None:
            yield from self._items
            return
        while True:
            ok, value = self._queue.get()
            if ok:
                yield value
            elif value is None:
                return
            else:
                raise value

    def __exit__(self, *exc) -> None:
        thread, self._thread = self._thread, None
        if thread is not None:
            self._stop.set()
            while thread.is_alive():  # free a put() the thread may be waiting in
                with contextlib.suppress(queue.Empty):
                    self._queue.get(timeout=0.05)
            thread.join()
        close = getattr(self._items, "close", None)  # a generator: run its cleanup now
        if close is not None:
            close()
