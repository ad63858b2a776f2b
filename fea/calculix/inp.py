"""Abaqus/CalculiX input decks from swg's arrays: 6-node triangles, contact pairs, steps.

The deck is written for CalculiX 2.20 (``ccx``) and keeps to keywords Abaqus reads too.
Units are swg's: mm, N, MPa. Node and element numbers in the deck are the array indices + 1.

What CalculiX does with it (checked on ccx 2.20, docs/calculix.md):

- CPE6 / CPS6 take the corners counter-clockwise, then the mid-edge nodes of edges (1,2), (2,3),
  (3,1): gmsh's order. ccx rejects clockwise elements, so :func:`ccw_triangles` flips them.
- Plane elements are expanded internally into 15-node wedges of the section thickness; forces
  (loads, reactions, contact forces) are totals over that thickness, pressures are pressures.
- The penalty of ``*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR`` is the slope of pressure
  over penetration (MPa/mm), so in 2D it means what swg's ``eps`` means and does not scale with
  the thickness.
- Face-to-face penalty contact (``TYPE=SURFACE TO SURFACE``): node-to-surface with quadratic
  elements gives alternating corner and mid-side pressures. All pairs of
  one deck must be of one type.

:func:`write_inp` writes a :class:`DeckSpec`; :func:`gear_deck` builds the spec of the full gear
model; :func:`read_dat` and :func:`read_frd` read back what the decks ask ccx to write.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.material import Material

# flipping corners 2 and 3 swaps the mid-edge nodes of edges (1,2) and (3,1)
_FLIP = np.array([0, 2, 1, 5, 4, 3])


@dataclass
class Contact:
    """One contact pair: surface names, penalty slope (MPa/mm), optional Coulomb friction.

    ``stick_slope`` (MPa/mm) is ccx's tangential stiffness before slip; default penalty / 100,
    the ratio the CalculiX manual recommends.
    """

    slave: str
    master: str
    penalty: float
    friction: float | None = None
    stick_slope: float | None = None


@dataclass
class Step:
    """One ``*STATIC`` step.

    Parameters
    ----------
    displacements : list of (nodes (K,), values (K, 2))
        Prescribed in-plane displacements (mm), ramped over the step; held in later steps.
    loads : list of (nodes (K,), forces (K, 2))
        Concentrated forces (N, total over the thickness), ramped over the step.
    dof_values : list of (node, dof, value)
        Single prescribed dofs (e.g. the mean rotation node of :func:`mean_rotation_equation`).
    increments : (initial, period, minimum, maximum)
        ccx's automatic time incrementation (step time 1).
    remove, add : indices into ``DeckSpec.contacts`` switched off / on at the start of the step
        (``*MODEL CHANGE, TYPE=CONTACT PAIR``).
    print_sets : node sets whose reaction forces go to the .dat file.
    max_increments : ccx's limit on the increments of the step (``INC``; ccx's default 100).
    """

    displacements: list = field(default_factory=list)
    loads: list = field(default_factory=list)
    dof_values: list = field(default_factory=list)
    nlgeom: bool = False
    increments: tuple[float, float, float, float] = (0.1, 1.0, 1e-5, 0.25)
    remove: tuple[int, ...] = ()
    add: tuple[int, ...] = ()
    print_sets: tuple[str, ...] = ()
    max_increments: int | None = None
    output_every: int = 10_000  # increments between outputs; the step's end is always written


@dataclass
class DeckSpec:
    """Everything :func:`write_inp` needs, as arrays.

    Parameters
    ----------
    nodes : (N, 2) mm.
    triangles : (M, 6) node indices, gmsh / scikit-fem order (corners, then mid-edges of
        edges (0,1), (1,2), (2,0)); any orientation.
    bodies : name -> (element indices, Material); every element in exactly one body.
    plane : "strain" (CPE6) or "stress" (CPS6).
    thickness : section thickness (mm): the face width; forces in the deck are totals over it.
    surfaces : name -> boundary lines (L, 3) (two ends, then the middle, as ``MeshData.lines``).
    node_sets : name -> node indices.
    fixed : node set -> dofs (1 = x, 2 = y) held at zero in every step.
    springs : list of (node, dof, stiffness N/mm) grounded springs (SPRING1): weak holds for
        rigid-body modes that contact alone does not remove.
    equations : list of (nodes, dofs, coefficients): linear constraints sum c u = 0
        (``*EQUATION``); the first term's dof is eliminated, so it must carry no other
        constraint or prescribed value.
    contacts : list of :class:`Contact`, all face to face.
    steps : list of :class:`Step`, in order.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    bodies: dict
    plane: str = "strain"
    thickness: float = 1.0
    surfaces: dict = field(default_factory=dict)
    node_sets: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    contacts: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    equations: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    heading: str = "swg"


