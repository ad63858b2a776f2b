"""The report's per-design figures as (label, text) rows: the FE model, the mesh, the planar
analysis. Plain text from the run's JSON; the report escapes it (:mod:`postprocess.report`)."""

from __future__ import annotations

from typing import Any

from .summary import DesignSummary


def number(x: Any, digits: int = 3) -> str:
    """Display text of a number (ints as ints), or of anything else as given; None is empty."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def _ids(x: Any) -> str:
    return ", ".join(str(i) for i in x) if x else "none"


def _hertz(fea: DesignSummary) -> str:
    """The bands' largest Hertz peak, its band and the FE peak there (postprocess.hertz)."""
    at = fea.hertz_peak_at
    if not at:
        return "n/a"
    return (f"{number(fea.hertz_peak_mpa, 2)} (tooth {at.tooth} {at.side}, half-width "
            f"{number(at.half_width_um, 2)} um; FE peak of that band {number(at.fe_peak_mpa, 2)})")


def _von_mises(fea: DesignSummary) -> str:
    parts = [f"{body.replace('_', ' ')} {number(v.max_von_mises_mpa, 1)} MPa "
             f"({'?' if v.region is None else v.region})" for body, v in (fea.von_mises or {}).items()]
    return "; ".join(parts) or number(fea.max_von_mises_mpa, 1)


def _torque(fea: DesignSummary) -> str:
    r, a = fea.reaction_torque_nm, fea.applied_torque_nm
    if r is None:
        return ""
    if not a:
        return f"{r:.3f}"
    return f"{r:.3f} (applied {a:.3f}, {100.0 * (r - a) / a:+.2f} %)"


def fea_rows(fea: DesignSummary) -> list[tuple[str, str]]:
    """The FE model's rows of one design's summary (peaks in MPa, torques in N m)."""
    at = fea.peak_contact_at
    where = f"tooth {at.tooth}, {at.side} flank, s = {number(at.s_mm, 4)} mm" if at else ""
    return [
        ("preset", number(fea.preset)),
        ("degrees of freedom", number(fea.dofs)),
        # a record without the flag is read as converged, as the summaries of failed solves are not written
        ("Newton iterations", number(fea.newton_iterations)
         + ("" if fea.converged is None or fea.converged else " (not converged)")),
        ("solve time (s)", number(fea.seconds, 1)),
        ("reaction torque (N m)", _torque(fea)),
        ("max penetration (um)", number(fea.max_penetration_um, 4)),
        ("peak contact pressure (MPa)", number(fea.peak_contact_pressure_mpa, 2)),
        ("peak at", where),
        ("peak away from tip-edge contacts (MPa)", number(fea.peak_flank_pressure_mpa, 2)),
        ("Hertz peak of the most loaded band (MPa; its force and flank curvatures)", _hertz(fea)),
        ("teeth in contact", number(fea.teeth_in_contact)),
        ("teeth with two contact bands", f"{number(fea.two_band_teeth)}: {_ids(fea.two_band_tooth_ids)}"),
        ("edge-contact teeth (tip corner)", _ids(fea.edge_contact_teeth)),
        ("von Mises max, region", _von_mises(fea)),
    ]


def _spans(x: Any) -> str:
    return ", ".join(f"{a:.3f}–{b:.3f}" for a, b in x) if x else "none"


def planar_rows(p: dict) -> list[tuple[str, str]]:
    """The planar (rigid-tooth) analysis's rows: intervals and phi1 in deg, clearances in um."""
    rows = [
        ("meshing intervals (deg)", _spans(p.get("meshing_intervals_deg"))),
        ("active angle (deg)", number(p.get("active_angle_deg"), 3)),
    ]
    for pairing, spans in (p.get("intervals_by_pairing_deg") or {}).items():
        if spans:
            rows.append((f"by pairing: {pairing.replace('_', ' ')} (deg)", _spans(spans)))
    rows += [
        ("teeth in mesh, sector / full circle",
         f"{number(p.get('teeth_in_mesh_sector'))} / {number(p.get('teeth_in_mesh_full'))}"),
        ("double-point meshing, phi1 (deg)", _spans(p.get("double_point_phi1_deg"))),
        ("re-entry meshing, flank stretches (mm)",
         f"{number(p.get('reentry_count'))}: {_spans(p.get('reentry_flank_mm'))}"),
        ("min clearance (um) at phi1 (deg)",
         f"{number(p.get('min_clearance_um'), 4)} at {number(p.get('min_clearance_phi1_deg'))}"),
        ("backlash clearance (um)", number(p.get("clearance_um"), 1)),
    ]
    for label, key in (("spline fit residual (um)", "fit_residual_um"),
                       ("conjugate action, phi1 (deg)", "conjugate_action_phi1_deg")):
        if key in p:
            rows.append((label, "; ".join(f"{k.replace('_', ' ')} {_fmt_any(v)}" for k, v in p[key].items())))
    return rows


def _fmt_any(v: Any) -> str:
    if isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
        return f"{v[0]:.3f}–{v[1]:.3f}"
    return f"{v:.2g}" if isinstance(v, float) else str(v)


def mesh_rows(m: dict) -> list[tuple[str, str]]:
    """The mesh's rows: sizes, flank element (um), deviation (um), quality."""
    fl = m.get("flank_element_um")
    return [
        ("nodes / elements", f"{number(m.get('nodes'))} / {number(m.get('elements'))} {m.get('element_type', '')}"),
        ("flank element (um)", f"{fl[0]:.2f}–{fl[1]:.2f}" if fl else ""),
        ("max flank deviation (um)", number(m.get("max_flank_deviation_um"), 6)),
        ("min element quality (SICN)", number(m.get("min_quality"), 3)),
        ("meshing time (s)", number(m.get("seconds"), 1)),
    ]
