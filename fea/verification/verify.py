"""The registry of ``swg verify``: every verification problem with a closed-form answer, by name.

Each problem solves one model and returns a list of :class:`fea.verification.checks.Check`:
name, computed value, closed form, error in per cent and the tolerance it must meet. The order
is the order of ``swg verify all``.
"""

from __future__ import annotations

from typing import Callable

from .block_contact import friction, patch
from .checks import Check
from .elastic import lame, torsion
from .hertz import hertz, roller
from .hertz_submodel import submodel
from .ring_mounting import mounting

PROBLEMS: dict[str, Callable[..., list[Check]]] = {
    "lame": lame, "patch": patch, "friction": friction, "hertz": hertz, "roller": roller, "torsion": torsion,
    "mounting": mounting, "submodel": submodel}
