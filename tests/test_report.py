"""The HTML report: self-contained, the comparison table's numbers, escaping, missing pictures, atomic."""

import base64
import re
import struct
import zlib

import pytest

from postprocess.compare import compare
from postprocess.report import write_report

# The paper's figures, as cases/paper.toml's [paper] table parses them.
PAPER = {
    "stress_reduction_percent": 24.36, "teeth_in_mesh_increase_percent": 15.8,
    "traditional": {"primary_intervals_deg": [[9.561, 49.589]], "secondary_intervals_deg": [],
                    "active_angle_deg": 40.0, "teeth_in_mesh_sector": 19, "teeth_in_mesh_full": 76,
                    "teeth_engaged_percent": 47.5, "peak_contact_pressure_mpa": 141.82},
    "conjugate": {"primary_intervals_deg": [[9.561, 49.589]], "secondary_intervals_deg": [[1.146, 8.365]],
                  "active_angle_deg": 47.6, "teeth_in_mesh_sector": 22, "teeth_in_mesh_full": 88,
                  "teeth_engaged_percent": 55.0, "peak_contact_pressure_mpa": 107.27},
}


def _fea(peak, flank, teeth, two_band, edge, dofs, iters, seconds, reaction, vm):
    # the fields of a summary.json the report reads (values from the paper preset's solves)
    return {"peak_contact_pressure_mpa": peak, "peak_flank_pressure_mpa": flank, "teeth_in_contact": teeth,
            "two_band_teeth": two_band, "two_band_tooth_ids": [], "edge_contact_teeth": edge,
            "peak_contact_at": {"tooth": edge[-1], "side": "left", "s_mm": 0.42361},
            "max_von_mises_mpa": vm, "von_mises": {"flexspline": {"max_von_mises_mpa": vm, "region": "flank"}},
            "applied_torque_nm": 22.0, "reaction_torque_nm": reaction, "max_penetration_um": 0.04218,
            "newton_iterations": iters, "converged": True, "dofs": dofs, "seconds": seconds, "preset": "paper"}


def _planar(primary, secondary, active, sector, full):
    return {"meshing_intervals_deg": primary + secondary, "active_angle_deg": active,
            "intervals_by_pairing_deg": {"primary": primary}, "secondary_intervals_deg": secondary,
            "teeth_in_mesh_sector": sector, "teeth_in_mesh_full": full, "double_point_phi1_deg": [],
            "reentry_count": 0, "reentry_flank_mm": [], "min_clearance_um": 0.1, "min_clearance_phi1_deg": 38.962}


def _run(names=("traditional", "conjugate"), with_paper=True):
    designs = {
        names[0]: {"planar": _planar([[9.547, 49.795]], [], 40.248, 20, 80),
                   "mesh": {"nodes": 1170464, "elements": 562034, "element_type": "triangle6"},
                   "fea": _fea(3877.291, 2784.695, 42, 0, [1, 58, 81, 138], 2340928, 49, 2576.03, 22.24315, 3082.045),
                   "sweep": [{"torque_nm": 5.5, "peak_contact_pressure_mpa": 2000.0, "peak_flank_pressure_mpa": 1500.0,
                              "teeth_in_contact": 30, "two_band_teeth": 0},
                             {"torque_nm": 22.0, "peak_contact_pressure_mpa": 3877.291,
                              "peak_flank_pressure_mpa": 2784.695, "teeth_in_contact": 42, "two_band_teeth": 0}]},
        names[1]: {"planar": _planar([[10.972, 49.795]], [[0.0, 9.588]], 49.795, 23, 90),
                   "fea": _fea(3673.196, 1300.117, 40, 6, [58, 138], 1996800, 57, 2341.87, 22.2426, 2942.238),
                   "sweep": [{"torque_nm": 5.5, "peak_contact_pressure_mpa": 1500.0, "peak_flank_pressure_mpa": 750.0,
                              "teeth_in_contact": 28, "two_band_teeth": 4},
                             {"torque_nm": 22.0, "peak_contact_pressure_mpa": 3673.196,
                              "peak_flank_pressure_mpa": 1300.117, "teeth_in_contact": 40, "two_band_teeth": 6}]},
    }
    run = {"case": "paper", "preset": "paper", "date": "2026-12-12", "designs": designs,
           "stress_reduction_percent": 100 * (3877.291 - 3673.196) / 3877.291}
    if with_paper:
        paper = {k: v for k, v in PAPER.items() if not isinstance(v, dict)}
        paper.update({n: PAPER[m] for n, m in zip(names, ("traditional", "conjugate"))})
        run["paper"] = compare({n: {k: d[k] for k in ("planar", "fea")} for n, d in designs.items()}, paper, z_f=160)
    return run


