"""``facer studio``: author presets and scrub clips in the browser, the face rendered live.

A local web app (trame, a Vuetify page) on facer's own rendering: the server draws the face
with :class:`facer.render.scene.Scene` and pushes JPEG pictures to the page. Three parts:

* :mod:`facer.studio.model`: what is edited (AU sliders, FACS code, emotion plane, presets,
  clips) as plain Python over a Character; no web or VTK imports;
* :mod:`facer.studio.pipeline`: DOF values -> rig -> Scene -> JPEG;
* :mod:`facer.studio.layout` and :mod:`facer.studio.app`: the page and the trame server that
  binds it to the model and the pipeline.

The web parts need the ``studio`` extra (``pip install 'facer[studio]'``); :func:`require`
says so when it is missing.
"""

from __future__ import annotations

from facer.errors import FacerError

__all__ = ["require", "EXTRA_MODULES"]

#: module -> the distribution that provides it, for the studio extra.
EXTRA_MODULES = {"trame": "trame", "trame_vuetify": "trame-vuetify"}


def require() -> None:
    """Raise a FacerError naming the install command if the studio extra is missing."""
    import importlib.util

    missing = [dist for mod, dist in EXTRA_MODULES.items()
               if importlib.util.find_spec(mod) is None]
    if missing:
        raise FacerError(f"facer studio needs the 'studio' extra (missing: "
                         f"{', '.join(missing)}); install it with: pip install 'facer[studio]'")
