"""Figures of a synthesis result: tooth pairs, clearance over phi1, contact position on the flank.

Figures are drawn on matplotlib's Agg canvas through :func:`common.plotstyle.new_figure` (no
screen, no pyplot state, the process-wide backend untouched). Each function saves a PNG through
:func:`common.plotstyle.save_png` (dpi 150, written atomically) and returns its path.

Units: mm for geometry and flank position s, um for clearances and design differences, deg for
phi1.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from common.plotstyle import DESIGN_COLOURS, design_colour, new_figure, save_png

from .analysis import MeshingAnalysis
from .curves import Chain
from .designs import Design
from .export import tooth_outline
from .gear import Gear
from .pipeline import SynthesisResult
from .profiles import from_polar
from .sweep import PAIRINGS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

PAIRING_COLOURS = {"primary": "tab:purple", "fs_addendum_on_cs_dedendum": "tab:orange",
                   "cs_addendum_on_fs_dedendum": "tab:green", "pitch_zone": "tab:brown",
                   "dedendum_on_dedendum": "tab:gray"}
PAIRING_LABELS = {"primary": "primary (FS addendum on CS addendum)",
                  "fs_addendum_on_cs_dedendum": "FS addendum on CS dedendum",
                  "cs_addendum_on_fs_dedendum": "CS addendum on FS dedendum",
                  "pitch_zone": "pitch zone (a point in a pitch blend)",
                  "dedendum_on_dedendum": "dedendum on dedendum"}
BODY_STYLES = {"fs": "-", "cs": "--"}


def _pairing_colour(pairing: str) -> str:
    if pairing in PAIRING_COLOURS:
        return PAIRING_COLOURS[pairing]
    k = PAIRINGS.index(pairing) if pairing in PAIRINGS else len(PAIRINGS)
    return f"C{k % 10}"


# -- tooth pairs ---------------------------------------------------------------------------
def _fs_in_cs(design, phi1: float = 0.0) -> np.ndarray:
    """FS tooth 0 of ``design`` in S2 at ``phi1`` (rad)."""
    gear = design.gear
    s1 = tooth_outline(design.fs, "fs", gear) - np.array([0.0, gear.r_m])
    return gear.kinematics.to_cs(s1, phi1)


def _normal_difference(ref_side, other_side, shift: float) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Signed distance (um) of ``other_side``'s working flank from ``ref_side``'s pieces.

    Positive where the other flank lies outside the reference material (the other design has
    more material there). Returns (gear radius mm, difference um, radii of the other side's
    piece joints).
    """
    chain = Chain(ref_side.pieces)
    work = other_side.pieces[1:5]  # fillet, dedendum, blend, addendum: the lands lie on fixed circles
    pts = np.vstack([c.points for c in work])
    d, _, _ = chain.signed_distance(pts)
    R = np.hypot(pts[:, 0], pts[:, 1] + shift)
    joints = [float(np.hypot(c.points[-1, 0], c.points[-1, 1] + shift)) for c in work[:-1]]
    return R, d * 1e3, joints


def plot_tooth_pairs(result: SynthesisResult, path: str | os.PathLike) -> Path:
    """Both designs' FS tooth 0 in the CS frame at phi1 = 0 with CS tooth space 0.

    Panels: the tooth pair overview (gear-centred CS frame S2, mm); a zoom on the CS dedendum
    where the designs differ; and, when both designs are present, the normal difference
    (um) of the conjugate flanks from the traditional ones versus gear radius, for the FS and
    the CS right flank (positive: the conjugate flank stands out of the traditional material,
    i.e. the conjugate design has more material there).

    Parameters
    ----------
    result : SynthesisResult
    path : path-like
        PNG file to write.

    Returns
    -------
    Path
    """
    gear = result.inputs.gear
    designs = result.designs
    both = "traditional" in designs and "conjugate" in designs
    fig = new_figure(13.0, 10.0 if both else 5.5)
    gs = fig.add_gridspec(2 if both else 1, 2)
    ax, axz = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    _draw_tooth_pairs(ax, axz, designs, gear)
    _zoom_on_pitch_point(ax, axz, designs)
    if both:
        for col, (body, shift, r_p, label) in enumerate((("fs", gear.r_m, gear.r_pf, "FS right flank"),
                                                         ("cs", 0.0, gear.r_pc, "CS right side"))):
            _draw_normal_difference(fig.add_subplot(gs[1, col]), designs["traditional"], designs["conjugate"],
                                    body, shift, r_p, label)
    return save_png(fig, path)


