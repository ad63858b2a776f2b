"""The JSON contract of the typed FE summaries (postprocess.summary): keys, order, omissions."""

import json

import pytest

from postprocess.summary import DESIGN, LEVEL, DesignSummary, LevelSummary, PeakLocation

LEVEL_JSON = {"torque_nm": 1.0, "peak_contact_pressure_mpa": 404.393, "peak_facet_pressure_mpa": 72.949,
              "peak_flank_pressure_mpa": 404.393, "peak_flank_at": {"tooth": 24, "side": "left", "s_mm": 0.68956},
              "hertz_peak_mpa": 551.128,
              "hertz_peak_at": {"tooth": 24, "side": "left", "s_mm": 0.68956, "half_width_um": 4.645,
                                "fe_peak_mpa": 404.393},
              "teeth_in_contact": 6, "two_band_teeth": 0, "edge_contact_teeth": [], "rotation_urad": 137.916,
              "cs_torque_nm": 1.03277, "wave_generator_torque_nm": -0.03343, "teeth_torque_nm": 1.03277,
              "max_penetration_um": 0.01652, "newton_iterations": 12}

DESIGN_JSON = {
    "peak_contact_pressure_mpa": 587.95,
    "peak_contact_at": {"tooth": 24, "side": "left", "s_mm": 0.7, "x_mm": 1.0, "y_mm": 14.0},
    "peak_facet_pressure_mpa": 106.062, "teeth_in_contact": 10, "two_band_teeth": 0, "two_band_tooth_ids": [],
    "tip_contact_teeth": [], "edge_contact_teeth": [3], "peak_flank_pressure_mpa": 587.95,
    "peak_flank_at": {"tooth": 24, "side": "left", "s_mm": 0.7}, "hertz_peak_mpa": None, "hertz_peak_at": None,
    "max_von_mises_mpa": 614.219,
    "von_mises": {"flexspline": {"max_von_mises_mpa": 614.219, "at_mm": [0.58, -14.6], "region": "root fillet"}},
    "root_max_principal_mpa": 627.315, "root_max_principal_at_mm": [0.5, -14.6], "teeth_carrying_load": 10,
    "applied_torque_nm": 2.0, "reaction_torque_nm": 2.06575, "wave_generator_torque_nm": -0.06701,
    "teeth_torque_nm": 2.06574, "rotation_urad": 198.0409, "max_penetration_um": 0.01283, "newton_iterations": 25,
    "krylov_directions": 13, "converged": True, "dofs": 123092, "seconds": 42.92,
    "load_steps": [{"kind": "torque_nm", "value": 1.0, "newton_iterations": 12, "al_updates": 1, "seconds": 11.5,
                    "torque_nm": 1.0, "residual_floor": 0.0, "krylov_directions": 6}],
    "load_share": {"24": 0.5, "25": 0.5}, "bands": [],
    "mounted_overlap_um": -0.0, "mounting_newton_iterations": 8, "preset": "quick", "sweep": [LEVEL_JSON],
    "torsional_curve_nm_arcmin": [[1.0, 0.474]]}


def test_summaries_read_and_write_back_the_same_json():
    # same keys, same order, same values: the dump is byte-identical
    for cls, d in ((LevelSummary, LEVEL_JSON), (DesignSummary, DESIGN_JSON)):
        s = cls.from_json(d)
        assert json.dumps(s.to_json(), indent=2) == json.dumps(d, indent=2)
    s = DesignSummary.from_json(DESIGN_JSON)
    assert isinstance(s.peak_contact_at, PeakLocation) and s.sweep[0].hertz_peak_at.half_width_um == 4.645
    assert s.von_mises["flexspline"].region == "root fillet"


def test_optional_figures_are_left_out_while_none_and_others_written_as_null():
    d = DesignSummary.from_json(DESIGN_JSON).to_json()
    assert "torsional_stiffness_nm_per_arcmin" not in d and "submodels" not in d
    assert d["hertz_peak_mpa"] is None and d["hertz_peak_at"] is None
    level = {k: v for k, v in LEVEL_JSON.items() if not k.endswith("_torque_nm") or k == "torque_nm"}
    assert LevelSummary.from_json(level).to_json() == level


def test_an_older_record_reads_with_its_missing_figures_as_none():
    s = DesignSummary.from_json({"peak_contact_pressure_mpa": 800.0})
    assert s.peak_contact_pressure_mpa == 800.0 and s.hertz_peak_mpa is None and s.sweep is None
    assert LevelSummary.from_json({"torque_nm": 2.0}).teeth_in_contact is None


def test_key_names_are_the_fields_and_a_misspelt_one_fails():
    assert DESIGN.peak_contact_pressure_mpa == "peak_contact_pressure_mpa" and LEVEL.torque_nm == "torque_nm"
    with pytest.raises(AttributeError):
        DESIGN.peak_contact_presure_mpa
