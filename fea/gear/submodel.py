"""The gear's band submodels: for each loaded band of the solved global model, a patch of both
bodies about the band (:mod:`fea.gear.patch`), meshed from the exact flanks, driven by the global
field (:func:`fea.gear.probe.probe_matrix`) and matched to the global band force.

Per band it reports the peak pressure, the band width, the band force and the driven patch's
force against the global band's (the check of the cut), and an error estimate from two more
solves (:func:`submodel_error`). The patches are independent: :func:`solve_patches` solves them
in worker processes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from ..core.contact_state import ContactState
from ..core.solver import ConvergenceError
from .patch import PatchBody, PatchProblem, SubmodelResult, patch_start, solve_patch
from .probe import probe_matrix

if TYPE_CHECKING:
    from synthesis.designs import Design

    from .gear_model import GearModel


@dataclass(frozen=True)
class SubmodelSettings:
    """Inputs of the gear's band submodels (the case's ``[fea]`` keys ``submodel_*``).

    radius_um : cut radius about the band's peak point, both bodies.
    band_size_um, band_reach_um, cut_size_um, grading : the patch mesh (meshing.submodel.PatchSizes).
    penalty : contact penalty (MPa/mm) on mortar rows, reached by a ladder from the global one.
    penetration_tol_um : the gap enforced on the pressed points; a 2 um band on a 4.5 um round
        needs 0.001 um (0.005 um leaves its peak 0.5 % low).
    fraction : bands whose global peak is within this fraction of the design's peak are cut.
    match_force : move the FS cut until the band carries the global band force
        (:func:`fea.gear.patch.force_match`).
    error_estimate : also solve each band at twice the band size and at half the cut radius
        (:func:`submodel_error`).
    """

    radius_um: float = 40.0
    band_size_um: float = 0.1
    band_reach_um: float = 2.0
    cut_size_um: float = 4.0
    grading: float = 0.3
    penalty: float = 1e9
    penetration_tol_um: float = 0.001
    fraction: float = 0.5
    match_force: bool = True
    error_estimate: bool = True


@dataclass
class BandSubmodel:
    """One band's submodel next to what the global model gave the same band (N/mm, MPa, um)."""

    tooth: int
    cs_space: int
    problem: PatchProblem
    global_peak_mpa: float
    global_force_n_per_mm: float
    centre_mm: tuple[float, float]

    def force_difference_percent(self, result: SubmodelResult) -> float:
        """The band force of the patch driven by the global field alone (before any force match)
        against the global model's, per cent: the check of the cut."""
        return 100.0 * (result.driven_force_n_per_mm - self.global_force_n_per_mm) / self.global_force_n_per_mm


def _reference(model: GearModel, u: np.ndarray, x: np.ndarray, body: int, iterations: int = 3) -> np.ndarray:
    """Reference positions (2, P) of deformed points x (2, P) of body 0 (FS) or 1 (CS):
    fixed-point X = x - u(X), converged to nanometres in a few passes where u varies slowly.
    A contact point lies up to the gap tolerance off the other body's surface: its field is
    extrapolated from the nearest element."""
    els = model.parts[body][0].tind
    X = x.copy()
    for _ in range(iterations):
        X = x - (probe_matrix(model.basis, X, els, outside=0.1) @ u).reshape(2, -1)
    return X


