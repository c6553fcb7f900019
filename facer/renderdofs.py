"""Render DOFs: the lights, the skin's tint and the camera as DOFs a clip keys like any other.

The DOFs are of kind ``"control"`` (they drive no morph and no joint): the rig resolves and
clamps them with the others, :meth:`facer.character.Character.evaluate` hands every resolved
DOF value to the frame (``Frame.dof_values (T, K)`` named by ``Frame.dof_names``), and the
renderer (:class:`facer.render.scene.Scene`) reads the ones below from each frame it draws.
At their defaults a frame renders exactly as without them.

==========================  =======  ============  ===========================================
DOF                         default  range         meaning
==========================  =======  ============  ===========================================
``light.key`` / ``.fill``   1        0 .. 4        gain on the light's intensity (key 0.95,
/ ``.rim``                                         fill 0.35, rim 0.55 of white at gain 1)
``light.key_r/_g/_b`` ...   the      0 .. 1        the light's colour, sRGB (key warm
                            light's                1, 0.96, 0.90; fill cool 0.86, 0.92, 1;
                                                   rim white)
``skin.tint``               0        0 .. 1        skin (and lips) blended toward the tint
                                                   colour: ``(1 - s) c + s t`` in sRGB
``skin.tint_r/_g/_b``       0.30,    0 .. 1        the tint colour (default: green)
                            0.72,
                            0.36
``camera.azimuth``          0        -180 .. 180   degrees added to the scene's camera
                                                   azimuth (+: toward the subject's left)
``camera.elevation``        0        -85 .. 85     degrees added to its elevation (the sum is
                                                   held inside -89 .. 89)
``camera.distance``         1        0.25 .. 4     times the framed distance (>1: farther)
==========================  =======  ============  ===========================================

The camera DOFs re-aim the camera exactly as :meth:`Scene.set_camera` with the summed angles
would (framed from the bind pose for that direction), so ``camera.azimuth = 35`` on a front
camera is the picture of ``--camera 35,0``.

A character gets these DOFs with :func:`with_render_dofs` (``facer play`` adds them to every
face, so any clip may key them). The identity morph (:mod:`facer.identity.morph`) uses the
same path for colours: its DOF's value, read from the frame, blends each part's material
colour from the first identity's to the second's.
"""

from __future__ import annotations

import copy

import numpy as np

from facer.dof import DOF, DOFSet

__all__ = ["RENDER_DOFS", "RENDER_DOF_NAMES", "LIGHT_NAMES", "with_render_dofs",
           "render_values", "is_render_dof"]

LIGHT_NAMES = ("key", "fill", "rim")
#: The three lights' colours (sRGB) and intensities at gain 1, as the scene draws them.
LIGHT_COLOURS = {"key": (1.0, 0.96, 0.90), "fill": (0.86, 0.92, 1.0), "rim": (1.0, 1.0, 1.0)}
LIGHT_INTENSITIES = {"key": 0.95, "fill": 0.35, "rim": 0.55}
TINT_COLOUR = (0.30, 0.72, 0.36)


def _dofs() -> tuple[DOF, ...]:
    out = []
    for light in LIGHT_NAMES:
        out.append(DOF(f"light.{light}", 1.0, 0.0, 4.0, "control"))
        for c, v in zip("rgb", LIGHT_COLOURS[light]):
            out.append(DOF(f"light.{light}_{c}", v, 0.0, 1.0, "control"))
    out.append(DOF("skin.tint", 0.0, 0.0, 1.0, "control"))
    for c, v in zip("rgb", TINT_COLOUR):
        out.append(DOF(f"skin.tint_{c}", v, 0.0, 1.0, "control"))
    out.append(DOF("camera.azimuth", 0.0, -180.0, 180.0, "control"))
    out.append(DOF("camera.elevation", 0.0, -85.0, 85.0, "control"))
    out.append(DOF("camera.distance", 1.0, 0.25, 4.0, "control"))
    return tuple(out)


#: The render DOFs, in the order :func:`render_values` returns their columns.
RENDER_DOFS: tuple[DOF, ...] = _dofs()
RENDER_DOF_NAMES: tuple[str, ...] = tuple(d.name for d in RENDER_DOFS)
DEFAULTS = np.array([d.default for d in RENDER_DOFS], dtype=np.float64)


def is_render_dof(name: str) -> bool:
    return name in RENDER_DOF_NAMES


def with_render_dofs(character):
    """``character`` with the render DOFs added to its rig (a shallow copy; the DOFs it has
    already are kept as they are). Mesh, morphs and skeleton are shared, not copied."""
    from facer.rig import Rig

    rig = character.rig
    missing = [d for d in RENDER_DOFS if d.name not in rig.dofs]
    if not missing:
        return character
    dofs = DOFSet(list(rig.dofs) + missing)
    new_rig = Rig(dofs, rig.groups, rig.named_expressions(), rig.morph_bindings,
                  rig.joint_bindings)
    out = copy.copy(character)
    out.rig = new_rig
    return out


def render_values(frame, extra: tuple[str, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """The render DOFs (and the DOFs named in ``extra``) of every frame of ``frame``.

    Returns ``(values (T, R + E) float64, given (R + E,) bool)``: columns in
    :data:`RENDER_DOF_NAMES` order then ``extra``; a DOF the frame does not carry holds its
    default (0 for ``extra``) and ``given`` False.
    """
    names = tuple(getattr(frame, "dof_names", ()) or ())
    values = getattr(frame, "dof_values", None)
    wanted = RENDER_DOF_NAMES + tuple(extra)
    T = len(frame.points)
    out = np.empty((T, len(wanted)))
    out[:, :len(DEFAULTS)] = DEFAULTS
    out[:, len(DEFAULTS):] = 0.0
    given = np.zeros(len(wanted), bool)
    if values is None or not names:
        return out, given
    index = {n: k for k, n in enumerate(names)}
    cols = [(j, index[n]) for j, n in enumerate(wanted) if n in index]
    if cols:
        dst, src = (np.array(x, dtype=np.intp) for x in zip(*cols))
        out[:, dst] = np.asarray(values)[:, src]
        given[dst] = True
    return out, given