def ccw_triangles(nodes: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (M, 6) reordered counter-clockwise (positive signed area), and the flip mask."""
    p = nodes[triangles[:, :3]]
    a, b = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area2 = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    if np.any(area2 == 0.0):
        raise ValueError("degenerate triangle (zero area)")
    flipped = area2 < 0.0
    out = triangles.copy()
    out[flipped] = triangles[flipped][:, _FLIP]
    return out, flipped


def line_faces(triangles: np.ndarray, lines: np.ndarray, n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Element index and face number (1, 2, 3 for S1, S2, S3) of every boundary line.

    ``triangles`` in ccx order (:func:`ccw_triangles`): face k joins corners k and k + 1. A line
    matches the element whose corners are its two ends (bodies have separate nodes, so a boundary
    line has one element); raises if a line has none.
    """
    ends = np.sort(np.stack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]], axis=1), axis=2)
    key = (ends[..., 0].astype(np.int64) * n_nodes + ends[..., 1]).ravel()  # element-major, face-minor
    order = np.argsort(key, kind="stable")
    le = np.sort(lines[:, :2], axis=1)
    q = le[:, 0].astype(np.int64) * n_nodes + le[:, 1]
    pos = np.clip(np.searchsorted(key[order], q), 0, len(key) - 1)
    hit = key[order][pos] == q
    if not hit.all():
        raise ValueError(f"{int((~hit).sum())} boundary lines are no element's edge")
    flat = order[pos]
    elem, face = flat // 3, flat % 3
    # the middle node must be that face's mid-edge node, or the line belongs to another mesh
    if not np.array_equal(triangles[elem, 3 + face], lines[:, 2]):
        raise ValueError("boundary line mid nodes differ from the elements' mid-edge nodes")
    return elem, face + 1