def _draw_tooth_pairs(ax: Axes, axz: Axes, designs: dict[str, Design], gear: Gear) -> None:
    """Each design's FS tooth 0 and CS tooth space 0 on the overview ``ax`` and the zoom ``axz``,
    the CS pitch, tip and root circles on both (gear-centred CS frame S2, mm)."""
    for k, (name, d) in enumerate(designs.items()):
        c = design_colour(name, k)
        fs2 = _fs_in_cs(d)
        cs2 = tooth_outline(d.cs, "cs", gear)
        for a in (ax, axz):
            a.plot(fs2[:, 0], fs2[:, 1], BODY_STYLES["fs"], color=c, lw=1.0, label=f"{name}: FS tooth 0")
            a.plot(cs2[:, 0], cs2[:, 1], BODY_STYLES["cs"], color=c, lw=1.0, label=f"{name}: CS tooth space 0")
    half = np.pi / gear.z_c
    psi = np.linspace(-1.1 * half, 1.1 * half, 200)
    for r, lab in ((gear.r_pc, "CS pitch circle"), (gear.r_ac, "CS tip circle"), (gear.r_fc, "CS root circle")):
        p = from_polar(r, psi)
        for a in (ax, axz):
            a.plot(p[:, 0], p[:, 1], ":", color="0.6", lw=0.7)
        ax.annotate(lab, p[-1], fontsize=7, color="0.4", ha="left", va="center")
    ax.set_aspect("equal")
    ax.set_xlim(-1.25 * half * gear.r_pc, 1.45 * half * gear.r_pc)
    ax.set_title("phi1 = 0 (major axis): FS tooth 0 (solid) in CS tooth space 0 (dashed)")
    ax.set_xlabel("x2 (mm)")
    ax.set_ylabel("y2 (mm), gear-centred CS frame")
    ax.legend(fontsize=7, loc="lower center")


def _zoom_on_pitch_point(ax: Axes, axz: Axes, designs: dict[str, Design]) -> None:
    """Set ``axz`` to a window (mm) around the right CS side's pitch point, marked on ``ax``."""
    # the pitch point is where the dedenda (which differ) meet the shared addenda through the
    # pitch blends
    ref = designs.get("traditional", next(iter(designs.values())))
    centre = ref.cs.addendum.points[0]
    w = 0.02  # half-width of the zoom window (mm)
    axz.set_xlim(centre[0] - w, centre[0] + w)
    axz.set_ylim(centre[1] - w, centre[1] + w)
    axz.set_aspect("equal")
    axz.set_title(f"zoom on the right flanks at the CS pitch point ({2 * w * 1e3:.0f} um window)")
    axz.set_xlabel("x2 (mm)")
    axz.set_ylabel("y2 (mm)")
    axz.grid(True, lw=0.3, alpha=0.5)
    ax.add_patch(_window(centre, w))


def _window(centre: np.ndarray, w: float):
    from matplotlib.patches import Rectangle

    return Rectangle((centre[0] - w, centre[1] - w), 2 * w, 2 * w, fill=False, ec="0.3", lw=0.8)


