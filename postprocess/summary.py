"""The FE summaries as typed records: one torque level of the sweep, one design's ``fea`` block.

:class:`DesignSummary` is the content of a design's ``summary.json`` (and of ``designs[NAME].fea``
in ``swg run --json``); :class:`LevelSummary` one entry of its ``sweep``. Every record has one
:meth:`~_Record.to_json`, generated from its fields in their order, and a tolerant
:meth:`~_Record.from_json` for summary.json files of older runs: a key a record lacks reads as
None (or the field's default), as the readers' ``.get`` calls did. Values are stored rounded by
the writer (postprocess.results): ``to_json`` writes them as they are.

A field marked optional (:func:`_optional`) is left out of the JSON while it is None: the figures
of a stage that did not run (no sweep, no submodels). Every other field is written, None as null.
Readers that need a key as data (a figure table, a study column) take it from :data:`DESIGN` or
:data:`LEVEL`, whose attributes are the field names: a misspelt name fails at import.
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field, fields
from types import SimpleNamespace
from typing import Any, Self


def _optional(nested: type | None = None, shape: str = "one") -> Any:
    """A field left out of the JSON while it is None (a stage that did not run)."""
    return field(default=None, metadata={"optional": True, "nested": nested, "shape": shape})


def _nested(cls: type, shape: str = "one") -> Any:
    """A field holding record(s) ``cls``: one, a ``list`` of them or a ``dict`` of them by name."""
    return field(metadata={"nested": cls, "shape": shape})


def _to_json(v: Any) -> Any:
    if isinstance(v, _Record):
        return v.to_json()
    if isinstance(v, list):
        return [_to_json(x) for x in v]
    if isinstance(v, dict):
        return {k: _to_json(x) for k, x in v.items()}
    return v


def _from_json(f, v: Any) -> Any:
    cls, shape = f.metadata.get("nested"), f.metadata.get("shape")
    if cls is None or v is None:
        return v
    if shape == "list":
        return [cls.from_json(x) for x in v]
    if shape == "dict":
        return {k: cls.from_json(x) for k, x in v.items()}
    return cls.from_json(v)


class _Record:
    """JSON of a dataclass record: its fields in order, optional ones left out while None."""

    def to_json(self) -> dict:
        """The record as the JSON object the pipeline writes (same keys, same order)."""
        return {f.name: _to_json(getattr(self, f.name)) for f in fields(self)
                if not (f.metadata.get("optional") and getattr(self, f.name) is None)}

    @classmethod
    def from_json(cls, d: dict) -> Self:
        """The record of a JSON object; a missing key reads as the field's default, else None."""
        kw = {}
        for f in fields(cls):
            if f.name in d:
                kw[f.name] = _from_json(f, d[f.name])
            else:
                kw[f.name] = None if f.default is MISSING else f.default
        return cls(**kw)


def key_names(cls: type) -> SimpleNamespace:
    """The field names of record ``cls`` as attributes (``key_names(C).x == "x"``); an unknown
    name raises AttributeError, so a table of keys built at import fails there."""
    return SimpleNamespace(**{f.name: f.name for f in fields(cls)})


def shared_fields(record: _Record, cls: type) -> dict[str, Any]:
    """The fields of ``record`` that record type ``cls`` has too, by name: the keywords that carry
    them over when a ``cls`` is built from it."""
    names = {f.name for f in fields(cls)}
    return {f.name: getattr(record, f.name) for f in fields(record) if f.name in names}


# -- locations and parts --------------------------------------------------------------------
@dataclass(kw_only=True)
class FlankLocation(_Record):
    """A point of the FS flanks: FS ``tooth``, ``side`` (``right``, ``left`` or ``tip``) and flank
    coordinate ``s_mm`` from the FS root (mm); for a band, its middle."""

    tooth: int
    side: str
    s_mm: float


@dataclass(kw_only=True)
class PeakLocation(FlankLocation):
    """Where the headline peak sits: the FS tooth, side and flank coordinate of
    :class:`FlankLocation` and the position ``x_mm``, ``y_mm`` in the undeformed model (mm)."""

    x_mm: float
    y_mm: float


@dataclass(kw_only=True)
class HertzLocation(FlankLocation):
    """The band of the largest Hertz peak: its middle (:class:`FlankLocation`), its Hertz
    half-width ``half_width_um`` (um) and the FE peak of that band ``fe_peak_mpa`` (MPa)."""

    half_width_um: float
    fe_peak_mpa: float


@dataclass(kw_only=True)
class BodyStress(_Record):
    """A body's largest element-node von Mises stress ``max_von_mises_mpa`` (MPa), where it is
    (``at_mm``: x, y in mm) and its ``region`` (``rim``, ``root fillet`` or ``flank``)."""

    max_von_mises_mpa: float
    at_mm: list[float]
    region: str


