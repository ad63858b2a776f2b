"""Mesh data out of gmsh, into files, and back as a scikit-fem mesh with its tags.

:class:`MeshData` holds the mesh as plain arrays: nodes (only those of elements), 6-node
triangles with their body, 3-node boundary lines with their physical group. It is written as
``mesh.msh`` (by gmsh, format 4.1), ``mesh.vtu`` (meshio, one block per cell type, group and
body ids as cell data) and ``mesh.npz`` (the arrays; the fast way back in).

:class:`MeshData` is the one mesh type that leaves the meshing stage. Where fea solves, it turns
the arrays into scikit-fem by :func:`to_skfem`: a :class:`skfem.MeshTri2` whose ``boundaries``
hold every group's facet indices (matched by their end nodes) and whose ``subdomains`` hold the
bodies. scikit-fem's own ``from_meshio`` loses the line groups of a second-order gmsh mesh, so
:func:`read_msh` reads them back from meshio's ``line3`` cell sets into a :class:`MeshData`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import meshio
    from skfem import MeshTri2

BODIES = ("fs_body", "cs_body")


@dataclass
class MeshData:
    """A two-body P2 triangle mesh as arrays (coordinates in mm, gear-centred)."""

    points: np.ndarray      # (N, 2)
    triangles: np.ndarray   # (M, 6) node indices, gmsh/scikit-fem order: corners, then mid-edges
    body: np.ndarray        # (M,) 0 = FS, 1 = CS
    lines: np.ndarray       # (L, 3) node indices: two ends, then the middle
    line_group: np.ndarray  # (L,) index into group_names
    group_names: list[str]
    body_names: list[str] = field(default_factory=lambda: list(BODIES))  # names of body ids

    def group(self, name: str) -> np.ndarray:
        """Boundary lines (rows of ``lines``) of one physical group."""
        return self.lines[self.line_group == self.group_names.index(name)]

    def save_npz(self, path: str | Path) -> None:
        np.savez_compressed(path, points=self.points, triangles=self.triangles, body=self.body,
                            lines=self.lines, line_group=self.line_group,
                            group_names=np.array(self.group_names), body_names=np.array(self.body_names))

    @classmethod
    def load_npz(cls, path: str | Path) -> "MeshData":
        z = np.load(path)
        bodies = [str(s) for s in z["body_names"]] if "body_names" in z else list(BODIES)
        return cls(z["points"], z["triangles"], z["body"], z["lines"], z["line_group"],
                   [str(s) for s in z["group_names"]], bodies)


def extract(gmsh, bodies: tuple[str, ...] = BODIES) -> MeshData:
    """Arrays of the current gmsh mesh: elements of the physical groups only, nodes renumbered.

    ``bodies`` names the 2D physical groups, in the order of their body ids.
    """
    mesh = gmsh.model.mesh
    tri_nodes, tri_body = [], []
    names_2d = {}
    for dim, tag in gmsh.model.getPhysicalGroups(2):
        names_2d[gmsh.model.getPhysicalName(dim, tag)] = tag
    for b, name in enumerate(bodies):
        for ent in gmsh.model.getEntitiesForPhysicalGroup(2, names_2d[name]):
            types, _, nodes = mesh.getElements(2, ent)
            for ty, nd in zip(types, nodes):
                n = mesh.getElementProperties(int(ty))[3]
                arr = np.asarray(nd, dtype=np.int64).reshape(-1, n)
                tri_nodes.append(arr)
                tri_body.append(np.full(len(arr), b, dtype=np.int8))
    lines, groups, names = [], [], []
    for dim, tag in gmsh.model.getPhysicalGroups(1):
        names.append(gmsh.model.getPhysicalName(dim, tag))
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
            types, _, nodes = mesh.getElements(1, ent)
            for ty, nd in zip(types, nodes):
                n = mesh.getElementProperties(int(ty))[3]
                arr = np.asarray(nd, dtype=np.int64).reshape(-1, n)
                lines.append(arr)
                groups.append(np.full(len(arr), len(names) - 1, dtype=np.int32))
    tri = np.vstack(tri_nodes)
    lin = np.vstack(lines)
    node_tags, coords, _ = mesh.getNodes()
    used = np.unique(np.r_[tri.ravel(), lin.ravel()])
    index = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    index[node_tags] = np.arange(len(node_tags))
    xyz = coords.reshape(-1, 3)[index[used], :2]
    renumber = np.full(int(node_tags.max()) + 1, -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    return MeshData(xyz, renumber[tri], np.concatenate(tri_body), renumber[lin],
                    np.concatenate(groups), names, list(bodies))


def write_vtu(data: MeshData, path: str | Path) -> None:
    """VTU with the triangles (cell data ``body``) and boundary lines (cell data ``group``)."""
    import meshio

    m = meshio.Mesh(
        np.c_[data.points, np.zeros(len(data.points))],
        [("triangle6", data.triangles), ("line3", data.lines)],
        cell_data={"body": [data.body.astype(np.int32), np.full(len(data.lines), -1, np.int32)],
                   "group": [np.full(len(data.triangles), -1, np.int32), data.line_group.astype(np.int32)]},
    )
    m.write(path, file_format="vtu")


def _facet_index(mesh, ends: np.ndarray) -> np.ndarray:
    """Indices of the mesh facets with end nodes ``ends`` (L, 2); -1 where there is none."""
    f = np.sort(mesh.facets.T, axis=1)
    n = int(mesh.p.shape[1])
    key = f[:, 0].astype(np.int64) * n + f[:, 1]
    order = np.argsort(key)
    e = np.sort(ends, axis=1)
    q = e[:, 0].astype(np.int64) * n + e[:, 1]
    pos = np.searchsorted(key[order], q)
    pos = np.clip(pos, 0, len(key) - 1)
    hit = key[order][pos] == q
    return np.where(hit, order[pos], -1)


def to_skfem(data: MeshData) -> MeshTri2:
    """The scikit-fem ``MeshTri2`` of ``data`` with ``boundaries`` (every line group: facet
    indices) and ``subdomains`` (every body: element indices).

    Raises ValueError where a boundary line is no facet of the triangles.
    """
    from skfem import MeshTri2

    mesh = MeshTri2(data.points.T.copy(), data.triangles.T.copy())
    # MeshTri2 renumbers the vertices in the order of np.unique(t[:3]) (high-order input):
    # map the line ends the same way (by index, never by coordinates: bodies may touch)
    uniq = np.unique(data.triangles[:, :3])
    ends = np.searchsorted(uniq, data.lines[:, :2])
    if not np.array_equal(uniq[np.clip(ends, 0, len(uniq) - 1)], data.lines[:, :2]) or not np.array_equal(
            mesh.p[:, ends.ravel()].T, data.points[data.lines[:, :2].ravel()]):
        raise ValueError("boundary line ends are not mesh vertices")
    facets = _facet_index(mesh, ends.reshape(-1, 2))
    if (facets < 0).any():
        raise ValueError(f"{int((facets < 0).sum())} boundary lines match no mesh facet")
    boundaries = {name: np.sort(facets[data.line_group == g]).astype(np.int64)
                  for g, name in enumerate(data.group_names)}
    subdomains = {name: np.nonzero(data.body == b)[0] for b, name in enumerate(data.body_names)}
    return mesh.with_boundaries(boundaries).with_subdomains(subdomains)


def read_msh(path: str | Path) -> MeshData:
    """Load ``mesh.msh`` through meshio, with its line groups.

    Slow: meshio keeps one cell block per curve and one entry per block in every group. The FEA
    reads ``mesh.npz`` instead (:meth:`MeshData.load_npz`).
    """
    import meshio

    return from_meshio(meshio.read(path))


def from_meshio(m: meshio.Mesh) -> MeshData:
    """The arrays of a meshio mesh of a gmsh ``mesh.msh`` (its ``cell_sets`` hold the groups)."""
    sets = m.cell_sets

    def gather(names: list[str], cell_type: str, dtype) -> tuple[np.ndarray, np.ndarray]:
        """Cells of ``cell_type`` of each named set, and the index of the set of every cell."""
        blocks = [i for i, c in enumerate(m.cells) if c.type == cell_type]
        cells, owner = [], []
        for k, name in enumerate(names):
            for i in blocks:
                idx = sets[name][i]
                if idx is not None and len(idx):
                    cells.append(m.cells[i].data[idx])
                    owner.append(np.full(len(idx), k, dtype))
        return np.vstack(cells), np.concatenate(owner)

    tris, body = gather(list(BODIES), "triangle6", np.int8)
    names = [k for k in sets if k not in BODIES and k != "gmsh:bounding_entities"]
    lines, groups = gather(names, "line3", np.int32)
    return MeshData(m.points[:, :2].copy(), tris, body, lines, groups, names)
