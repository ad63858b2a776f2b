"""The full gear model of swg's mesh as a two-step CalculiX/Abaqus deck (:func:`gear_deck`).

Both rings of the mesh plus a rigid wave generator: one ring of six-node triangles inside the
flexspline whose nodes are all prescribed (:func:`_wg_ring`, driven onto the generator contour
by :func:`_wg_target`); the contact pairs, grounded springs, the mean-rotation equation and the
mounting and load steps. The result is a :class:`fea.calculix.inp.DeckSpec` for
:func:`fea.calculix.inp.write_inp`. Units are swg's: mm, N, MPa; angles from +Y towards +X.
"""

from __future__ import annotations

import numpy as np

from meshing.io import MeshData
from synthesis.gear import Gear

from ..core.material import STEEL, Material
from ..gear.wave_generator import WaveGenerator
from .inp import Contact, DeckSpec, Step, mean_rotation_equation


def _wg_ring(r_out: float, width: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One layer of 2n six-node triangles on the ring r_out - width < r < r_out: points, triangles
    and the n outer lines (local numbering; angles from +Y towards +X)."""
    psi = 2.0 * np.pi * np.arange(n) / n
    half = psi + np.pi / n
    polar = lambda r, a: np.stack([r * np.sin(a), r * np.cos(a)], axis=1)
    r_in, r_mid = r_out - width, r_out - width / 2.0
    pts = np.vstack([polar(r_out, psi), polar(r_in, psi), polar(r_out, half), polar(r_in, half),
                     polar(r_mid, psi), polar(r_mid, half)])
    k, k1 = np.arange(n), (np.arange(n) + 1) % n
    O, I, OM, IM, R, D = (j * n for j in range(6))  # offsets of the six node rows
    tri = np.vstack([np.stack([I + k, I + k1, O + k1, IM + k, R + k1, D + k], axis=1),
                     np.stack([I + k, O + k1, O + k, D + k, OM + k, R + k], axis=1)])
    return pts, tri, np.stack([O + k, O + k1, OM + k], axis=1)


def _wg_target(gear: Gear, wpts: np.ndarray, r_rim: float) -> np.ndarray:
    """Positions (mm) of the generator ring's points ``wpts`` mounted on the generator contour."""
    # the generator's material points go to the contour along its normal, keeping their depth
    wg = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m, gear.rim_thickness / 2.0)
    t = np.arctan2(wpts[:, 0], wpts[:, 1])
    nrm = np.stack([wg.a * np.sin(t), wg.b * np.cos(t)], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    depth = r_rim - np.hypot(wpts[:, 0], wpts[:, 1])
    return wg.ellipse(t) - (wg.offset + depth)[:, None] * nrm


def _teeth_lines(data: MeshData, body: str, kinds: tuple[str, ...]) -> np.ndarray:
    """Boundary lines of every tooth group ``<body>_tNNN_<kind>`` with a kind in ``kinds``."""
    return np.vstack([data.lines[data.line_group == g] for g, nm in enumerate(data.group_names)
                      if nm.startswith(body + "_t") and nm.rsplit("_", 1)[1] in kinds])


def _springs(points: np.ndarray, fs_rim_nodes: np.ndarray, ref: int, hold: float) -> list[tuple[int, int, float]]:
    """Grounded springs (node, dof, N/mm): x at the FS rim nodes nearest 0 and 180 deg, y nearest
    +-90 deg, and the reference node's rotation dof."""
    psi = np.degrees(np.arctan2(*points[fs_rim_nodes].T))
    near = lambda deg: int(fs_rim_nodes[np.argmin(np.abs((psi - deg + 180.0) % 360.0 - 180.0))])
    return [(near(0.0), 1, hold), (near(180.0), 1, hold), (near(90.0), 2, hold), (near(-90.0), 2, hold),
            (ref, 1, hold)]


def _steps(wg_nodes: np.ndarray, wg_shift: np.ndarray, ref: int, torque: float | None,
           rotation: float | None) -> list[Step]:
    """Mounting (generator nodes shifted by ``wg_shift``, mm; flank pair off), then the load on
    the reference node: ``torque`` (N mm) as a force, else ``rotation`` (rad) as a value."""
    out = ("CS_RIM",)
    mount = Step(nlgeom=True, remove=(1,), displacements=[(wg_nodes, wg_shift)],
                 increments=(0.1, 1.0, 1e-4, 0.25), print_sets=out)
    load = Step(nlgeom=True, add=(1,), increments=(0.05, 1.0, 1e-5, 0.2), print_sets=out)
    if torque is not None:
        load.loads = [([ref], [[torque, 0.0]])]
    else:
        load.dof_values = [(ref, 1, rotation)]
    return [mount, load]


def gear_deck(data: MeshData, gear: Gear, *, torque: float | None = None, rotation: float | None = None,
              material: Material | None = None, plane: str = "strain", thickness: float = 1.0,
              penalty_flank: float = 1e6, penalty_wg: float = 1e5, friction: float | None = None,
              wg_width: float = 0.5, hold: float = 1.0) -> DeckSpec:
    """The full gear model of swg's mesh (``meshing.io.MeshData``) as a two-step ccx deck.

    Bodies FS, CS and WG (the rigid wave generator: one ring of elements inside the FS whose
    nodes are all prescribed, driven in step 1 from the FS inner-rim circle onto the generator
    contour, the neutral ellipse offset inward by s/2, :class:`fea.gear.wave_generator.WaveGenerator`;
    its outer surface interpolates the exact contour quadratically). Contact pairs, face to face,
    penalty in MPa/mm: 0 FS inner rim on the WG (frictionless), 1 every FS flank and tip on every
    CS flank, tip and root (``friction`` optional). The CS outer rim is held.

    Step 1 (NLGEOM, total Lagrangian like swg's default): mounting. The undeformed FS overlaps
    the CS (its tips stand beyond the CS tips), so pair 1 is switched off with ``*MODEL CHANGE``
    (checked on ccx 2.20: it may be removed in the first step and added in a later one).
    Step 2 (NLGEOM): pair 1 on, and the FS inner rim loaded through an extra reference node whose
    dof 1 is the rim's mean rotation (``*EQUATION``, :func:`mean_rotation_equation`): either
    ``torque`` (N mm over the thickness, + counter-clockwise, the sign that loads the left flanks
    beside +Y, as the torque of ``swg solve``) as a force on that dof, or ``rotation`` (rad,
    the mean rotation from the undeformed state, which the symmetric mounting leaves near zero).
    The transmitted torque is in the .dat file as the moment about the origin of pair 1 (CF) and
    as the moment of the CS rim reactions.

    Why not ccx's own devices (checked, docs/calculix.md): ``*RIGID BODY`` works in 2D but keeps
    the generator's shape, which must change from the FS's inner circle (nothing overlaps at the
    start) to the contour; ``*COUPLING`` with ``*DISTRIBUTING`` on a CPE6 surface silently
    transmits nothing.

    Weak grounded springs (``hold`` N/mm; ``hold`` N mm/rad on the reference node) remove the
    rigid-body modes that only contact would hold: together about 900 N mm/rad against rotation
    (0.1 N mm at 100 urad, against torques of 1e3-1e4 N mm).

    Limitation: under ``torque`` the rotation is load controlled, so the flanks must touch at the
    end of mounting (they do within about 0.3 um at the major axis) or ccx meets a nearly free
    rotation; if it does not converge, use ``rotation`` (displacement control, as swg does).
    """
    if (torque is None) == (rotation is None):
        raise ValueError("give exactly one of torque and rotation")
    mat = material or STEEL
    n0 = len(data.points)
    rim = data.group("fs_inner_rim")
    r_rim = float(np.hypot(*data.points[rim[0, 0]]))
    wpts, wtri, wlines = _wg_ring(r_rim, wg_width, len(rim))
    ref = n0 + len(wpts)
    nodes = np.vstack([data.points, wpts, [[0.0, 0.0]]])
    tri = np.vstack([data.triangles, wtri + n0])
    fs_rim_nodes = np.unique(rim)
    return DeckSpec(
        nodes, tri,
        {"FS": (np.nonzero(data.body == 0)[0], mat), "CS": (np.nonzero(data.body == 1)[0], mat),
         "WG": (np.arange(len(data.triangles), len(tri)), mat)},
        plane=plane, thickness=thickness,
        surfaces={"FS_RIM_S": rim, "WG_S": wlines + n0, "FS_TEETH": _teeth_lines(data, "fs", ("right", "left", "tip")),
                  "CS_TEETH": _teeth_lines(data, "cs", ("right", "left", "tip", "root"))},
        node_sets={"FS_RIM": fs_rim_nodes, "CS_RIM": np.unique(data.group("cs_outer_rim")),
                   "WG_NODES": np.arange(n0, ref), "REF": [ref]},
        fixed={"CS_RIM": (1, 2), "REF": (2, 3)},
        contacts=[Contact("FS_RIM_S", "WG_S", penalty_wg),
                  Contact("FS_TEETH", "CS_TEETH", penalty_flank, friction=friction)],
        springs=_springs(data.points, fs_rim_nodes, ref, hold),
        equations=[mean_rotation_equation(nodes, rim, ref)],
        steps=_steps(np.arange(n0, ref), _wg_target(gear, wpts, r_rim) - wpts, ref, torque, rotation),
        heading=f"swg gear model: z_f {gear.z_f}, z_c {gear.z_c}, m {gear.m} mm, plane {plane}, "
                f"thickness {thickness} mm")
