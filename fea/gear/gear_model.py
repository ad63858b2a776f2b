"""The 360 deg gear model: flexspline and circular spline rings, rigid wave generator, torque.

:class:`GearModel` holds the bodies, the generator, the contact pairs and the boundary
conditions of one meshed design, and mounts the FS: the FS alone (CS held, FS-CS contact off:
the undeformed FS overlaps the CS) is pushed onto the rigid generator from the kinematic first
guess (:mod:`fea.gear.mounting`); two rim nodes on the major axis hold its rotation and sideways
shift. The flank closure and the torque levels that follow are :mod:`fea.gear.load_path`.

Units: mm, N, MPa. The model is 2D per unit thickness; in plane stress the face width is the
thickness, so the model torque is ``T / face_width`` and forces scale back by the face width.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, MeshTri2

from synthesis.gear import Gear

from ..core.constraints import mean_rotation
from ..core.contact_pair import ContactPair
from ..core.contact_rigid import RigidContact
from ..core.elasticity import LinearBulk, SumBulk, SVKBulk
from ..core.facets import FacetSet
from ..core.fastasm import small_strain_stiffness
from ..core.material import STEEL, Material
from ..core.solver import ConvergenceError, SolveReport, solve_contact
from ..core.system import SystemMatrix
from .mounting import guess
from .submodel import SubmodelSettings
from .wave_generator import WaveGenerator


class ModelError(RuntimeError):
    """A setup the model cannot carry (generator that does not fit, torque the teeth cannot
    carry, no convergence): the CLI prints it and exits with status 3."""


@dataclass(frozen=True)
class FEASettings:
    """Inputs of the gear model that the paper leaves out (defaults and sources: cases/paper.toml)."""

    torque_nm: float = 22.0
    face_width_mm: float = 6.0
    plane: str = "stress"                # "stress" (face width as thickness) or "strain"
    formulation: str = "total_lagrangian"  # or "small_strain"
    flexspline: Material = STEEL
    circular_spline: Material = STEEL
    friction: float = 0.0
    wave_generator_deflection_mm: float | None = None  # None: w0 m, the design kinematics
    wave_generator_penalty: float = 1e5  # MPa/mm
    flank_penalty: float = 1e7           # MPa/mm
    penetration_tol_um: float = 0.05
    contact_weighting: str = "point"     # constraint rows: "point" or "node" (mortar), fea.core.contact_base
    extrapolate_multipliers: bool = False  # fea.core.solver.solve_contact(extrapolate=...)
    krylov_directions: bool = True       # fea.core.solver.solve_contact(krylov=...): Newton directions from an older LU
    search_um: float = 30.0
    tol: float = 1e-7                    # relative residual (roundoff stalls near 3e-9)
    max_iter: int = 40
    max_cutbacks: int = 4
    # Torque levels (fractions of torque_nm) solved in this order from the mounted state: the
    # load steps of every solve and the torque sweep of the report; 1.0 is the headline state.
    # A fixed list keeps the friction load history the same whatever else is asked for.
    torque_levels: tuple[float, ...] = (0.25, 0.5, 1.0)
    submodels: bool = False              # resolve the loaded bands by submodels (fea.gear.submodel)
    submodel: SubmodelSettings = SubmodelSettings()


class GearModel:
    """Bodies, generator, contact pairs and boundary conditions of one meshed design.

    Parameters
    ----------
    mesh : skfem.MeshTri2
        The two-body P2 mesh (mm) with its ``boundaries`` and ``subdomains``
        (:func:`meshing.io.to_skfem` of the meshing stage's :class:`meshing.io.MeshData`).
    gear : synthesis.gear.Gear
    settings : FEASettings
    """

    def __init__(self, mesh: MeshTri2, gear: Gear, settings: FEASettings):
        self.gear, self.settings = gear, settings
        m = self.mesh = mesh
        e = ElementVector(ElementTriP2())
        # the whole-model basis only numbers the dofs (bodies integrate on their own bases): one
        # quadrature point, not six, spares gigabytes of unused mapping data at the paper preset
        self.basis = Basis(m, e, intorder=1)
        self.parts = []
        for body, mat in (("fs_body", settings.flexspline), ("cs_body", settings.circular_spline)):
            lam, mu = mat.lame(settings.plane)
            self.parts.append((Basis(m, e, elements=m.subdomains[body]), lam, mu))
        n = self.basis.N
        fs = np.zeros(n, bool)  # masks: np.unique and setdiff1d are slow at the paper preset's sizes
        fs[self.parts[0][0].element_dofs.ravel()] = True
        self.fs_dofs, self.cs_dofs = np.nonzero(fs)[0], np.nonzero(~fs)[0]
        self.cs_fixed = self.basis.get_dofs(m.boundaries["cs_outer_rim"]).all()
        w = settings.wave_generator_deflection_mm
        self.wave_generator = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m if w is None else w,
                                                         gear.rim_thickness / 2)
        self._check_generator()
        rim = FacetSet.of(self.basis, m.boundaries["fs_inner_rim"])
        self.generator_contact = RigidContact(rim, self.wave_generator.distance, settings.wave_generator_penalty,
                                              weighting=settings.contact_weighting)
        self.slave_tooth, self.slave_side, fs_facets = self._flank_facets("fs", gear.z_f, ("right", "left", "tip"))
        _, _, cs_facets = self._flank_facets("cs", gear.z_c, ("right", "left", "tip", "root"))
        self.flank_contact = ContactPair(FacetSet.of(self.basis, fs_facets), FacetSet.of(self.basis, cs_facets),
                                         settings.flank_penalty, search_mm=settings.search_um * 1e-3,
                                         mu=settings.friction, weighting=settings.contact_weighting)
        self.rotation = mean_rotation(self.basis, m.boundaries["fs_inner_rim"])
        self.pairs = [self.generator_contact, self.flank_contact]
        self.scale = 1.0 / settings.face_width_mm if settings.plane == "stress" else 1.0
        self._system: SystemMatrix | None = None

    @property
    def bulk(self):
        """Both bodies (assembled once: the CS stiffness is constant)."""
        if getattr(self, "_bulk_all", None) is None:
            self._bulk_all = self._bulk(self.parts)
        return self._bulk_all

    def body_formulation(self, body: int) -> str:
        """"total_lagrangian" or "small_strain" for body 0 (FS) or 1 (CS), as :meth:`_bulk`."""
        return "small_strain" if body == 1 else self.settings.formulation

    @property
    def dofs(self) -> int:
        return int(self.basis.N)

    def _flank_facets(self, body: str, z: int, kinds: tuple[str, ...]):
        tooth, side, facets = [], [], []
        for i in range(z):
            for k, kind in enumerate(kinds):
                f = self.mesh.boundaries[f"{body}_t{i:03d}_{kind}"]
                facets.append(f)
                tooth.append(np.full(len(f), i))
                side.append(np.full(len(f), k))
        return np.concatenate(tooth), np.concatenate(side), np.concatenate(facets)

    def _check_generator(self) -> None:
        wg, gear = self.wave_generator, self.gear
        r_in = gear.r_ff - gear.rim_thickness
        if wg.a - wg.offset <= r_in:
            raise ModelError(f"the wave generator (major semi-axis {wg.a - wg.offset:.4f} mm at the contact "
                             f"contour) does not reach the flexspline's inner rim (radius {r_in:.4f} mm): "
                             "check fea.wave_generator_deflection_mm")

    def _bulk(self, parts):
        """Small strain for every body, or total Lagrangian for the FS only: the CS, fixed at its
        outer rim, moves by microns, so its nonlinear terms are (1e-3)^2 of its strains and its
        constant stiffness saves half the assembly of every Newton step. The FS part is built
        once (mounting and loading share it)."""
        def linear(ps):
            return LinearBulk(sum(small_strain_stiffness(b, lam, mu) for b, lam, mu in ps))

        if self.settings.formulation == "small_strain":
            return linear(parts)
        if getattr(self, "_fs_bulk", None) is None:
            self._fs_bulk = SVKBulk(parts[:1])
        if len(parts) == 1:
            return self._fs_bulk
        return SumBulk([self._fs_bulk, linear(parts[1:])])

    def solve(self, bulk: LinearBulk | SVKBulk | SumBulk, f_ext: np.ndarray, fixed: np.ndarray, u: np.ndarray,
              pairs: list, progress: Callable[[str], None] | None) -> tuple[np.ndarray, SolveReport]:
        """:func:`fea.core.solver.solve_contact` with the model's settings from ``u`` (mm) under the
        external forces ``f_ext`` (N per unit thickness), ``fixed`` dofs held."""
        s = self.settings
        # the loaded steps share one system matrix: its pattern and slots carry over between them
        system = None
        if fixed is self.cs_fixed:
            system = self._system = self._system or SystemMatrix(self.dofs, fixed)
        return solve_contact(bulk, f_ext, fixed, u, pairs, tol=s.tol, max_iter=s.max_iter,
                             penetration_tol_mm=s.penetration_tol_um * 1e-3, progress=progress, system=system,
                             extrapolate=s.extrapolate_multipliers, krylov=s.krylov_directions)

    def mount(self, progress: Callable[[str], None] | None = None) -> tuple[np.ndarray, SolveReport]:
        """Push the FS onto the generator (FS-CS contact off). Returns (u, report)."""
        say = progress or (lambda msg: None)
        m = self.mesh
        rimv = np.unique(m.facets[:, m.boundaries["fs_inner_rim"]])
        ang = np.arctan2(m.p[0, rimv], m.p[1, rimv])
        holds = self.basis.nodal_dofs[0, [rimv[np.argmin(np.abs(ang))], rimv[np.argmin(np.abs(np.abs(ang) - np.pi))]]]
        u = guess(self.basis, self.fs_dofs, self.gear.kinematics)
        u[self.cs_dofs] = 0.0
        u[holds] = 0.0
        say("mounting the flexspline on the wave generator")
        try:
            return self.solve(self._bulk(self.parts[:1]), np.zeros(self.dofs), np.r_[self.cs_dofs, holds], u,
                              [self.generator_contact], progress)
        except ConvergenceError as e:
            raise ModelError(f"mounting did not converge: {_diagnosis(e)}") from None

    def check_mounted(self, u: np.ndarray, limit_um: float = 5.0) -> float:
        """Largest FS-CS overlap (um) of the mounted, unloaded FS; refuse more than ``limit_um``.

        The mounted teeth must clear the CS to within what the torque could close elastically; an
        overlap of several um means the generator or the profiles do not fit together.
        """
        x, _ = self.flank_contact.slave_points(u)
        g = self.flank_contact.master(u, x)[0]
        worst = float(-np.min(np.where(np.isfinite(g), g, np.inf), initial=0.0)) * 1e3
        if worst > limit_um:
            i = int(np.unravel_index(np.argmin(np.where(np.isfinite(g), g, np.inf)), g.shape)[0])
            raise ModelError(f"the mounted flexspline overlaps the circular spline by {worst:.1f} um at FS tooth "
                             f"{self.slave_tooth[i]}: the wave generator does not fit these teeth (check "
                             "fea.wave_generator_deflection_mm, gear.w0, gear.rim_thickness_mm)")
        return worst

    def turn(self, u: np.ndarray, angle: float) -> np.ndarray:
        """``u`` with the deformed FS turned rigidly by ``angle`` (rad) about the gear axis: the
        predictor of a rotation or torque step (a few um at the teeth, exact for the constraint)."""
        X = self.basis.doflocs
        x = X[0, 0::2] + u[0::2]
        y = X[1, 1::2] + u[1::2]
        c, s = np.cos(angle) - 1.0, np.sin(angle)
        v = u.copy()
        fs = np.zeros(self.dofs, bool)
        fs[self.fs_dofs] = True
        v[0::2] += np.where(fs[0::2], c * x - s * y, 0.0)
        v[1::2] += np.where(fs[1::2], s * x + c * y, 0.0)
        return v

    def reactions(self, u: np.ndarray) -> dict[str, float]:
        """Torques (N m, whole face width) about the gear axis carried by the fixed CS rim and by
        the generator (minus the moments of their support forces: internal force at the fixed
        dofs, generator contact force; they add up to the applied torque), and by the teeth
        (minus the moment of the flank contact forces on the FS; equals the CS reaction)."""
        f_int, _ = self.bulk.internal(u)
        f_wg, _, _ = self.generator_contact.assemble(u, self.dofs)
        f_fl, _, _ = self.flank_contact.assemble(u, self.dofs)
        k = 1.0 / self.scale / 1e3
        return {"cs": -_moment(self.basis, u, f_int, self.cs_fixed) * k,
                "wave_generator": -_moment(self.basis, u, f_wg, np.arange(self.dofs)) * k,
                "teeth": -_moment(self.basis, u, f_fl, self.fs_dofs) * k}


def _moment(basis, u: np.ndarray, f: np.ndarray, dofs: np.ndarray) -> float:
    """Moment about the origin (z) of the nodal forces f restricted to dofs, at deformed positions."""
    sel = np.zeros(len(f), bool)
    sel[dofs] = True
    fx, fy = f[0::2] * sel[0::2], f[1::2] * sel[1::2]
    x = basis.doflocs[0, 0::2] + u[0::2]
    y = basis.doflocs[1, 1::2] + u[1::2]
    return float(np.sum(x * fy - y * fx))


def _diagnosis(e: ConvergenceError, tooth: np.ndarray | None = None) -> str:
    """Residual history and where the contact chattered, in one line. ``tooth`` maps the flank
    pair's slave facets (the second pair) to FS teeth."""
    h = ", ".join(f"{r:.1e}" for r in e.history[-6:])
    where = ""
    if getattr(e, "chatter", None):
        where = f"; contact points switching per iteration {e.chatter}"
        sw = getattr(e, "switched", [])
        if tooth is not None and len(sw) > 1 and len(sw[1]):
            where += f", last at FS teeth {sorted(set(int(t) for t in tooth[sw[1]]))[:12]}"
        elif sw and len(sw[0]):
            where += f", last at {len(sw[0])} generator facets"
    return f"{e} (last residuals {h}{where})"
