"""Off-screen picture of a sector of a solved gear: von Mises in both bodies, contact pressure.

The input is a design's ``result.vtu`` (postprocess.results.write_vtu): ``triangle6`` cells of
both bodies with point data ``displacement`` (mm) and ``von_mises`` (MPa), and ``line3`` cells
on the FS flanks with cell data ``contact_pressure`` (MPa). The sector is cropped from the
mesh first (cells whose centroid lies within the angle window), then displaced and drawn, so
that a paper-preset result (560k triangles) costs no more than its sector to draw.

Every picture and :func:`sector_ranges` first check that this machine can render off screen
(:func:`postprocess.offscreen.check_offscreen`), so that a failure is one :class:`RuntimeError`
sentence that the report can print instead of the picture.

Angles are measured from the wave generator's major axis +y, ``degrees(arctan2(x, y))``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from common.files import atomic_target

from .offscreen import check_offscreen

LIFT_MM = 0.05  # contact facets drawn this far above the triangles (z, towards the camera)
PRESSURE_CMAP = "autumn_r"  # yellow (low) to red (high): stands out from the von Mises viridis
# the pressure scale is logarithmic over this ratio below the largest facet pressure: the facet
# means of one picture's loaded teeth differ by a decade and more, and on a linear scale all but
# the heaviest showed its bottom colour
PRESSURE_SPAN = 100.0
# picture fractions: the sector lies above the colour bars (bottom), below the title (top),
# clear of the sides
FRAME = (0.14, 0.93, 0.02)
# VTK cell type ids (vtkCellType.h)
QUADRATIC_EDGE, QUADRATIC_TRIANGLE = 21, 22
# von Mises colour top: this percentile of the sector's nodal values, so that the one singular
# node at a tip-edge contact does not darken every ordinary stress (the nodes crowd at the
# flanks, so the percentile is taken where the stresses of interest are)
VM_PERCENTILE = 99.5

# -- sector --------------------------------------------------------------------------------
def angle_from_major_deg(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Angle (deg, in (-180, 180]) of the points (x, y) from the major axis +y, positive towards +x."""
    return np.degrees(np.arctan2(x, y))


def _in_window(angle_deg: np.ndarray, centre_deg: float, half_width_deg: float) -> np.ndarray:
    # the difference is wrapped into [-180, 180) so a window across +-180 deg works
    return np.abs((angle_deg - centre_deg + 180.0) % 360.0 - 180.0) <= half_width_deg


def crop_sector(mesh, centre_deg: float = 0.0, half_width_deg: float = 12.0):
    """Cells of ``mesh`` whose centroid lies within ``half_width_deg`` of ``centre_deg``.

    Parameters
    ----------
    mesh : pyvista.UnstructuredGrid
        A result mesh (coordinates in mm, undeformed).
    centre_deg, half_width_deg : float
        Sector centre and half-width (deg), angles from the major axis +y.

    Returns
    -------
    pyvista.UnstructuredGrid
        The kept cells with their point and cell data (empty when none is in the window).
    """
    c = mesh.cell_centers().points
    keep = np.nonzero(_in_window(angle_from_major_deg(c[:, 0], c[:, 1]), centre_deg, half_width_deg))[0]
    return mesh.extract_cells(keep)


def _read_sector(vtu: Path, centre_deg: float, half_width_deg: float):
    import pyvista as pv

    full = pv.read(Path(vtu))
    sector = crop_sector(full, centre_deg, half_width_deg)
    del full  # only the sector is kept: the paper-preset mesh is ten times its size
    if sector.n_cells == 0:
        raise ValueError(f"{vtu}: no cell within {half_width_deg:g} deg of {centre_deg:g} deg")
    return sector


def _split(sector):
    """(triangles, flank facets) of a cropped result mesh."""
    tri = sector.extract_cells(np.nonzero(sector.celltypes == QUADRATIC_TRIANGLE)[0])
    lines = sector.extract_cells(np.nonzero(sector.celltypes == QUADRATIC_EDGE)[0])
    return tri, lines


