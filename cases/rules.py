"""Cross-field rules of a case: ranges that depend on other keys, checked before any stage runs.

Each rule names the key the user should change. The single-key ranges are in
:mod:`cases.schema`; these take the values as read there (``{key name: value}`` per table).
Limits relative to the module m keep the rules valid for any size of gear.
"""

from __future__ import annotations

import math

from synthesis.gear import Gear

from .schema import CaseError


def gear(g: dict) -> None:
    """[gear]: the tooth counts of a double-wave gear, the rack inside its deformation, the rim."""
    z_f, z_c, m = g["z_f"], g["z_c"], g["module_mm"]
    if z_c <= z_f:
        raise CaseError("gear.z_c", f"must exceed z_f (got z_c = {z_c}, z_f = {z_f}); the circular spline has more teeth")
    if z_c - z_f != 2:
        raise CaseError("gear.z_c", f"must be z_f + 2 = {z_f + 2} for a double-wave elliptical generator (got {z_c})")
    w0, ha, hf, s = g["w0"], g["ha"], g["hf"], g["rim_thickness_mm"]
    if ha >= w0:
        raise CaseError("gear.ha", f"the rack addendum reaches at most w0 m; need ha < w0 (got ha = {ha}, w0 = {w0})")
    if hf <= ha:
        raise CaseError("gear.hf", f"must exceed ha so the mating tip clears the root (got hf = {hf}, ha = {ha})")
    if not 0.1 * m <= s <= 3.0 * m:
        raise CaseError("gear.rim_thickness_mm", f"must lie in [0.1 m, 3 m] = [{0.1 * m:.4g}, {3 * m:.4g}] mm "
                        f"(got {s}): a thicker rim moves the neutral layer so far below the pitch circle that the "
                        "rack no longer reaches the addendum circle")
    r_m = m * z_f / 2 - hf * m - s / 2
    if w0 * m >= 0.25 * r_m:
        raise CaseError("gear.w0", f"the radial deformation w0 m = {w0 * m:.4g} mm must be small against the "
                        f"neutral radius {r_m:.4g} mm (below a quarter of it)")


def profile(p: dict, g: Gear) -> None:
    """[profile]: gaps, margins and blends small against the tooth."""
    m_um = g.m * 1e3
    if p["clearance_um"] > 0.2 * m_um:
        raise CaseError("profile.clearance_um", f"is larger than 0.2 m = {0.2 * m_um:.4g} um; the dedendum would lose contact")
    if p["modification_margin_um"] > 0.01 * m_um:
        raise CaseError("profile.modification_margin_um", f"must be at most 0.01 m = {0.01 * m_um:.4g} um (got "
                        f"{p['modification_margin_um']}): it is a safety margin of a fraction of a um, and a larger "
                        "one removes the addenda")
    if p["pitch_relief_um"] > 0.1 * m_um:
        raise CaseError("profile.pitch_relief_um", f"must be at most 0.1 m = {0.1 * m_um:.4g} um (got {p['pitch_relief_um']})")
    theta_tip = math.degrees(math.acos(1.0 - 2.0 * g.ha / g.w0))
    if p["pitch_relief_theta_deg"] > theta_tip:
        raise CaseError("profile.pitch_relief_theta_deg", f"must not exceed the rack parameter at the tip, "
                        f"{theta_tip:.4g} deg (got {p['pitch_relief_theta_deg']}): the relief fades along the addendum")
    if p["blend_um"] >= 0.5 * g.ha * m_um:
        raise CaseError("profile.blend_um", f"must be below half the addendum ({0.5 * g.ha * m_um:.4g} um)")
    tooth_um = (g.ha + g.hf) * m_um
    if p["blend_min_radius_um"] > 0.1 * tooth_um:
        raise CaseError("profile.blend_min_radius_um", f"must be at most a tenth of the tooth height, "
                        f"{0.1 * tooth_um:.4g} um (got {p['blend_min_radius_um']})")
    for key in ("fs_tip_radius_um", "cs_tip_radius_um"):
        if p[key] >= 0.3 * g.ha * m_um:
            raise CaseError(f"profile.{key}", f"must be below 0.3 of the addendum ({0.3 * g.ha * m_um:.4g} um) so "
                            f"the round stays an edge break (got {p[key]})")