def _draw_normal_difference(a: Axes, T: Design, C: Design, body: str, shift: float, r_p: float,
                            label: str) -> None:
    """The normal difference (um) of design ``C``'s ``body`` ("fs" or "cs") flank from design
    ``T``'s over gear radius (mm) on ``a``, with the pitch circle (radius ``r_p``, mm) and ``C``'s
    piece joints marked; ``shift`` (mm) makes the body's frame gear-centred."""
    Rd, dd, joints = _normal_difference(getattr(T, body), getattr(C, body), shift)
    a.plot(Rd, dd, color="k", lw=1.0)
    a.axhline(0.0, color="0.5", lw=0.6)
    a.axvline(r_p, color="0.4", ls=":", lw=0.8)
    a.annotate("pitch circle", (r_p, 0.02), xycoords=("data", "axes fraction"), fontsize=7,
               rotation=90, ha="right", va="bottom", color="0.3")
    for rj, lab in zip(joints, ("fillet|dedendum", "dedendum|addendum")):
        a.axvline(rj, color=DESIGN_COLOURS["conjugate"], ls="--", lw=0.6)
        a.annotate(lab, (rj, 0.97), xycoords=("data", "axes fraction"), fontsize=7, rotation=90,
                   ha="right", va="top", color=DESIGN_COLOURS["conjugate"])
    a.set_xlabel("gear radius (mm)")
    a.set_ylabel("conjugate - traditional (um)\nalong the traditional flank's outward normal")
    a.set_title(f"{label}: normal difference of the designs (> 0: conjugate has more material)",
                fontsize=9)
    a.grid(True, lw=0.3, alpha=0.5)


# -- clearance -----------------------------------------------------------------------------
def _sector(a: MeshingAnalysis) -> np.ndarray:
    return (a.phi1_deg >= 0.0) & (a.phi1_deg <= 90.0)


def plot_clearance(result: SynthesisResult, path: str | os.PathLike, *, linthresh_um: float = 0.01) -> Path:
    """Minimum flank clearance (um) of each design over phi1 in [0, 90] deg.

    The y axis is symmetric-logarithmic, linear within +-``linthresh_um`` so that zero and slight
    interference show, logarithmic above so the sub-micron region stays readable. Horizontal
    lines mark the contact tolerance and the mesh tolerance of the analysis and the
    modification margin; meshing intervals are shaded in each design's colour (bars along the
    top edge tell the designs apart).

    Parameters
    ----------
    result : SynthesisResult
    path : path-like
        PNG file to write.
    linthresh_um : float
        Half-width (um) of the linear part of the y axis.

    Returns
    -------
    Path
    """
    fig = new_figure(11.0, 6.0)
    ax = fig.add_subplot()
    top = 1.0
    for k, (name, a) in enumerate(result.analyses.items()):
        c = design_colour(name, k)
        m = _sector(a)
        # the designs share the addenda, so their curves coincide over most of the range: the
        # first is drawn wide underneath, the later ones dashed on top
        ax.plot(a.phi1_deg[m], a.clearance_um[m], color=c, lw=2.6 if k == 0 else 1.3,
                ls="-" if k == 0 else (0, (5, 2)), zorder=2 + k,
                label=f"{name}: min clearance {a.min_clearance_um:.4f} um at {a.min_clearance_phi1_deg:.2f} deg")
        ax.plot([a.min_clearance_phi1_deg], [a.min_clearance_um], "o", color=c, ms=4)
        for j, (lo, hi) in enumerate(a.meshing_intervals_deg):
            ax.axvspan(lo, hi, color=c, alpha=0.08, lw=0)
            ax.axvspan(lo, hi, ymin=top - 0.03, ymax=top, color=c, alpha=0.6, lw=0,
                       label=f"{name}: meshing interval" if j == 0 else None)
        top -= 0.035
    s = next(iter(result.analyses.values())).settings
    ax.axhline(s["contact_tolerance_um"], color="k", ls="--", lw=0.9,
               label=f"contact tolerance {s['contact_tolerance_um']:g} um")
    ax.axhline(s["mesh_tolerance_um"], color="k", ls="-.", lw=0.9,
               label=f"mesh tolerance {s['mesh_tolerance_um']:g} um")
    margin = result.inputs.modification.margin_um
    ax.axhline(margin, color="0.5", ls=":", lw=0.9, label=f"modification margin {margin:g} um")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_yscale("symlog", linthresh=linthresh_um, linscale=0.6)
    hi = max(float(np.max(a.clearance_um[_sector(a)])) for a in result.analyses.values())
    lo = min(float(np.min(a.clearance_um[_sector(a)])) for a in result.analyses.values())
    ax.set_ylim(min(-linthresh_um, 1.5 * lo), 3.0 * hi)
    ax.set_xlim(0.0, 90.0)
    ax.set_xticks(np.arange(0, 91, 10))
    ax.set_xlabel("phi1 (deg) from the major axis")
    ax.set_ylabel(f"minimum clearance (um), symlog (linear within +-{linthresh_um:g} um)")
    ax.set_title("Minimum clearance of FS tooth 0's right flank to CS tooth space 0")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=8, loc="lower right")
    return save_png(fig, path)