def _ranges(tri, lines) -> tuple[tuple[float, float], tuple[float, float]]:
    """(von Mises, contact pressure) colour limits (MPa) of one sector's triangles and facets."""
    vm = np.asarray(tri.point_data["von_mises"]) if tri.n_points else np.zeros(0)
    vm = vm[np.isfinite(vm)]
    p = np.asarray(lines.cell_data["contact_pressure"]) if lines.n_cells else np.zeros(0)
    p = p[np.isfinite(p)]
    vm_hi = float(np.percentile(vm, VM_PERCENTILE)) if vm.size else 1.0
    p_hi = float(p.max()) if p.size else 0.0
    return (0.0, max(vm_hi, 1e-6)), _pressure_clim(p_hi)


def _pressure_clim(p_hi: float) -> tuple[float, float]:
    """The logarithmic pressure scale's limits (MPa) up to the largest facet pressure ``p_hi``."""
    hi = max(p_hi, 1e-6)
    return hi / PRESSURE_SPAN, hi


def sector_ranges(vtus: list[str | os.PathLike], *, centre_deg: float = 0.0, half_width_deg: float = 12.0
                  ) -> tuple[tuple[float, float], tuple[float, float]]:
    """Common colour limits of the same sector of several results, for one scale in all pictures.

    Parameters
    ----------
    vtus : list of path-like
        ``result.vtu`` files.
    centre_deg, half_width_deg : float
        Sector (deg from the major axis), as in :func:`render_sector`.

    Returns
    -------
    (vm_clim, p_clim) : tuple of (float, float)
        von Mises limits (MPa): 0 to the largest over the files of the sector's 99.5th
        percentile of nodal values (a tip-edge contact puts one singular node far above the
        rest); contact pressure limits (MPa) of a logarithmic scale: :data:`PRESSURE_SPAN`
        below the largest facet pressure in the sectors, to it.

    Raises
    ------
    RuntimeError
        When this machine cannot render off screen (checked first: the limits would serve no
        picture, and the files are not read).
    """
    check_offscreen()
    vm_hi, p_hi = 0.0, 0.0
    for vtu in vtus:
        (_, v), (_, p) = _ranges(*_split(_read_sector(Path(vtu), centre_deg, half_width_deg)))
        vm_hi, p_hi = max(vm_hi, v), max(p_hi, p)
    return (0.0, max(vm_hi, 1e-6)), _pressure_clim(p_hi)


def _facet_polylines(lines, points: np.ndarray):
    """Flank facets (line3: end, end, middle) as 3-point polylines on ``points``, with their
    pressure (MPa), lifted by ``LIFT_MM`` towards the camera so the triangles do not hide them."""
    import pyvista as pv

    conn = np.asarray(lines.cell_connectivity).reshape(-1, 3)
    cells = np.c_[np.full(len(conn), 3), conn[:, 0], conn[:, 2], conn[:, 1]]
    poly = pv.PolyData(points + np.array([0.0, 0.0, LIFT_MM]), lines=cells.ravel())
    poly.cell_data["contact_pressure"] = np.nan_to_num(np.asarray(lines.cell_data["contact_pressure"]))
    return poly


def _loaded_midpoints(facets):
    """Middle nodes of the loaded facets as points carrying the facet pressure (MPa).

    A loaded facet of the paper preset is a few um long, one or two pixels of a sector
    picture: a dot of fixed screen size at its middle keeps every loaded facet visible.
    """
    import pyvista as pv

    p = np.asarray(facets.cell_data["contact_pressure"])
    conn = np.asarray(facets.lines).reshape(-1, 4)  # 3, end, middle, end
    on = np.nonzero(p > 0)[0]
    on = on[np.argsort(p[on], kind="stable")]  # the largest pressure of a band drawn last, on top
    dots = pv.PolyData(np.asarray(facets.points)[conn[on, 2]] + np.array([0.0, 0.0, LIFT_MM]))
    dots.point_data["contact_pressure"] = p[on]
    return dots