def band_submodel(model: GearModel, design: Design, u: np.ndarray, state: ContactState, mask: np.ndarray,
                  settings: SubmodelSettings = SubmodelSettings()) -> BandSubmodel:
    """The submodel of one loaded band of the solved gear model, meshed and driven, ready for
    :func:`fea.gear.patch.solve_patch`.

    Parameters
    ----------
    model : fea.gear.gear_model.GearModel
    design : synthesis.designs.Design
        The design the model was meshed from (its exact flank geometry).
    u : array
        The global displacement (mm) of the state to resolve.
    state : fea.core.contact_state.ContactState
        Its flank contact state (``model.flank_contact``).
    mask : bool array (F, Q)
        The band's slave Gauss points.
    """
    from meshing.submodel import Patch, PatchSizes, patch_mesh, tooth_builder

    from ..core.facets import _shape

    p, w = state.pressure, state.weight
    f, q = np.unravel_index(np.argmax(np.where(mask, p, -np.inf)), p.shape)
    S = model.flank_contact.slave
    N = _shape(state.xi)[0]  # (F, Q, 3)
    X_fs = np.einsum("fqi,fid->fqd", N, S.X)[mask].T
    x = state.points[mask].T
    X_cs = _reference(model, u, x, 1)
    peak = int(np.argmax(p[mask]))
    tooth = int(model.slave_tooth[f])
    z_c = model.gear.z_c
    c_cs = X_cs[:, peak]
    space = int(np.round(np.arctan2(c_cs[0], c_cs[1]) * z_c / (2 * np.pi))) % z_c
    radius = settings.radius_um * 1e-3
    patches = [Patch("fs_body", X_fs[:, peak], radius, X_fs.T), Patch("cs_body", c_cs, radius, X_cs.T)]
    sizes = PatchSizes(settings.band_size_um, settings.band_reach_um, settings.cut_size_um, settings.grading)
    pm = patch_mesh(tooth_builder(design, tooth, space), patches, sizes)
    bodies, drives = [], {}
    for k, name in enumerate(("fs_body", "cs_body")):
        basis_k, lam, mu = model.parts[k]
        bodies.append(PatchBody(name, lam, mu, model.body_formulation(k)))
        drives[name] = lambda X, els=basis_k.tind: (probe_matrix(model.basis, X, els) @ u).reshape(2, -1)
    force = float(np.sum((p * w)[mask]))
    n = state.normal[f, q]
    problem = PatchProblem(pm, patch_start(pm, drives), bodies, "fs_body", "cs_body", settings.penalty,
                           model.settings.search_um * 1e-3, eps_start=min(model.settings.flank_penalty, settings.penalty),
                           penetration_tol_um=settings.penetration_tol_um,
                           force_n_per_mm=force if settings.match_force else None,
                           approach=(-float(n[0]), -float(n[1])))
    return BandSubmodel(tooth, space, problem, float(p[f, q]), force, (float(X_fs[0, peak]), float(X_fs[1, peak])))


def submodel_error(main: SubmodelResult, coarse: SubmodelResult, half_cut: SubmodelResult) -> dict[str, float]:
    """Error estimate (per cent of the peak) of a band's submodel peak from two more solves:
    ``coarse`` with twice the band size (its move bounds the mesh error of the finer one) and
    ``half_cut`` with half the cut radius (the peak moves by a similar amount per doubling of
    the radius, measured from 10 to 80 um: docs/studies/submodels.md). Both added in quadrature:
    ``{"mesh": .., "cut": .., "percent": ..}``."""
    mesh = 100.0 * abs(main.peak_mpa - coarse.peak_mpa) / main.peak_mpa
    cut = 100.0 * abs(main.peak_mpa - half_cut.peak_mpa) / main.peak_mpa
    return {"mesh": mesh, "cut": cut, "percent": float(np.hypot(mesh, cut))}


SUBMODEL_FAILURES = (ConvergenceError, ValueError, ArithmeticError, RuntimeError, np.linalg.LinAlgError)


def _solve_one(problem: PatchProblem) -> SubmodelResult | str:
    """A patch's result, or the one-line reason it could not be solved."""
    try:
        res = solve_patch(problem)
    except SUBMODEL_FAILURES as e:
        return f"{type(e).__name__}: {e}"
    res.u = np.zeros(0)  # the patch field stays in the worker: the figures travel back
    return res


def solve_patches(problems: list[PatchProblem], workers: int = 1,
                  progress: Callable[[str], None] | None = None) -> list[SubmodelResult | str]:
    """Solve independent submodels, in ``workers`` processes (spawned: a forked copy of a
    process holding MKL threads may hang) or in this one; results in the order given, a
    patch that failed as the one-line reason."""
    say = progress or (lambda msg: None)
    out: list[SubmodelResult | str] = []

    def done(res: SubmodelResult | str) -> None:
        out.append(res)
        say(f"  submodel solve {len(out)}/{len(problems)}: " + (f"failed: {res}" if isinstance(res, str) else
            f"peak {res.peak_mpa:.1f} MPa, {res.dofs} dofs, {res.seconds:.1f} s"))

    if workers <= 1 or len(problems) <= 1:
        for p in problems:
            done(_solve_one(p))
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        for f in [pool.submit(_solve_one, p) for p in problems]:
            done(f.result())
    return out