def _png(path, rgb=(200, 30, 30)):
    """A 2x2 RGB PNG, written by hand (no plotting library needed)."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    raw = b"".join(b"\x00" + bytes(rgb) * 2 for _ in range(2))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 2, 2, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    path.write_bytes(png)
    return path


@pytest.fixture()
def images(tmp_path):
    return {"contact_map": _png(tmp_path / "contact_map.png"),
            "load_share": (_png(tmp_path / "load_share.png", (0, 0, 255)), "Load share per tooth, 22 N m"),
            "sector_traditional": None,
            "render_conjugate": (None, "pyvista: no <display>"),
            "tooth_pairs_conjugate": tmp_path / "gone" / "tooth_pairs.png"}


def _cells(html_text, first):
    """The text of the cells of the table row whose first cell is ``first``."""
    for row in re.findall(r"<tr[^>]*>(.*?)</tr>", html_text, re.DOTALL):
        cells = re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, re.DOTALL)
        if cells and cells[0] == first:
            return cells[1:]
    raise AssertionError(f"no row {first!r}")


def test_report_is_self_contained_and_embeds_the_images(tmp_path, images):
    out = write_report(_run(), images, tmp_path / "report.html")
    text = out.read_text(encoding="utf-8")
    assert 'src="http' not in text and "<link" not in text and "<script" not in text and "href=" not in text
    assert "@import" not in text and "url(" not in text
    assert text.count("data:image/png;base64,") == 2
    assert base64.b64encode((tmp_path / "load_share.png").read_bytes()).decode() in text
    assert "<figcaption>Load share per tooth, 22 N m</figcaption>" in text
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")


def test_missing_images_say_why(tmp_path, images):
    text = write_report(_run(), images, tmp_path / "r.html").read_text(encoding="utf-8")
    assert "sector traditional: not available: not produced in this run" in text
    assert "tooth pairs conjugate: not available: no file tooth_pairs.png" in text
    assert "render conjugate: not available: pyvista: no &lt;display&gt;" in text


def test_the_comparison_table_has_the_numbers(tmp_path, images):
    text = write_report(_run(), images, tmp_path / "r.html").read_text(encoding="utf-8")
    assert _cells(text, "peak contact pressure (MPa)") == [
        "3877.29", "141.82", "+3735.47 (+2634.0 %)", "3673.20", "107.27", "+3565.93 (+3324.3 %)"]
    # 100 (3877.291 - 3673.196) / 3877.291 = 5.264 % against the paper's 24.36 %
    assert _cells(text, "peak contact stress reduction vs traditional (%)") == [
        "baseline", "baseline", "", "5.26", "24.36", "-19.10"]
    assert _cells(text, "primary meshing interval (deg)") == [
        "9.547–49.795", "9.561–49.589", "-0.014 / +0.206", "10.972–49.795", "9.561–49.589", "+1.411 / +0.206"]
    assert _cells(text, "teeth in mesh, 90 deg sector") == ["20", "19", "+1 (+5.3 %)", "23", "22", "+1 (+4.5 %)"]
    # swg's own rows are in italics (class "swg"), their label without the ", swg only" of the JSON
    flank = _cells(text, "peak contact pressure away from tip-edge contacts (MPa)")
    assert flank == ["2784.70", "", "", "1300.12", "", ""]
    assert "5.26 % below the traditional design" in text and "the paper reports 24.36 %" in text
    # the stress reductions close the table: the paper's, then swg's away from edges and of the
    # bands' Hertz peaks
    table = text[text.index("<h2>Computed against the paper"):text.index("</table>")]
    rows = re.findall(r"<tr[^>]*><td class=\"f\">(.*?)</td>", table)
    assert rows[-3].startswith("peak contact stress reduction")
    assert rows[-1].startswith("reduction of the bands&#x27; Hertz peak")


def test_sections_come_in_order_and_the_sweep_has_its_reductions(tmp_path, images):
    notes = ["loads & face width are not in the paper"]
    text = write_report(_run(), images, tmp_path / "r.html", notes=notes).read_text(encoding="utf-8")
    marks = ["<h1>swg: case paper, preset paper, 2026-12-12</h1>", "<h2>Computed against the paper",
             "<h2>Contact pattern", "<h2>Load share", "<h2>Sector renders", "<h2>Planar analysis", "<h2>Torque sweep",
             "<h2>Details per design", "<h2>Notes"]
    at = [text.index(m) for m in marks]
    assert at == sorted(at)
    # 5.5 N m: 100 (2000 - 1500) / 2000 = 25 %, away from edges 100 (1500 - 750) / 1500 = 50 %
    assert _cells(text, "5.500") == ["2000.00", "1500.00", "30", "0", "1500.00", "750.00", "28", "4", "25.00", "50.00"]
    assert _cells(text, "22.000")[-2:] == ["5.26", "53.31"]
    assert "<li>loads &amp; face width are not in the paper</li>" in text
    assert _cells(text, "degrees of freedom") == ["2340928"]
    assert _cells(text, "reaction torque (N m)") == ["22.243 (applied 22.000, +1.11 %)"]
    assert _cells(text, "edge-contact teeth (tip corner)") == ["1, 58, 81, 138"]


def test_text_is_escaped(tmp_path):
    run = _run(names=("trad<i>", "conjugate"))
    run["case"] = "a&b"
    path = write_report(run, {"contact_map": None}, tmp_path / "r.html", notes=["<script>x</script>"])
    text = path.read_text(encoding="utf-8")
    assert "trad&lt;i&gt;" in text and "<i>" not in text
    assert "<script>" not in text and "&lt;script&gt;" in text
    assert "case a&amp;b" in text


def test_a_run_without_the_paper_object_still_reports(tmp_path):
    run = _run(with_paper=False)
    text = write_report(run, {}, tmp_path / "r.html").read_text(encoding="utf-8")
    assert _cells(text, "peak contact pressure (MPa)") == ["3877.29", "", "", "3673.20", "", ""]
    assert "5.26 % below" in text


def test_a_failure_leaves_the_earlier_report_untouched(tmp_path, images):
    path = write_report(_run(), images, tmp_path / "report.html")
    before = path.read_bytes()
    bad = tmp_path / "not_an_image.png"
    bad.mkdir()  # exists, but cannot be read
    with pytest.raises(OSError):
        write_report(_run(), {**images, "load_share": bad}, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