def _camera(plotter, points: np.ndarray, centre_deg: float, aspect: float) -> None:
    """Orthographic view down -z, the sector's radial direction up, fitted to ``points``.

    The picture is ``aspect`` (width / height); the sector is fitted into the band between
    the colour bars at the bottom and the title at the top (``FRAME``).
    """
    bottom, top, side = FRAME
    c = np.radians(centre_deg)
    up = np.array([np.sin(c), np.cos(c), 0.0])  # radial at the centre: the rim lies horizontal
    right = np.array([np.cos(c), -np.sin(c), 0.0])  # increasing angle to the right
    u, v = points @ right, points @ up
    half_h, half_w = 0.5 * np.ptp(v), 0.5 * np.ptp(u)
    # parallel scale = half the picture height in mm
    scale = max(half_h / (top - bottom), half_w / (aspect * (1.0 - 2.0 * side)), 1e-3)
    mid = 0.5 * (u.min() + u.max()) * right + 0.5 * (v.min() + v.max()) * up
    focal = mid - (0.5 * (bottom + top) - 0.5) * 2.0 * scale * up
    cam = plotter.camera
    cam.SetParallelProjection(True)
    cam.SetFocalPoint(*focal)
    cam.SetPosition(*(focal + np.array([0.0, 0.0, 100.0])))
    cam.SetViewUp(*up)
    cam.SetParallelScale(scale)
    plotter.renderer.ResetCameraClippingRange()


def _warp(part, exaggeration: float) -> np.ndarray:
    """Point shifts (mm) of the drawn shape: true mounting plus the magnified load part."""
    u = np.asarray(part.point_data["displacement"])
    if "load_displacement" in part.point_data:
        return u + (exaggeration - 1.0) * np.asarray(part.point_data["load_displacement"])
    return exaggeration * u


def render_sector(vtu: str | os.PathLike, path: str | os.PathLike, *, centre_deg: float = 0.0,
                  half_width_deg: float = 12.0, exaggeration: float = 1.0,
                  clim: tuple[float, float] | None = None, pressure_clim: tuple[float, float] | None = None,
                  title: str | None = None, window_size: tuple[int, int] = (1600, 1000)) -> Path:
    """PNG of a sector of a solved gear: both bodies by von Mises, flank facets by contact pressure.

    Parameters
    ----------
    vtu : path-like
        A design's ``result.vtu``.
    path : path-like
        PNG file to write (atomically).
    centre_deg, half_width_deg : float
        Sector: cells whose centroid lies within ``half_width_deg`` of ``centre_deg`` (deg from
        the major axis +y, positive towards +x).
    exaggeration : float
        Factor on the displacement the torque added to the mounted state (point data
        ``load_displacement``): the mounting on the wave generator (about a module, 0.27 mm, at
        the major axis) is drawn true, so the teeth stay in mesh, and only the load's
        deformation is magnified (the FS turns and the teeth overlap the CS by the factor
        times their elastic approach). Without that field (older files) the factor applies to
        the whole displacement, where anything but 1 throws the flexspline off its generator.
    clim, pressure_clim : (float, float), optional
        Colour limits (MPa) of von Mises and of contact pressure (a logarithmic scale, its lower limit
        above 0); by default this sector's own
        (:func:`sector_ranges`). Pass common ones to compare designs.
    title : str, optional
        Picture title; by default the file's folder name and the sector.
    window_size : (int, int)
        Picture size (pixels).

    Returns
    -------
    Path

    Raises
    ------
    RuntimeError
        When this machine cannot render off screen (one sentence, see :func:`check_offscreen`).
    ValueError
        When the sector holds no cell.
    """
    check_offscreen()
    vtu, path = Path(vtu), Path(path)
    tri, lines = _split(_read_sector(vtu, centre_deg, half_width_deg))
    vm_clim, p_clim = _ranges(tri, lines)
    clim, pressure_clim = clim or vm_clim, pressure_clim or p_clim
    for part in (tri, lines):
        part.points = part.points + _warp(part, exaggeration)
    facets = _facet_polylines(lines, np.asarray(lines.points)) if lines.n_cells else None
    label = title or (f"{vtu.parent.name}: sector {centre_deg:.1f} +- {half_width_deg:.1f} deg from the "
                      f"major axis, deformation under load x {exaggeration:g}")
    img = _picture(tri, lines, facets, clim, pressure_clim, label, centre_deg, window_size)
    if img is None or np.ptp(img) == 0:
        raise RuntimeError(f"VTK rendered a blank picture of {vtu}.")
    _write_png(img, path)
    return path