def analysis(a: dict, g: Gear) -> None:
    """[analysis]: the contact tolerance inside the loaded-contact one, both small against the tooth."""
    if a["contact_tolerance_um"] > a["mesh_tolerance_um"]:
        raise CaseError("analysis.contact_tolerance_um", f"must not exceed mesh_tolerance_um = {a['mesh_tolerance_um']} "
                        f"(got {a['contact_tolerance_um']}): a contact point is a loaded one")
    if a["mesh_tolerance_um"] > 0.05 * g.m * 1e3:
        raise CaseError("analysis.mesh_tolerance_um", f"must be at most 0.05 m = {0.05 * g.m * 1e3:.4g} um (got "
                        f"{a['mesh_tolerance_um']}); beyond, teeth far from contact count as in mesh")


def designs(names: list) -> None:
    if len(set(names)) != len(names):
        raise CaseError("designs", f"names a design twice ({names!r}); list each once")


def mesh(shared: dict, g: Gear) -> None:
    """[mesh]: the CS ring's outer radius."""
    r = shared["cs_outer_radius_mm"]
    if r <= g.r_fc + 0.1 * g.m:
        raise CaseError("mesh.cs_outer_radius_mm", f"must exceed the CS root radius {g.r_fc:.3f} mm by a rim "
                        f"(got {r})")
    if r > 2.0 * g.r_fc:
        raise CaseError("mesh.cs_outer_radius_mm", f"must be at most twice the CS root radius, {2 * g.r_fc:.4g} mm "
                        f"(got {r}); a larger ring only adds elements")


def mesh_preset(v: dict, g: Gear, section: str) -> None:
    """[mesh.<preset>]: sizes ordered band <= flank <= far flank <= coarse, depths within a tooth."""
    tooth_um = (g.ha + g.hf) * g.m * 1e3
    for k in ("flank_size_um", "far_flank_size_um"):
        if v[k] > tooth_um / 4:
            raise CaseError(f"{section}.{k}", f"{v[k]} um is too large for a {tooth_um:.0f} um tooth: "
                            f"use at most {tooth_um / 4:.0f} um (four elements per flank)")
    if v["flank_size_um"] > v["far_flank_size_um"]:
        raise CaseError(f"{section}.flank_size_um", f"must not exceed far_flank_size_um = {v['far_flank_size_um']}")
    if v["far_flank_size_um"] > v["coarse_size_um"]:
        raise CaseError(f"{section}.coarse_size_um", f"must not be below far_flank_size_um = {v['far_flank_size_um']}")
    if v["coarse_size_um"] > g.r_fc * 1e3:
        raise CaseError(f"{section}.coarse_size_um", f"must be at most the CS root radius, {g.r_fc * 1e3:.0f} um")
    if v["band_size_um"] > v["flank_size_um"]:
        raise CaseError(f"{section}.band_size_um", f"must lie in [0, flank_size_um = {v['flank_size_um']}] "
                        f"(got {v['band_size_um']}; 0 switches band refinement off)")
    for k in ("refine_depth_um", "band_reach_um"):
        if v[k] > tooth_um:
            raise CaseError(f"{section}.{k}", f"must be at most the tooth height, {tooth_um:.0f} um (got {v[k]})")
    if v["engage_clearance_um"] > g.m * 1e3:
        raise CaseError(f"{section}.engage_clearance_um", f"must be at most a module, {g.m * 1e3:.0f} um (got "
                        f"{v['engage_clearance_um']}); beyond, every flank counts as engaging")
    if v["band_size_um"] > 0 and v["band_within_um"] > v["engage_clearance_um"]:
        raise CaseError(f"{section}.band_within_um", f"must not exceed engage_clearance_um = "
                        f"{v['engage_clearance_um']}: bands lie on engaging flanks")


def fea(v: dict, g: Gear, where) -> None:
    """[fea] / [fea.<preset>]: the generator inside the neutral radius, the search within a pitch.
    ``where(key)`` is the section that set the key (for the message)."""
    w = v["wave_generator_deflection_mm"]
    if w is not None and w >= 0.25 * g.r_m:
        raise CaseError(f"{where('wave_generator_deflection_mm')}.wave_generator_deflection_mm",
                        f"must be below a quarter of the neutral radius, {0.25 * g.r_m:.4g} mm (got {w})")
    pitch_um = math.pi * g.m * 1e3
    if v["contact_search_um"] > pitch_um:
        raise CaseError(f"{where('contact_search_um')}.contact_search_um",
                        f"must be at most a tooth pitch, {pitch_um:.0f} um (got {v['contact_search_um']})")
