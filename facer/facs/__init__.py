"""FACS: the action-unit catalogue, FACS codes in and out, and AU maps (AU -> DOFs with gains).

Action units (Ekman & Friesen, FACS 2002 numbering) are the vocabulary of the emotion layer.
An AU is a *group* of DOFs, morph and joint alike: an :class:`AUMap` gives, for each AU key,
the DOFs it moves and by how much per unit of intensity. With intensities ``I`` (T, A) over
AU keys and gains ``G`` (A, K) over a character's DOFs::

    values = clamp(defaults + I @ G)                       (T, K)

AU keys
-------
``"AU<n>"`` is a midline or both-sides action, ``"AU<n>L"`` / ``"AU<n>R"`` one side of it
(the subject's own left / right). An AU map serves a key it does not define by this rule:

* ``"AU12"`` from the halves: ``G[AU12] = G[AU12L] + G[AU12R]`` when both halves are defined;
* ``"AU12L"`` from a bilateral-only map: ``G[AU12L] = G[AU12] / 2``, so that
  ``L12X + R12X`` is exactly ``12X`` (a face without separate sides shows a one-sided action
  as a symmetric one at half strength).

A map may split any AU into halves (a rig may have a left and a right blink shape); FACS codes
follow the catalogue and give a side only to the AUs FACS scores one-sidedly.

FACS codes
----------
``1C+2C+5B+26``, ``R12A+R14A``, ``L12``, ``AU12L:0.4``: terms joined by ``+`` (whitespace
around terms is ignored). A term is ``[L|R][AU]<number>[L|R]`` followed by an intensity letter
A-E (looked up in a :class:`LetterTable`), ``:value`` (0..1), or nothing. **A bare number is
full intensity, 1.0** (FACS writes an unscored AU as a bare number; for a rig "present and
unscored" is the AU at its full designed extent). ``0`` or an empty code is the neutral face.
An AU may appear once per code (its bilateral form or its sides, not both), and the FACS
exclusive pairs (51/52, ..., 65/66) may not appear together.
"""


from __future__ import annotations

from facer.facs.aumap import AUMap, no_au_map_error
from facer.facs.catalogue import AU, AU_CATALOGUE, au_key, EXCLUSIVE_PAIRS, split_key
from facer.facs.code import CodeError, format_code, parse_code
from facer.facs.letters import LetterTable

__all__ = [
    "AU",
    "AU_CATALOGUE",
    "EXCLUSIVE_PAIRS",
    "LetterTable",
    "CodeError",
    "parse_code",
    "format_code",
    "au_key",
    "split_key",
    "AUMap",
    "no_au_map_error",
]
