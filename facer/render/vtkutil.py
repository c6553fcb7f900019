"""VTK plumbing shared by the renderers (:mod:`facer.render.scene`, :mod:`facer.render.masks`):
signals held while VTK renders, VTK errors kept instead of printed, GL blending per draw, the
id array type of cell connectivity."""

from __future__ import annotations

import numpy as np

__all__ = ["blend_setter", "ctrl_c_after_render", "error_collector", "id_array_type"]


class ctrl_c_after_render:
    """Hold Ctrl-C (SIGINT) and SIGTERM while VTK renders and deliver them once the render is
    over.

    VTK calls the scene's Python observers from inside ``Render()``; a KeyboardInterrupt raised
    in one of them makes VTK end the process on the spot ("Caught a Ctrl-C within python,
    exiting program"), so no ``with`` block gets to remove a temporary video or stop ffmpeg.
    While the render runs, a signal is only noted; afterwards the previous handler gets it
    (Python's default raises KeyboardInterrupt here, outside VTK; the command line raises its
    own exception for SIGTERM). Only signals with a Python handler are held. Only the main
    thread can hold signals; elsewhere this does nothing (Python delivers signals to the main
    thread).
    """

    __slots__ = ("previous", "pending")

    def __enter__(self):
        import signal
        import threading

        self.previous, self.pending = {}, []
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                handler = signal.getsignal(sig)
                if callable(handler):  # SIG_IGN / SIG_DFL / None: nothing Python would raise
                    self.previous[sig] = handler
                    signal.signal(sig, self._note)
        return self

    def _note(self, signum, frame) -> None:
        self.pending.append((signum, frame))

    def __exit__(self, *exc) -> None:
        if not self.previous:
            return
        import signal

        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        for signum, frame in self.pending[:1]:
            self.previous[signum](signum, frame)


def blend_setter(scene, blend: bool, write_alpha: bool | None = None):
    """A mapper UpdateShaderEvent observer that turns GL blending on or off for its draw, and,
    when ``write_alpha`` is given, whether the draw writes the alpha channel (a scene that
    draws part ids in its alpha: a part that must not name its pixels keeps what is beneath).

    ``scene`` is a :class:`~facer.render.scene.Scene` (its render window, ``None`` once closed),
    held weakly (the observer lives in VTK, out of Python's cycle collector).
    """
    import weakref

    ref = weakref.ref(scene)
    GL_BLEND = 0x0BE2

    def on_update_shader(obj, event):
        sc = ref()
        win = None if sc is None else sc._win
        if win is not None:
            state = win.GetState()
            if blend:
                state.vtkglEnable(GL_BLEND)
            else:
                state.vtkglDisable(GL_BLEND)
            if write_alpha is not None:
                state.vtkglColorMask(True, True, True, write_alpha)

    return on_update_shader


def error_collector(errors: list[str]):
    """A VTK ErrorEvent observer that keeps the message (VTK would only print it)."""
    from vtkmodules.util.misc import calldata_type
    from vtkmodules.util.vtkConstants import VTK_STRING

    @calldata_type(VTK_STRING)
    def on_error(obj, event, message):
        errors.append(f"{obj.GetClassName()}: {message}")

    return on_error


def id_array_type() -> int:
    from vtkmodules.util.numpy_support import get_vtk_array_type

    return get_vtk_array_type(np.int64)