@dataclass(kw_only=True)
class LoadStep(_Record):
    """One load step of the solve.

    Attributes
    ----------
    kind : str
        What the step ramps (``torque_nm``).
    value : float
        The step's target, in the unit of ``kind`` (N m).
    newton_iterations, al_updates, krylov_directions : int
        Newton iterations, augmented-Lagrangian updates and Newton directions from Krylov
        iterations on an older factorisation.
    seconds : float
        Wall time of the step, s.
    torque_nm : float
        Reaction torque reached, N m.
    residual_floor : float
        A flat residual accepted below the loose tolerance (0 when none), N.
    """

    kind: str
    value: float
    newton_iterations: int
    al_updates: int
    seconds: float
    torque_nm: float
    residual_floor: float
    krylov_directions: int


@dataclass(kw_only=True)
class BandFigures(_Record):
    """The per-tooth figures of a set of contact bands (postprocess.contact.summary).

    Attributes
    ----------
    teeth_in_contact, two_band_teeth : int
        FS teeth with a band; teeth with two bands on one working flank.
    two_band_tooth_ids, tip_contact_teeth, edge_contact_teeth : list of int
        The two-band teeth; teeth touching on the tip land; teeth whose band reaches a flank end.
    peak_flank_pressure_mpa : float
        Largest peak of a band that is no edge or tip contact, MPa (0 without one).
    peak_flank_at : FlankLocation or None
    hertz_peak_mpa : float or None
        Largest Hertz peak of those bands, MPa.
    hertz_peak_at : HertzLocation or None
    load_share : dict of int to float
        Each tooth's share of the total contact force (fraction).
    """

    teeth_in_contact: int
    two_band_teeth: int
    two_band_tooth_ids: list[int]
    tip_contact_teeth: list[int]
    edge_contact_teeth: list[int]
    peak_flank_pressure_mpa: float
    peak_flank_at: FlankLocation | None = _nested(FlankLocation)
    hertz_peak_mpa: float | None
    hertz_peak_at: HertzLocation | None = _nested(HertzLocation)
    load_share: dict[int, float]


# -- the sweep ------------------------------------------------------------------------------
@dataclass(kw_only=True)
class LevelSummary(_Record):
    """The contact figures of one torque level of the sweep (no stresses, no files).

    Attributes
    ----------
    torque_nm : float
        Applied torque of the level, N m.
    peak_contact_pressure_mpa, peak_facet_pressure_mpa : float
        Largest Gauss-point and facet-averaged contact pressure, MPa.
    peak_flank_pressure_mpa, peak_flank_at, hertz_peak_mpa, hertz_peak_at
        As :class:`BandFigures` (MPa).
    teeth_in_contact, two_band_teeth : int
    edge_contact_teeth : list of int
    rotation_urad : float
        FS rotation, urad.
    cs_torque_nm, wave_generator_torque_nm, teeth_torque_nm : float, optional
        Torques carried by the fixed CS rim, the wave generator and the teeth, N m (absent when
        the solve kept no reactions).
    max_penetration_um : float
        Largest FS-CS penetration, um.
    newton_iterations : int
    """

    torque_nm: float
    peak_contact_pressure_mpa: float
    peak_facet_pressure_mpa: float
    peak_flank_pressure_mpa: float
    peak_flank_at: FlankLocation | None = _nested(FlankLocation)
    hertz_peak_mpa: float | None
    hertz_peak_at: HertzLocation | None = _nested(HertzLocation)
    teeth_in_contact: int | None
    two_band_teeth: int | None
    edge_contact_teeth: list[int] | None
    rotation_urad: float | None
    cs_torque_nm: float | None = _optional()
    wave_generator_torque_nm: float | None = _optional()
    teeth_torque_nm: float | None = _optional()
    max_penetration_um: float | None
    newton_iterations: int | None


