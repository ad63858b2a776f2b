"""What every verification problem shares: the :class:`Check` it returns, and the assembly of
its bodies (meshed by :mod:`fea.verification.shapes`, vector P2, small-strain stiffness).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, asm

from ..core.elasticity import stiffness
from ..core.material import Material
from .shapes import mesh

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix
    from skfem import MeshTri2


@dataclass
class Check:
    """One verified quantity; the error is relative to ``scale`` (default: the closed form)."""

    problem: str
    quantity: str
    computed: float
    closed_form: float
    tolerance_percent: float
    scale: float | None = None

    @property
    def error_percent(self) -> float:
        ref = abs(self.closed_form) if self.scale is None else self.scale
        return 100.0 * (self.computed - self.closed_form) / ref

    @property
    def passed(self) -> bool:
        return abs(self.error_percent) <= self.tolerance_percent

    def to_json(self) -> dict:
        d = asdict(self)
        d["error_percent"] = round(self.error_percent, 4)
        d["passed"] = bool(self.passed)
        return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in d.items()}


def one_body(build: Callable, body: str, material: Material,
             plane: str = "strain") -> tuple[MeshTri2, Basis, csr_matrix, float, float]:
    """Mesh one body and assemble its small-strain stiffness.

    Returns
    -------
    (mesh, vector P2 basis, K, lam, mu)
        The Lame constants in MPa, K in N/mm per unit thickness.
    """
    m = mesh(build, (body,))
    basis = Basis(m, ElementVector(ElementTriP2()))
    lam, mu = material.lame(plane)
    return m, basis, asm(stiffness, basis, lam=lam, mu=mu), lam, mu


def component_dofs(basis: Basis, facets: np.ndarray, component: str) -> np.ndarray:
    """The dofs of one displacement component (``"u^1"`` or ``"u^2"``) on ``facets``, vertices
    and mid-sides."""
    d = basis.get_dofs(facets)
    return np.concatenate([d.nodal[component], d.facet[component]])


def bodies_stiffness(m: MeshTri2, e: ElementVector, materials: dict[str, Material],
                     plane: str = "strain") -> csr_matrix:
    """Small-strain stiffness of the bodies (subdomains) of ``m``, each with its material."""
    K = None
    for name, mat in materials.items():
        lam, mu = mat.lame(plane)
        Kb = asm(stiffness, Basis(m, e, elements=m.subdomains[name]), lam=lam, mu=mu)
        K = Kb if K is None else K + Kb
    return K