def _picture(tri, lines, facets, clim: tuple[float, float], pressure_clim: tuple[float, float], label: str,
             centre_deg: float, window_size: tuple[int, int]) -> np.ndarray | None:
    """The screenshot (rows, columns, RGB) of the warped sector: triangles by von Mises (``clim``,
    MPa), flank ``facets`` by contact pressure (``pressure_clim``, MPa), colour bars and title."""
    import pyvista as pv

    font = window_size[1] / 1000.0  # font sizes are in pixels: scale them with the picture
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    try:
        plotter.set_background("white")
        bar = {"color": "black", "vertical": False, "width": 0.36, "height": 0.06, "position_y": 0.03,
               "fmt": "%.0f", "title_font_size": round(18 * font), "label_font_size": round(15 * font),
               "n_labels": 5}
        # lighting off: a flat picture whose colours are the colour bars' own
        plotter.add_mesh(tri, scalars="von_mises", cmap="viridis", clim=clim, lighting=False,
                         scalar_bar_args={**bar, "title": "von Mises (MPa), nodal average", "position_x": 0.06})
        if facets is not None:
            _add_facets(plotter, facets, pressure_clim, bar)
        plotter.add_text(label, position="upper_edge", font_size=max(round(12 * font), 6), color="black")
        for actor in plotter.scalar_bars.values():
            actor.SetTextPositionToPrecedeScalarBar()  # numbers and title below the bar, clear of the picture
        _camera(plotter, np.asarray(tri.points if tri.n_points else lines.points), centre_deg,
                window_size[0] / window_size[1])
        return plotter.screenshot(return_img=True)
    finally:
        plotter.close()


def _add_facets(plotter, facets, pressure_clim: tuple[float, float], bar: dict) -> None:
    """Open facets as a thin grey outline of the FS flanks; loaded ones as thick lines and dots
    coloured by contact pressure on a logarithmic scale (``pressure_clim``, MPa)."""
    p = facets.cell_data["contact_pressure"]
    idle = facets.extract_cells(np.nonzero(p <= 0)[0])
    if idle.n_cells:
        plotter.add_mesh(idle, color=(0.55, 0.55, 0.55), line_width=1.0, lighting=False)
    loaded = facets.extract_cells(np.nonzero(p > 0)[0])
    if loaded.n_cells:
        plotter.add_mesh(loaded, scalars="contact_pressure", cmap=PRESSURE_CMAP, clim=pressure_clim,
                         log_scale=True, line_width=8.0, lighting=False,
                         scalar_bar_args={**bar, "title": "contact pressure (MPa, log scale), facet mean",
                                          "position_x": 0.58, "fmt": "%.3g"})
        plotter.add_mesh(_loaded_midpoints(facets), scalars="contact_pressure", cmap=PRESSURE_CMAP,
                         clim=pressure_clim, log_scale=True, point_size=12.0, lighting=False,
                         show_scalar_bar=False)


def _write_png(img: np.ndarray, path: Path) -> None:
    """Write the screenshot ``img`` as a PNG at ``path``, atomically."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_target(path) as tmp:
        Image.fromarray(img).save(tmp, format="PNG")
