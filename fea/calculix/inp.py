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

:func:`write_inp` writes a :class:`DeckSpec`; :func:`ccw_triangles`, :func:`line_faces` and
:func:`mean_rotation_equation` turn swg's arrays into what the deck needs. The gear model's spec
is :func:`fea.calculix.gear_deck.gear_deck`; :mod:`fea.calculix.readers` reads back what the
decks ask ccx to write.
"""

from __future__ import annotations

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