def mean_rotation_equation(points: np.ndarray, lines: np.ndarray, ref_node: int,
                           ref_dof: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``*EQUATION`` terms making dof ``ref_dof`` of ``ref_node`` the mean rotation (rad) about
    the origin of the boundary ``lines``: theta = (1/L) integral (x u_y - y u_x) / r^2 ds, as
    :func:`fea.core.constraints.mean_rotation`. A force on that dof is then a torque (N mm) that the
    lines share as tangential nodal loads; a prescribed value drives the rotation and its
    reaction is the torque.

    Returns (nodes, dofs, coefficients) of ``sum c u - u_ref = 0``, the largest rim term first
    (ccx eliminates the first dof, so the reference dof stays free for a load or a value).
    """
    xi, w = np.polynomial.legendre.leggauss(4)
    xi, w = 0.5 * (xi + 1.0), 0.5 * w
    N = np.stack([(1 - xi) * (1 - 2 * xi), xi * (2 * xi - 1), 4 * xi * (1 - xi)], axis=1)  # ends, middle
    dN = np.stack([4 * xi - 3, 4 * xi - 1, 4 - 8 * xi], axis=1)
    X = points[lines]  # (L, 3, 2)
    x = np.einsum("qa,lak->lqk", N, X)
    ds = np.linalg.norm(np.einsum("qa,lak->lqk", dN, X), axis=-1) * w  # (L, Q)
    r2 = (x ** 2).sum(axis=-1)
    cx = np.einsum("qa,lq->la", N, -x[..., 1] / r2 * ds)
    cy = np.einsum("qa,lq->la", N, x[..., 0] / r2 * ds)
    nodes = np.unique(lines)
    c = np.zeros((len(points), 2))
    np.add.at(c[:, 0], lines.ravel(), cx.ravel())
    np.add.at(c[:, 1], lines.ravel(), cy.ravel())
    c = c[nodes] / ds.sum()
    n = np.repeat(nodes, 2)
    d = np.tile([1, 2], len(nodes))
    coef = c.ravel()
    first = int(np.argmax(np.abs(coef)))
    order = np.r_[first, np.delete(np.arange(len(coef)), first)]
    return np.r_[n[order], ref_node], np.r_[d[order], ref_dof], np.r_[coef[order], -1.0]


def _real(x: float) -> str:
    """A real with a decimal point: ccx tells the dof line of *SPRING from its constant by it."""
    s = f"{float(x):.12g}"
    if "." in s or "n" in s:  # nan, inf
        return s
    return s.replace("e", ".e") if "e" in s else s + "."


def _ids(rows, per_line: int = 16) -> str:
    """1-based ids, comma separated, at most ``per_line`` per line (ccx reads up to 16)."""
    a = np.asarray(rows, dtype=np.int64).ravel() + 1
    return "\n".join(", ".join(map(str, a[i:i + per_line])) for i in range(0, len(a), per_line))


def _material(f, name: str, mat: Material) -> None:
    f.write(f"*MATERIAL, NAME={name}\n*ELASTIC\n{_real(mat.E)}, {_real(mat.nu)}\n")


def write_inp(path: str | Path, spec: DeckSpec) -> None:
    """Write ``spec`` as a CalculiX/Abaqus input deck at ``path`` (conventionally ``job.inp``).

    Outputs requested in every step: ``*NODE FILE`` U, RF; ``*EL FILE`` S; ``*CONTACT FILE``
    CSTR, CDIS (all to ``job.frd``); in ``job.dat`` the reaction forces of ``Step.print_sets``
    (with totals), the contact stresses at every active slave integration point (CSTR) and
    the total contact force and its moment about the origin of every pair (CF).
    """
    nodes = np.asarray(spec.nodes, dtype=float)
    tri, _ = ccw_triangles(nodes, np.asarray(spec.triangles))
    n_el = len(tri)
    owner = np.full(n_el, -1)
    for k, (elems, _) in enumerate(spec.bodies.values()):
        if np.any(owner[elems] >= 0):
            raise ValueError("an element belongs to two bodies")
        owner[elems] = k
    if np.any(owner < 0):
        raise ValueError("every element must belong to a body")
    etype = {"strain": "CPE6", "stress": "CPS6"}[spec.plane]
    with open(path, "w") as f:
        f.write(f"*HEADING\n{spec.heading}\n*NODE, NSET=NALL\n")
        f.writelines(f"{i + 1}, {_real(x)}, {_real(y)}, 0\n" for i, (x, y) in enumerate(nodes))
        for name, (elems, _) in spec.bodies.items():
            elems = np.sort(np.asarray(elems))
            f.write(f"*ELEMENT, TYPE={etype}, ELSET={name}\n")
            f.writelines(f"{e + 1}, " + ", ".join(str(n + 1) for n in tri[e]) + "\n" for e in elems)
        for j, (node, dof, k_spring) in enumerate(spec.springs):
            eid = n_el + j + 1
            f.write(f"*ELEMENT, TYPE=SPRING1, ELSET=SPR{j}\n{eid}, {node + 1}\n"
                    f"*SPRING, ELSET=SPR{j}\n{dof}\n{_real(k_spring)}\n")
        for name, ids in spec.node_sets.items():
            f.write(f"*NSET, NSET={name}\n{_ids(np.unique(ids))}\n")
        for name, lines in spec.surfaces.items():
            elem, face = line_faces(tri, np.asarray(lines), len(nodes))
            f.write(f"*SURFACE, NAME={name}, TYPE=ELEMENT\n")
            f.writelines(f"{e + 1}, S{s}\n" for e, s in zip(elem, face))
        for name, (_, mat) in spec.bodies.items():
            _material(f, f"M_{name}", mat)
            f.write(f"*SOLID SECTION, ELSET={name}, MATERIAL=M_{name}\n{_real(spec.thickness)}\n")
        for nodes_e, dofs_e, coef in spec.equations:
            f.write(f"*EQUATION\n{len(coef)}\n")
            terms = [f"{n + 1}, {d}, {_real(c)}" for n, d, c in zip(nodes_e, dofs_e, coef)]
            f.writelines(", ".join(terms[i:i + 4]) + "\n" for i in range(0, len(terms), 4))
        for name, dofs in spec.fixed.items():
            f.write("*BOUNDARY\n" + "".join(f"{name}, {d}, {d}\n" for d in dofs))
        for k, c in enumerate(spec.contacts):
            f.write(f"*SURFACE INTERACTION, NAME=I{k}\n*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n"
                    f"{_real(c.penalty)}\n")
            if c.friction:
                lam = c.stick_slope if c.stick_slope is not None else c.penalty / 100.0
                f.write(f"*FRICTION\n{_real(c.friction)}, {_real(lam)}\n")
            f.write(f"*CONTACT PAIR, INTERACTION=I{k}, TYPE=SURFACE TO SURFACE\n{c.slave}, {c.master}\n")
        active = set(range(len(spec.contacts)))
        for step in spec.steps:
            active = (active - set(step.remove)) | set(step.add)
            _write_step(f, spec, step, sorted(active))


def _write_step(f, spec: DeckSpec, step: Step, active: list[int]) -> None:
    inc = "" if step.max_increments is None else f", INC={step.max_increments}"
    f.write(f"*STEP{', NLGEOM' if step.nlgeom else ''}{inc}\n")
    for verb, which in (("REMOVE", step.remove), ("ADD", step.add)):
        if which:
            f.write(f"*MODEL CHANGE, TYPE=CONTACT PAIR, {verb}\n")
            f.writelines(f"{spec.contacts[k].slave}, {spec.contacts[k].master}\n" for k in which)
    f.write("*STATIC\n" + ", ".join(_real(v) for v in step.increments) + "\n")
    for nodes, values in step.displacements:
        f.write("*BOUNDARY\n")
        for n, (ux, uy) in zip(np.asarray(nodes), np.asarray(values)):
            f.write(f"{n + 1}, 1, 1, {_real(ux)}\n{n + 1}, 2, 2, {_real(uy)}\n")
    if step.dof_values:
        f.write("*BOUNDARY\n" + "".join(f"{n + 1}, {d}, {d}, {_real(v)}\n" for n, d, v in step.dof_values))
    for nodes, forces in step.loads:
        f.write("*CLOAD\n")
        for n, (fx, fy) in zip(np.asarray(nodes), np.asarray(forces)):
            f.write(f"{n + 1}, 1, {_real(fx)}\n{n + 1}, 2, {_real(fy)}\n")
    every = f", FREQUENCY={step.output_every}"
    f.write(f"*NODE FILE{every}\nU, RF\n*EL FILE{every}\nS\n*CONTACT FILE{every}\nCSTR, CDIS\n")
    for name in step.print_sets:
        f.write(f"*NODE PRINT, NSET={name}, TOTALS=YES{every}\nRF\n")
    if active:
        f.write(f"*CONTACT PRINT{every}\nCSTR\n")
        for c in (spec.contacts[k] for k in active):  # ccx refuses CF of a removed pair
            f.write(f"*CONTACT PRINT, SLAVE={c.slave}, MASTER={c.master}{every}\nCF\n")
    f.write("*END STEP\n")


# block headings of a ccx .dat file (every heading ends with the block's time)
_BLOCK = re.compile(r"^\s*(forces \(fx,fy,fz\) for set (\S+)"
                    r"|contact stress \(slave element\+face,press,tang1,tang2\)"
                    r"|statistics for slave set (\S+), master set \S+)")


def read_dat(path: str | Path) -> dict:
    """The last increment's blocks of a ccx .dat file: ``{"RF <set>": (n, 4) node, fx, fy, fz;
    "CSTR": (n, 5) element, face, pressure, shear 1, shear 2; "CF <slave>": (6,) total force and
    its moment about the origin}``. Node and element numbers as in the deck (1-based)."""
    out, key = {}, None
    for line in Path(path).read_text().splitlines():
        m = _BLOCK.match(line)
        if m:
            key = f"RF {m.group(2)}" if m.group(2) else (f"CF {m.group(3)}" if m.group(3) else "CSTR")
            out[key] = []  # a later increment replaces an earlier one
            continue
        if " time " in line:  # a block this reader does not know
            key = None
        try:
            nums = [float(v) for v in line.split()]
        except ValueError:  # a heading inside a block
            continue
        if key is None or not nums:
            continue
        if key.startswith("CF"):
            out[key], key = nums, None  # its first numbers: force and moment about the origin
        elif len(nums) == (4 if key.startswith("RF") else 5):  # not the totals line
            out[key].append(nums)
    return {k: np.array(v) for k, v in out.items()}


def read_frd(path: str | Path, block: str = "CONTACT") -> tuple[np.ndarray, np.ndarray]:
    """Node numbers (1-based) and values of the last nodal result ``block`` of a ccx .frd file
    (CONTACT: COPEN, CSLIP1, CSLIP2, CPRESS, CSHEAR1, CSHEAR2)."""
    ids, vals, inside = [], [], False
    for line in Path(path).read_text().splitlines():
        if line.startswith(" -4"):
            inside = line.split()[1] == block
            if inside:
                ids, vals = [], []
        elif inside and line.startswith(" -1"):
            # fixed columns: node number in 3-13, then 12-character values
            ids.append(int(line[3:13]))
            vals.append([float(line[k:k + 12]) for k in range(13, len(line) - 11, 12)])
        elif line.startswith(" -3"):
            inside = False
    return np.array(ids), np.array(vals)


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


def gear_deck(data, gear, *, torque: float | None = None, rotation: float | None = None,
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
    the mean rotation from the undeformed state, which the symmetric mounting leaves near zero). The transmitted torque is in the .dat file as the
    moment about the origin of pair 1 (CF) and as the moment of the CS rim reactions.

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
    from ..core.material import STEEL
    from ..gear.wave_generator import WaveGenerator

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
    n_gear = len(data.triangles)
    wg_el = np.arange(n_gear, len(tri))
    # the generator's material points go to the contour along its normal, keeping their depth
    wg = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m, gear.rim_thickness / 2.0)
    t = np.arctan2(wpts[:, 0], wpts[:, 1])
    nrm = np.stack([wg.a * np.sin(t), wg.b * np.cos(t)], axis=1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    depth = r_rim - np.hypot(wpts[:, 0], wpts[:, 1])
    target = wg.ellipse(t) - (wg.offset + depth)[:, None] * nrm
    names = data.group_names
    pick = lambda body, kinds: np.vstack([data.lines[data.line_group == g] for g, nm in enumerate(names)
                                          if nm.startswith(body + "_t") and nm.rsplit("_", 1)[1] in kinds])
    fs_rim_nodes = np.unique(rim)
    psi = np.degrees(np.arctan2(*data.points[fs_rim_nodes].T))
    near = lambda deg: int(fs_rim_nodes[np.argmin(np.abs((psi - deg + 180.0) % 360.0 - 180.0))])
    springs = [(near(0.0), 1, hold), (near(180.0), 1, hold), (near(90.0), 2, hold), (near(-90.0), 2, hold),
               (ref, 1, hold)]
    contacts = [Contact("FS_RIM_S", "WG_S", penalty_wg),
                Contact("FS_TEETH", "CS_TEETH", penalty_flank, friction=friction)]
    out = ("CS_RIM",)
    step2 = Step(nlgeom=True, add=(1,), increments=(0.05, 1.0, 1e-5, 0.2), print_sets=out)
    if torque is not None:
        step2.loads = [([ref], [[torque, 0.0]])]
    else:
        step2.dof_values = [(ref, 1, rotation)]
    return DeckSpec(
        nodes, tri,
        {"FS": (np.nonzero(data.body == 0)[0], mat), "CS": (np.nonzero(data.body == 1)[0], mat),
         "WG": (wg_el, mat)},
        plane=plane, thickness=thickness,
        surfaces={"FS_RIM_S": rim, "WG_S": wlines + n0, "FS_TEETH": pick("fs", ("right", "left", "tip")),
                  "CS_TEETH": pick("cs", ("right", "left", "tip", "root"))},
        node_sets={"FS_RIM": fs_rim_nodes, "CS_RIM": np.unique(data.group("cs_outer_rim")),
                   "WG_NODES": np.arange(n0, ref), "REF": [ref]},
        fixed={"CS_RIM": (1, 2), "REF": (2, 3)},
        contacts=contacts, springs=springs,
        equations=[mean_rotation_equation(nodes, rim, ref)],
        steps=[Step(nlgeom=True, remove=(1,), displacements=[(np.arange(n0, ref), target - wpts)],
                    increments=(0.1, 1.0, 1e-4, 0.25), print_sets=out),
               step2],
        heading=f"swg gear model: z_f {gear.z_f}, z_c {gear.z_c}, m {gear.m} mm, plane {plane}, "
                f"thickness {thickness} mm")