# -- contact position ----------------------------------------------------------------------
def plot_contact_position(result: SynthesisResult, path: str | os.PathLike) -> Path:
    """Contact position s (mm) on the FS flank versus phi1 (deg), one panel per design.

    Every contact track is drawn in its pairing's colour. Horizontal lines mark the FS flank
    pieces (s measured from the start of the fillet), grey bands the double-point meshing
    intervals (two contact points at one phi1) and hatched bands the re-entry flank intervals
    (flank points contacted at two separate phi1).

    Parameters
    ----------
    result : SynthesisResult
        Its meshing analyses (``result.analyses``) give the tracks and intervals.
    path : path-like
        PNG file to write; returned.
    """
    analyses = result.analyses
    n = len(analyses)
    fig = new_figure(7.0 * n, 6.5)
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    ends = [t.phi1[-1] for a in analyses.values() for t in a.tracks]
    x_hi = min(90.0, 10.0 * np.ceil((max(ends, default=80.0) + 5.0) / 10.0))
    for ax, (name, a) in zip(axes, analyses.items()):
        for lo, hi in a.double_point_deg:
            ax.axvspan(lo, hi, color="0.5", alpha=0.2, lw=0, label="double-point meshing")
        for lo, hi in a.reentry_flank_mm:
            ax.axhspan(lo, hi, fc="none", ec="0.8", hatch="//", lw=0, label="re-entry flank interval")
        for piece, (s0, s1) in a.flank_s_mm.items():
            ax.axhline(s0, color="0.6", lw=0.6)
            ax.annotate(piece, (1.0, 0.5 * (s0 + s1)), xycoords=("axes fraction", "data"), xytext=(-3, 0),
                        textcoords="offset points", ha="right", va="center", fontsize=8, color="0.35")
        ax.axhline(max(s1 for _, s1 in a.flank_s_mm.values()), color="0.6", lw=0.6)
        for t in a.tracks:
            ax.plot(t.phi1, t.s, "-", marker=".", ms=3, lw=1.2, color=_pairing_colour(t.pairing),
                    label=PAIRING_LABELS.get(t.pairing, t.pairing))
        ax.set_xlim(0.0, x_hi)
        ax.set_xlabel("phi1 (deg)")
        ax.set_title(f"{name}: {len(a.tracks)} contact track(s), meshing "
                     + ", ".join(f"{lo:.2f}-{hi:.2f}" for lo, hi in a.meshing_intervals_deg) + " deg",
                     fontsize=9)
        ax.grid(True, lw=0.3, alpha=0.5)
    seen = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    order = [PAIRING_LABELS.get(k, k) for k in PAIRINGS] + ["double-point meshing", "re-entry flank interval"]
    labels = sorted(seen, key=lambda lab: order.index(lab) if lab in order else len(order))
    fig.legend([seen[lab] for lab in labels], labels, loc="outside lower center", ncol=3, fontsize=8)
    axes[0].set_ylabel("contact position s on the FS right flank (mm from the fillet start)")
    all_s = [v for a in analyses.values() for v in np.ravel(list(a.flank_s_mm.values()))]
    axes[0].set_ylim(min(all_s) - 0.01, max(all_s) + 0.01)
    return save_png(fig, path)


def plot_all(result: SynthesisResult, directory: str | os.PathLike) -> list[Path]:
    """All figures into ``directory`` (created if missing).

    Returns
    -------
    list of Path
        ``tooth_pairs.png``, ``clearance.png``, ``contact_position.png``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [plot_tooth_pairs(result, directory / "tooth_pairs.png"),
            plot_clearance(result, directory / "clearance.png"),
            plot_contact_position(result, directory / "contact_position.png")]
