"""The meshing stage as one function: a design and its planar analysis -> mesh files and figures."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from common.errors import InputError
from common.geometry import rotation
from synthesis.analysis import MeshingAnalysis
from synthesis.designs import Design
from synthesis.gear import Gear

from .checks import flank_deviation_um, flank_element_um, group_counts, shared_nodes
from .io import MeshData, extract, write_vtu
from .mesh import generate
from .model import MeshSettings


class MeshError(InputError):
    """Bad mesh input, a profile that cannot be meshed, or a mesh that fails its checks."""


@dataclass
class MeshResult:
    """The meshing stage's result for one design, to the runner (cases): the mesh arrays that go
    on to fea, and the figures of its summary (``mesh.json``: counts, flank element sizes, flank
    deviation in um, quality, seconds)."""

    design: str
    preset: str
    data: MeshData
    summary: dict = field(default_factory=dict)


def check_settings(settings: MeshSettings, gear: Gear, field_prefix: str) -> None:
    """Refuse sizes that cannot mesh the teeth: non-positive, or not a few per flank."""
    tooth_um = (gear.ha + gear.hf) * gear.m * 1e3
    for name in ("flank_size_um", "far_flank_size_um", "coarse_size_um"):
        v = getattr(settings, name)
        if not v > 0:
            raise MeshError(f"{field_prefix}.{name}", f"must be positive (got {v})")
    for name in ("flank_size_um", "far_flank_size_um"):
        v = getattr(settings, name)
        if v > tooth_um / 4:
            raise MeshError(f"{field_prefix}.{name}", f"{v} um is too large for a {tooth_um:.0f} um tooth: "
                                                      f"use at most {tooth_um / 4:.0f} um (four elements per flank)")
    if settings.flank_size_um > settings.far_flank_size_um:
        raise MeshError(f"{field_prefix}.flank_size_um", "must not exceed far_flank_size_um")
    if settings.band_size_um < 0 or settings.band_size_um > settings.flank_size_um:
        raise MeshError(f"{field_prefix}.band_size_um", f"must lie in [0, flank_size_um = {settings.flank_size_um}] "
                                                        f"(got {settings.band_size_um}; 0 switches band refinement off)")
    for name in ("band_within_um", "band_reach_um"):
        if settings.band_size_um > 0 and not getattr(settings, name) > 0:
            raise MeshError(f"{field_prefix}.{name}", f"must be positive (got {getattr(settings, name)})")
    if settings.rim_layers < 1:
        raise MeshError(f"{field_prefix}.rim_layers", f"must be at least 1 (got {settings.rim_layers})")
    if not 0 < settings.grading <= 2:
        raise MeshError(f"{field_prefix}.grading", f"must lie in (0, 2] (got {settings.grading})")
    if settings.cs_outer_radius_mm <= gear.r_fc + 0.1 * gear.m:
        raise MeshError("mesh.cs_outer_radius_mm", f"must exceed the CS root radius {gear.r_fc:.3f} mm by a rim")
    if settings.order not in (1, 2):
        raise MeshError("mesh.element_order", f"must be 1 or 2 (got {settings.order})")


def check_profile(design: Design) -> None:
    """Refuse a tooth outline that crosses itself or its neighbour (it could not be meshed)."""
    from shapely.geometry import LineString

    from synthesis.export import tooth_outline

    gear = design.gear
    for body, z in (("fs", gear.z_f), ("cs", gear.z_c)):
        side = getattr(design, body)
        one = tooth_outline(side, body, gear)
        # three consecutive teeth (spaces) along the outline, which turns counter-clockwise for
        # the FS and clockwise for the CS: also catches a tooth that runs into its neighbour
        sense = 1.0 if body == "fs" else -1.0
        parts = []
        for k in (-1, 0, 1):
            parts.append(one @ rotation(sense * 2.0 * np.pi * k / z).T)
        line = np.vstack([parts[0], parts[1][1:], parts[2][1:]])
        if not LineString(line).is_simple:
            raise MeshError(f"{body} profile", f"the {design.name} {body.upper()} tooth outline intersects itself "
                                               "or its neighbour; check the profile inputs ([profile])")


def mesh_design(gmsh, design: Design, analysis: MeshingAnalysis, settings: MeshSettings, preset: str,
                progress=None) -> MeshResult:
    """Mesh one design in a fresh gmsh model and check the result."""
    t0 = time.perf_counter()
    try:
        topo, report = generate(gmsh, design, analysis, settings, progress)
    except Exception as e:
        if type(e) is not Exception:  # gmsh raises plain Exception; anything else is a bug
            raise
        raise MeshError(f"mesh.{preset}", f"gmsh could not mesh the {design.name} design: {e}") from None
    data = extract(gmsh)
    dev = flank_deviation_um(data, design)
    names = [f"{b}_t{i:03d}_{s}" for b in ("fs", "cs") for i, s in report.engaged]
    h_min, h_max = flank_element_um(data, names)
    counts = group_counts(data)
    gear = design.gear
    summary = {
        "nodes": int(len(data.points)),
        "elements": int(len(data.triangles)),
        "element_type": "triangle6" if settings.order == 2 else "triangle",
        "boundary_elements": int(len(data.lines)),
        "flank_element_um": [round(h_min, 3), round(h_max, 3)],
        "engaging_flanks": len(report.engaged),
        "max_flank_deviation_um": float(f"{dev['max']:.3g}"),
        "min_quality": round(report.min_quality, 4),
        "shared_nodes": shared_nodes(data),
        "flank_groups": counts,
        "seconds": round(time.perf_counter() - t0, 2),
        "preset": preset,
    }
    if summary["shared_nodes"]:
        raise MeshError("mesh", f"{summary['shared_nodes']} nodes are shared by the FS and the CS")
    if counts != {"fs": 2 * gear.z_f, "cs": 2 * gear.z_c}:
        raise MeshError("mesh", f"flank groups {counts}, expected {2 * gear.z_f} and {2 * gear.z_c}")
    if report.min_quality <= 0:
        raise MeshError(f"mesh.{preset}", f"the mesh has inverted elements (min SICN {report.min_quality:.3g}); "
                                          "refine curvature_elements or the sizes")
    return MeshResult(design.name, preset, data, summary)


def mesh_alone(design: Design, analysis: MeshingAnalysis, settings: MeshSettings, preset: str,
               progress=None, write_to: Path | None = None) -> MeshResult:
    """:func:`mesh_design` in a gmsh session of its own; ``write_to``: also the mesh files."""
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        res = mesh_design(gmsh, design, analysis, settings, preset, progress)
        if write_to is not None:
            write_outputs(gmsh, res, write_to)
        return res
    finally:
        gmsh.finalize()


def write_outputs(gmsh, result: MeshResult, directory: Path) -> None:
    """mesh.msh (gmsh 4.1 binary, current model), mesh.vtu, mesh.npz and the sector picture."""
    from .plots import plot_sector

    directory.mkdir(parents=True, exist_ok=True)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 1)  # exact coordinates, a third of the size, faster to read
    gmsh.write(str(directory / "mesh.msh"))
    write_vtu(result.data, directory / "mesh.vtu")
    result.data.save_npz(directory / "mesh.npz")
    plot_sector(result, directory / "mesh_sector.png")
