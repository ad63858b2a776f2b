"""Figures and files of one solved gear model: summary.json, contact.csv, result.vtu.

The peak contact pressure is the largest Gauss-point pressure. Both it and the largest
facet-averaged pressure pass Hertz (-0.15 % and -0.17 %, ``swg verify hertz``); on the gear
sector (benchmarks/convergence_sector.py) the Gauss-point peak is converged to 0.3 % at 3.75 um
flank elements while the facet average, which averages over a facet as wide as a fifth of the
band, still lies 5 % below it. The facet-averaged peak is reported beside it.
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from fea.core.contact_state import ContactState, facet_pressure
from fea.gear.gear_model import GearModel
from fea.gear.load_path import GearSolution
from fea.gear.stress import element_node_stress, max_principal, nodal_average, von_mises

from .contact import SIDES, bands, flank_coordinates, summary as band_summary, tip_corners
from .hertz import band_peaks
from .summary import BandFigures, BodyStress, DesignSummary, LevelSummary, LoadStep, PeakLocation, shared_fields


# a tooth counts as carrying load from this share of the total contact force (every band acts
# at about the pitch radius, so it is also its share of the torque)
LOAD_SHARE_THRESHOLD = 0.01
ARCMIN_PER_RAD = 180.0 * 60.0 / np.pi


def _region(model: GearModel, body: int, r: float) -> str:
    g = model.gear
    if body == 0:
        return "rim" if r < g.r_ff - 1e-3 else ("root fillet" if r < g.r_ff + 0.25 * (g.ha + g.hf) * g.m else "flank")
    return "rim" if r > g.r_fc + 1e-3 else ("root fillet" if r > g.r_fc - 0.25 * (g.ha + g.hf) * g.m else "flank")


def _root_fillet(model: GearModel, r: np.ndarray) -> np.ndarray:
    """Whether FS points at radius ``r`` (mm) lie in the root fillets (the region of :func:`_region`)."""
    g = model.gear
    return (r >= g.r_ff - 1e-3) & (r < g.r_ff + 0.25 * (g.ha + g.hf) * g.m)


def stresses(model: GearModel, u: np.ndarray) -> dict:
    """Nodal-averaged von Mises field (P2 nodes, ``field``), the largest element-node value per
    body (``bodies``: BodyStress by body name) and the largest maximum principal stress in the FS
    root fillets (``root``: MPa and its x, y in mm), where a flexspline fails in fatigue: the rim's
    elliptical bending plus the tooth load."""
    nn = model.basis.N // 2
    vm = np.full(nn, np.nan)
    out = {}
    for body, (b, lam, mu) in enumerate(model.parts):
        s = element_node_stress(b, u, lam, mu, model.settings.plane, model.body_formulation(body))
        v = von_mises(s)  # (nel, 6)
        avg = nodal_average(b, v, nn)
        vm = np.where(np.isnan(avg), vm, avg)
        e, k = np.unravel_index(np.argmax(v), v.shape)
        nodes = _p2_nodes(b)
        node = nodes[k, e]
        X = model.basis.doflocs[:, 2 * node]
        out[("flexspline", "circular_spline")[body]] = BodyStress(
            max_von_mises_mpa=round(float(v[e, k]), 3), at_mm=[round(float(X[0]), 4), round(float(X[1]), 4)],
            region=_region(model, body, float(np.hypot(*X))))
        if body == 0:
            xy = model.basis.doflocs[:, 2 * nodes.T]  # (2, nel, 6)
            sp = np.where(_root_fillet(model, np.hypot(*xy)), max_principal(s), -np.inf)
            e, k = np.unravel_index(np.argmax(sp), sp.shape)
            root = (round(float(sp[e, k]), 3), [round(float(xy[0, e, k]), 4), round(float(xy[1, e, k]), 4)])
    return {"field": vm, "bodies": out, "root": root}


def _p2_nodes(b) -> np.ndarray:
    m = b.mesh
    return np.vstack([m.t[:, b.tind], m.nvertices + m.t2f[:, b.tind]])


def contact(model: GearModel, state: ContactState) -> dict:
    """Contact points, bands and the per-tooth figures of the flank contact state."""
    pair = model.flank_contact
    S = pair.slave
    ends = S.dofs[:, :2, 0]
    group = model.slave_tooth * len(SIDES) + model.slave_side
    s, lengths = flank_coordinates(S.X, ends, group, state.xi)
    p, w = state.pressure, state.weight
    pf = facet_pressure(state)
    peak = float(pf.max()) if pf.size else 0.0
    thickness = model.settings.face_width_mm if model.settings.plane == "stress" else 1.0
    corners = tip_corners(S.X, ends, model.slave_tooth, model.slave_side)
    bl = bands(s, p, w, model.slave_tooth, model.slave_side, float(p.max(initial=0.0)), thickness, lengths,
               corners=corners)
    _hertz(model, state, s, bl, thickness, lengths)
    f, q = (int(i) for i in np.unravel_index(np.argmax(p), p.shape)) if p.size else (0, 0)
    x = state.points
    return {"s": s, "facet_pressure": pf, "bands": bl, "summary": band_summary(bl), "peak_facet": peak,
            "peak_at": PeakLocation(tooth=int(model.slave_tooth[f]), side=SIDES[model.slave_side[f]],
                                    s_mm=round(float(s[f, q]), 5),
                                    x_mm=round(float(x[f, q, 0]), 5), y_mm=round(float(x[f, q, 1]), 5)),
            "peak_gauss": float(p.max()) if p.size else 0.0}


def _hertz(model: GearModel, state: ContactState, s: np.ndarray, band_list: list, thickness: float,
           lengths: dict[int, float]) -> None:
    """Each flank band's Hertz peak and half-width (postprocess.hertz.band_peaks), from its force
    per unit thickness; none at tip lands and edge contacts, nor where Hertz does not hold, nor
    for a band closer to its flank's end than its own length (a half-space no longer: on the
    paper preset such bands, 6 um from the FS tip corner, ran 23 % above their Hertz figure)."""
    st = model.settings
    p = state.pressure
    todo = []  # (band, [(f, q) of its peak, far end, near end], its flank's facets)
    for b in band_list:
        if b.side == "tip" or b.edge:
            continue
        flank = (model.slave_tooth == b.tooth) & (model.slave_side == SIDES.index(b.side))
        inside = flank[:, None] & (s >= b.s_start_mm - 1e-12) & (s <= b.s_end_mm + 1e-12) & (p > 0)
        todo.append((b, [np.unravel_index(np.argmax(np.where(inside, v, -np.inf)), p.shape) for v in (p, s, -s)],
                     flank))
    if not todo:
        return
    pair, estar = model.flank_contact, st.flexspline.contact_modulus(st.circular_spline, st.plane)
    force = np.array([b.force_n / thickness for b, _, _ in todo])
    p0, half = band_peaks(pair, state, np.array([pts for _, pts, _ in todo]), force, estar)
    # Hertz assumes the curvature over its own width 2b, which an unresolved FE band can be
    # narrower than: a conjugate band 0.8 um long at 1e8 MPa/mm (b 0.76 um) passed the check at
    # its ends where the same band, 1.6-2.5 um long at softer contact, failed it. So the
    # curvature is also checked at the Gauss points nearest s_peak -+ b; a figure can only drop out
    wide = []
    for (b, pts, flank), h in zip(todo, half):
        s0 = s[pts[0]]
        edges = [pts[1], pts[2]] if not np.isfinite(h) else \
            [np.unravel_index(np.argmin(np.where(flank[:, None], np.abs(s - t), np.inf)), s.shape) for t in (s0 + h, s0 - h)]
        wide.append(list(pts) + edges)
    p0, half = band_peaks(pair, state, np.array(wide), force, estar)
    for (b, _, _), a, h in zip(todo, p0, half):
        end = lengths[int(b.tooth * len(SIDES) + SIDES.index(b.side))]
        if min(b.s_start_mm, end - b.s_end_mm) >= b.length_mm:
            b.hertz_p0_mpa, b.hertz_half_width_um = float(a), 1e3 * float(h)


def evaluate(model: GearModel, sol: GearSolution, seconds: float) -> tuple[DesignSummary, dict, dict]:
    """(the design's summary, contact dict, stress dict); ``seconds``: wall time so far, s."""
    c = contact(model, sol.states[1])
    st = stresses(model, sol.u)
    reac = sol.reactions or model.reactions(sol.u)
    bands_: BandFigures = c["summary"]
    root_mpa, root_at = st["root"]
    summary = DesignSummary(
        peak_contact_pressure_mpa=round(c["peak_gauss"], 3), peak_contact_at=c["peak_at"],
        peak_facet_pressure_mpa=round(c["peak_facet"], 3),
        **shared_fields(bands_, DesignSummary),
        max_von_mises_mpa=max(b.max_von_mises_mpa for b in st["bodies"].values()), von_mises=st["bodies"],
        root_max_principal_mpa=root_mpa, root_max_principal_at_mm=root_at,
        teeth_carrying_load=sum(v >= LOAD_SHARE_THRESHOLD for v in bands_.load_share.values()),
        applied_torque_nm=model.settings.torque_nm, reaction_torque_nm=round(reac["cs"], 5),
        wave_generator_torque_nm=round(reac["wave_generator"], 5), teeth_torque_nm=round(reac["teeth"], 5),
        rotation_urad=round(sol.rotation_rad * 1e6, 4), max_penetration_um=round(sol.max_penetration_um, 5),
        newton_iterations=sol.newton_iterations, krylov_directions=sum(s.krylov_steps for s in sol.steps),
        converged=True, dofs=model.dofs, seconds=round(seconds, 2),
        load_steps=[LoadStep(kind=s.name, value=round(s.value, 4), newton_iterations=s.newton_iterations,
                             al_updates=s.al_updates, seconds=round(s.seconds, 2), torque_nm=round(s.reaction_nm, 4),
                             residual_floor=s.residual_floor, krylov_directions=s.krylov_steps)
                    for s in sol.steps],
        bands=[b.to_json() for b in c["bands"]])
    return summary, c, st


def torsional_stiffness(sweep: list[LevelSummary], torque_nm: float) -> tuple[list[list[float]], float | None]:
    """The FS torsional stiffness curve from the torque sweep: (torque N m, FS rotation arcmin)
    per level, and the stiffness (N m/arcmin) as the secant between the last two levels up to the
    requested ``torque_nm`` (N m), the catalogue's K for the upper half of the load (the first level's
    rotation includes the rigid turn that closes the backlash); None with fewer than two such
    levels or no rotation between them."""
    curve = [[lv.torque_nm, round(lv.rotation_urad * 1e-6 * ARCMIN_PER_RAD, 5)] for lv in sweep]
    upto = sorted((p for p in curve if p[0] <= torque_nm * (1 + 1e-9)), key=lambda p: p[0])
    if len(upto) >= 2 and upto[-1][1] != upto[-2][1]:
        return curve, round((upto[-1][0] - upto[-2][0]) / (upto[-1][1] - upto[-2][1]), 4)
    return curve, None


def level_summary(model: GearModel, sol: GearSolution) -> LevelSummary:
    """The contact figures of one torque level (the torque sweep): no stresses, no files."""
    c = contact(model, sol.states[1])
    reac = {k: round(v, 5) for k, v in sol.reactions.items()}
    return LevelSummary(
        torque_nm=round(sol.torque_nm, 6), peak_contact_pressure_mpa=round(c["peak_gauss"], 3),
        peak_facet_pressure_mpa=round(c["peak_facet"], 3), **shared_fields(c["summary"], LevelSummary),
        rotation_urad=round(sol.rotation_rad * 1e6, 4),
        # the reactions of fea.gear.gear_model.GearModel.reactions, named by the body that carries them
        cs_torque_nm=reac.get("cs"), wave_generator_torque_nm=reac.get("wave_generator"),
        teeth_torque_nm=reac.get("teeth"),
        max_penetration_um=round(sol.max_penetration_um, 5), newton_iterations=sol.newton_iterations)


def write_contact_csv(model: GearModel, state: ContactState, c: dict, path: Path) -> None:
    """One row per contact point (slave Gauss point with positive pressure)."""
    p, g, x = state.pressure, state.gap, state.points
    fi, qi = np.nonzero(p > 0)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["tooth", "side", "s_mm", "x_mm", "y_mm", "pressure_mpa", "gap_um"])
        for f, q in zip(fi, qi):
            w.writerow([int(model.slave_tooth[f]), SIDES[model.slave_side[f]], f"{c['s'][f, q]:.6f}",
                        f"{x[f, q, 0]:.6f}", f"{x[f, q, 1]:.6f}", f"{p[f, q]:.4f}", f"{1e3 * g[f, q]:.5f}"])