# -- one design -----------------------------------------------------------------------------
@dataclass(kw_only=True)
class DesignSummary(_Record):
    """The FE figures of one solved design: summary.json, the ``fea`` block of ``swg run --json``.

    Attributes
    ----------
    peak_contact_pressure_mpa : float
        The headline peak contact pressure, MPa: the largest Gauss-point pressure, or with
        submodels the largest submodel peak.
    peak_contact_at : PeakLocation
    peak_facet_pressure_mpa : float
        Largest facet-averaged contact pressure, MPa.
    teeth_in_contact ... hertz_peak_at
        As :class:`BandFigures`.
    max_von_mises_mpa : float
        Largest element-node von Mises stress of both bodies, MPa.
    von_mises : dict of str to BodyStress
        Per body (``flexspline``, ``circular_spline``).
    root_max_principal_mpa : float
        Largest maximum principal stress in the FS root fillets, MPa.
    root_max_principal_at_mm : list of float
        Where, x and y in mm.
    teeth_carrying_load : int
        Teeth carrying 1 % of the contact force or more.
    applied_torque_nm, reaction_torque_nm, wave_generator_torque_nm, teeth_torque_nm : float
        The applied torque and those carried by the fixed CS rim, the wave generator and the
        teeth, N m.
    rotation_urad : float
        FS rotation, urad.
    max_penetration_um : float
        Largest FS-CS penetration, um.
    newton_iterations, krylov_directions : int
        Of the whole load.
    converged : bool
    dofs : int
        Degrees of freedom of the model.
    seconds : float
        Wall time of mesh (or its reuse), solve and evaluation, s.
    load_steps : list of LoadStep
    load_share : dict of int to float
        Each tooth's share of the total contact force (fraction; tooth ids are strings once read
        back from JSON).
    bands : list of dict
        The contact bands (postprocess.contact.Band.to_json).
    mounted_overlap_um : float, optional
        Largest FS-CS overlap after mounting, um.
    mounting_newton_iterations : int, optional
    preset : str, optional
        Mesh preset of the case.
    sweep : list of LevelSummary, optional
        The torque levels.
    torsional_curve_nm_arcmin : list of [float, float], optional
        (torque N m, FS rotation arcmin) per level.
    torsional_stiffness_nm_per_arcmin : float, optional
        Secant stiffness of the upper half of the torque, N m/arcmin.
    submodels : list of dict, optional
        One row per band resolved by a submodel (forces in N, peaks in MPa).
    warnings : list of str, optional
        Why the headline stayed the global model's.
    global_peak_contact_pressure_mpa : float, optional
        The global model's peak where the headline is a submodel's, MPa.
    peak_contact_source : str, optional
        ``submodel``, or ``global`` where a comparison put the global peak back.
    peak_contact_pressure_error_percent : float, optional
        Error of the submodel headline, %.
    peak_contact_pressure_band_error_percent : float, optional
        The headline band's own share of that error (the submodel's mesh and cut, a mirror
        stand-in's difference), without the global drive's, %.
    submodel_settings : dict, optional
        The case's submodel settings (fea.gear.submodel.SubmodelSettings).
    submodel_peak_contact_pressure_mpa : float, optional
        The submodel peak where a comparison put the global one back as the headline, MPa.
    """

    peak_contact_pressure_mpa: float
    peak_contact_at: PeakLocation = _nested(PeakLocation)
    peak_facet_pressure_mpa: float
    teeth_in_contact: int
    two_band_teeth: int
    two_band_tooth_ids: list[int]
    tip_contact_teeth: list[int]
    edge_contact_teeth: list[int]
    peak_flank_pressure_mpa: float
    peak_flank_at: FlankLocation | None = _nested(FlankLocation)
    hertz_peak_mpa: float | None
    hertz_peak_at: HertzLocation | None = _nested(HertzLocation)
    max_von_mises_mpa: float
    von_mises: dict[str, BodyStress] = _nested(BodyStress, "dict")
    root_max_principal_mpa: float
    root_max_principal_at_mm: list[float]
    teeth_carrying_load: int
    applied_torque_nm: float
    reaction_torque_nm: float
    wave_generator_torque_nm: float
    teeth_torque_nm: float
    rotation_urad: float
    max_penetration_um: float
    newton_iterations: int
    krylov_directions: int
    converged: bool
    dofs: int
    seconds: float
    load_steps: list[LoadStep] = _nested(LoadStep, "list")
    load_share: dict[int, float]
    bands: list[dict]
    mounted_overlap_um: float | None = _optional()
    mounting_newton_iterations: int | None = _optional()
    preset: str | None = _optional()
    sweep: list[LevelSummary] | None = _optional(LevelSummary, "list")
    torsional_curve_nm_arcmin: list[list[float]] | None = _optional()
    torsional_stiffness_nm_per_arcmin: float | None = _optional()
    submodels: list[dict] | None = _optional()
    warnings: list[str] | None = _optional()
    global_peak_contact_pressure_mpa: float | None = _optional()
    peak_contact_source: str | None = _optional()
    peak_contact_pressure_error_percent: float | None = _optional()
    peak_contact_pressure_band_error_percent: float | None = _optional()
    submodel_settings: dict | None = _optional()
    submodel_peak_contact_pressure_mpa: float | None = _optional()


DESIGN = key_names(DesignSummary)
LEVEL = key_names(LevelSummary)