def write_vtu(model: GearModel, sol: GearSolution, c: dict, st: dict, path: Path) -> None:
    """P2 mesh (undeformed coordinates) with displacement and von Mises at the nodes, and the FS
    flank facets as line cells carrying contact pressure, gap, slip and status."""
    import meshio

    b, m = model.basis, model.mesh
    nv = m.nvertices
    pts = np.c_[b.doflocs[0, 0::2], b.doflocs[1, 1::2], np.zeros(b.N // 2)]
    tri = np.vstack([m.t, nv + m.t2f]).T
    S = model.flank_contact.slave
    lines = np.c_[S.dofs[:, 0, 0] // 2, S.dofs[:, 1, 0] // 2, S.dofs[:, 2, 0] // 2]
    state = sol.states[1]
    gap = np.where(np.isfinite(state.gap), state.gap, np.inf).min(axis=1)
    gap = np.where(np.isfinite(gap), gap, np.nan)
    nan_t = np.full(len(tri), np.nan)
    body = np.zeros(len(tri), np.int32)
    body[m.subdomains["cs_body"]] = 1
    mesh = meshio.Mesh(
        pts, [("triangle6", tri), ("line3", lines)],
        point_data={"displacement": np.c_[sol.u[0::2], sol.u[1::2], np.zeros(len(pts))],
                    # what the torque added to the mounted state: the part worth exaggerating
                    "load_displacement": np.c_[(sol.u - sol.u_mounted)[0::2], (sol.u - sol.u_mounted)[1::2],
                                               np.zeros(len(pts))],
                    "von_mises": st["field"]},
        cell_data={"contact_pressure": [nan_t, c["facet_pressure"]],
                   "gap_um": [nan_t, 1e3 * gap],
                   "slip_um": [nan_t, 1e3 * np.abs(state.slip).max(axis=1)],
                   # 0 open, 1 stick (slip within the regularisation), 2 slip
                   "contact_status": [np.full(len(tri), -1.0), _status(state, model.flank_contact.delta)],
                   "body": [body.astype(float), np.zeros(len(lines))]})
    mesh.write(path, file_format="vtu")


def _status(state: ContactState, delta: float) -> np.ndarray:
    slip = np.abs(state.slip)
    return np.max(state.active * (1.0 + (slip >= delta)), axis=1)



def band_mask(model: GearModel, state: ContactState, s: np.ndarray, band) -> np.ndarray:
    """The slave Gauss points (F, Q) of one band: its flank, its s range, pressed."""
    flank = (model.slave_tooth == band.tooth) & (model.slave_side == SIDES.index(band.side))
    return flank[:, None] & (s >= band.s_start_mm - 1e-12) & (s <= band.s_end_mm + 1e-12) & (state.pressure > 0)


def submodels(model: GearModel, design, sol: GearSolution, c: dict, settings, progress=None,
              workers: int = 1) -> list[dict]:
    """Resolve every band within ``settings.fraction`` of the design's peak band by a submodel
    (:func:`fea.gear.submodel.band_submodel`), most loaded first: one JSON row each, forces in N.

    With ``settings.error_estimate`` each band is also solved with elements twice the band size
    and with half the cut radius; their moves of the peak are the band's mesh and cut errors
    (:func:`fea.gear.submodel.submodel_error`). The patches are meshed here and solved by ``workers``
    processes.
    """
    from fea.gear.submodel import SUBMODEL_FAILURES, band_submodel, solve_patches, submodel_error

    say = progress or (lambda msg: None)
    state = sol.states[1]
    thickness = model.settings.face_width_mm if model.settings.plane == "stress" else 1.0
    top = max((b.peak_mpa for b in c["bands"]), default=0.0)
    todo = sorted((b for b in c["bands"] if b.peak_mpa >= settings.fraction * top), key=lambda b: -b.peak_mpa)
    variants = [settings]
    if settings.error_estimate:
        variants += [replace(settings, band_size_um=2 * settings.band_size_um),
                     replace(settings, radius_um=settings.radius_um / 2)]
    cut, failed = [], {}
    for k, b in enumerate(todo, 1):
        say(f"submodel {k}/{len(todo)}: meshing the patches of FS tooth {b.tooth} {b.side} "
            f"(global peak {b.peak_mpa:.1f} MPa)")
        mask = band_mask(model, state, c["s"], b)
        try:
            cut.append([band_submodel(model, design, sol.u, state, mask, v) for v in variants])
        except SUBMODEL_FAILURES as e:
            failed[k - 1] = f"{type(e).__name__}: {e}"
            cut.append([])
    solved = iter(solve_patches([r.problem for rs in cut for r in rs], workers, say))
    rows = []
    for k, (b, rs) in enumerate(zip(todo, cut)):
        res = [next(solved) for _ in rs]
        why = failed.get(k) or next((x for x in res if isinstance(x, str)), None)
        if why is not None:
            say(f"FS tooth {b.tooth} {b.side}: the submodel failed ({why})")
            rows.append({**b.to_json(), "submodel_failed": why})
            continue
        r, main = rs[0], res[0]
        diff = r.force_difference_percent(main)
        err = submodel_error(main, *res[1:]) if len(res) == 3 else {}
        say(f"FS tooth {b.tooth} {b.side}: submodel peak {main.peak_mpa:.1f} MPa "
            + (f"+- {err['percent']:.2f} % " if err else "")
            + f"(global {b.peak_mpa:.1f}), band {main.width_um:.2f} um, force {main.force_n_per_mm * thickness:.3f} N "
            f"(driven: {diff:+.2f} % from the global)")
        rows.append({**b.to_json(), "cs_space": r.cs_space, "centre_mm": [round(v, 5) for v in r.centre_mm],
                     "submodel_peak_mpa": round(main.peak_mpa, 3), "submodel_width_um": round(main.width_um, 4),
                     "submodel_force_n": round(main.force_n_per_mm * thickness, 5),
                     "force_difference_percent": round(diff, 3), "cut_shift_um": round(main.shift_um, 5),
                     **{f"submodel_{k}_error_percent": round(v, 4) for k, v in err.items() if k != "percent"},
                     **({"submodel_error_percent": round(err["percent"], 4)} if err else {}),
                     "submodel_dofs": main.dofs, "submodel_penetration_um": round(main.max_penetration_um, 5),
                     "submodel_newton_iterations": main.newton_iterations,
                     "submodel_seconds": round(sum(x.seconds for x in res), 2)})
    return rows


# The error of a submodel peak that the submodel itself cannot see: the global model's load
# sharing, which sets the band force it is matched to. Measured as the largest move of a design's
# headline submodel peak from a quick or paper-preset drive to the fine preset's (quick to fine
# 1.16 %, the conjugate design; paper to fine 0.97 %, the traditional: the fine preset's band
# forces are 1.8-2.8 % higher; docs/studies/submodel_drive.md). The fine drive's own share is
# not measured (no finer global model): it is given the same bound.
GLOBAL_DRIVE_ERROR_PERCENT = 1.2


# Teeth i and i + z_f / 2 see the same mesh under the two-lobe generator (the ring and both
# tooth counts are symmetric under a half turn). In the paper study's 62 pairs of resolved
# mirror bands whose global peaks agree within this, the submodel peaks differ by at most
# 0.15 %, never more than the smaller of the two error estimates (docs/studies/paper_study.md).
MIRROR_TOLERANCE_PERCENT = 0.5


def mirror_band(row: dict, rows: list[dict], z_f: int) -> dict | None:
    """The resolved band of ``rows`` on the FS tooth half a turn from ``row``'s, same side,
    whose global peak agrees with ``row``'s within MIRROR_TOLERANCE_PERCENT; None if there is
    none (or ``z_f`` is odd, so that no tooth sits half a turn away)."""
    if z_f % 2:
        return None
    tooth = (row["tooth"] + z_f // 2) % z_f
    return next((m for m in rows if m["tooth"] == tooth and m["side"] == row["side"] and "submodel_failed" not in m
                 and abs(m["peak_mpa"] / row["peak_mpa"] - 1.0) * 100.0 <= MIRROR_TOLERANCE_PERCENT), None)


def submodel_headline(summary: DesignSummary, rows: list[dict], z_f: int) -> DesignSummary:
    """The summary once the bands are resolved (``rows`` of :func:`submodels`): the headline peak
    is the largest submodel peak (the global figure kept as ``global_peak_contact_pressure_mpa``),
    with its error: the band's mesh and cut errors (fea.gear.submodel.submodel_error) and the
    global drive's (GLOBAL_DRIVE_ERROR_PERCENT), in quadrature. A band whose submodel failed is
    stood in for by its resolved mirror band (:func:`mirror_band`, ``z_f`` FS teeth), the two
    global peaks' difference added to the error; without one the headline stays the global
    model's, since the unresolved band may be the peak."""
    if not rows:
        return replace(summary, submodels=[])
    bad = [r for r in rows if "submodel_failed" in r]
    stand_in = {id(r): mirror_band(r, rows, z_f) for r in bad}
    if any(m is None for m in stand_in.values()):
        return replace(summary, submodels=rows, warnings=(summary.warnings or []) + [
            f"the submodel of FS tooth {r['tooth']} {r['side']} failed ({r['submodel_failed']}): the headline "
            "peak is the global model's" for r in bad])
    spread = {}  # a mirror band's added error, per cent: the largest global difference it stands in for
    for r in bad:
        m = stand_in[id(r)]
        spread[id(m)] = max(spread.get(id(m), 0.0), abs(m["peak_mpa"] / r["peak_mpa"] - 1.0) * 100.0)
    if bad:
        summary = replace(summary, warnings=(summary.warnings or []) + [
            f"the submodel of FS tooth {r['tooth']} {r['side']} failed ({r['submodel_failed']}): its mirror band on "
            f"FS tooth {stand_in[id(r)]['tooth']} stands in for it" for r in bad])
    top = max((r for r in rows if "submodel_failed" not in r), key=lambda r: r["submodel_peak_mpa"])
    rows = [{**r, "submodel_stand_in": stand_in[id(r)]["tooth"]} if id(r) in stand_in else r for r in rows]
    err = top.get("submodel_error_percent")
    err = None if err is None else float(np.hypot(err, spread.get(id(top), 0.0)))
    return replace(
        summary, submodels=rows, global_peak_contact_pressure_mpa=summary.peak_contact_pressure_mpa,
        peak_contact_pressure_mpa=top["submodel_peak_mpa"], peak_contact_source="submodel",
        # the band's middle: the submodel's peak lies inside the global band's s range
        peak_contact_at=PeakLocation(tooth=top["tooth"], side=top["side"], s_mm=round(sum(top["s_mm"]) / 2, 5),
                                     x_mm=top["centre_mm"][0], y_mm=top["centre_mm"][1]),
        peak_contact_pressure_error_percent=None if err is None else round(
            float(np.hypot(err, GLOBAL_DRIVE_ERROR_PERCENT)), 3),
        peak_contact_pressure_band_error_percent=None if err is None else round(err, 3))
