"""The malformed inputs of issue 25, each with the field its error must name (shared by
tests/test_bad_input.py and the fuzz test).

Each entry: (label, edit of cases/paper.toml's text or bytes, field). An edit returns the new
file content (str or bytes).
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = (ROOT / "cases" / "paper.toml").read_text()


def set_key(text: str, table: str, key: str, value: str) -> str:
    """``text`` with ``key = value`` in [table] (replacing the key's line there if present)."""
    head = f"[{table}]\n"
    if head not in text:
        return text + f"\n{head}{key} = {value}\n"
    start = text.index(head) + len(head)
    nxt = re.search(r"(?m)^\[", text[start:])
    end = start + nxt.start() if nxt else len(text)
    body = text[start:end]
    line = re.compile(rf"(?m)^{re.escape(key)}\s*=.*$")
    body = line.sub(lambda _: f"{key} = {value}", body, count=1) if line.search(body) else f"{key} = {value}\n" + body
    return text[:start] + body + text[end:]


def edit(table: str, key: str, value: str):
    return lambda t: set_key(t, table, key, value)


CASES = [
    # not a readable TOML file
    ("latin-1 byte in a comment", lambda t: t.replace("# Rated torque", "# Rated torque \xb1 10 %").encode("latin-1"), "CASE"),
    ("utf-16", lambda t: t.encode("utf-16"), "CASE"),
    ("binary", lambda t: bytes(range(256)) * 4, "CASE"),
    ("deeply nested array", lambda t: t + "\nnested = " + "[" * 5000 + "]" * 5000 + "\n", "CASE"),
    ("deeply nested inline table", lambda t: t + "\nnested = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n", "CASE"),
    ("integer beyond float", edit("gear", "module_mm", "1" + "0" * 400), "gear.module_mm"),
    ("integer beyond Python's digit limit", edit("gear", "module_mm", "1" + "0" * 5000), "CASE"),
    # values that broke the synthesis
    ("z_f 20 / z_c 22", lambda t: set_key(set_key(set_key(t, "gear", "z_f", "20"), "gear", "z_c", "22"), "mesh",
                                          "cs_outer_radius_mm", "5.0"), "gear"),
    ("rim of 10 mm", edit("gear", "rim_thickness_mm", "10.0"), "gear.rim_thickness_mm"),
    ("margin 500 um", edit("profile", "modification_margin_um", "500.0"), "profile.modification_margin_um"),
    ("margin 1e6 um", edit("profile", "modification_margin_um", "1e6"), "profile.modification_margin_um"),
    ("module 1e300", edit("gear", "module_mm", "1e300"), "gear.module_mm"),
    ("huge pitch relief", edit("profile", "pitch_relief_um", "1e5"), "profile.pitch_relief_um"),
    ("step 1e-6 deg", edit("analysis", "step_deg", "1e-6"), "analysis.step_deg"),
    ("step 1e-300 deg", edit("analysis", "step_deg", "1e-300"), "analysis.step_deg"),
    ("curvature_elements 0", edit("mesh.quick", "curvature_elements", "0"), "mesh.quick.curvature_elements"),
    ("rim_layers 1e9 float", edit("mesh.quick", "rim_layers", "1e9"), "mesh.quick.rim_layers"),
    ("rim_layers 10**9", edit("mesh.quick", "rim_layers", "1000000000"), "mesh.quick.rim_layers"),
    ("torque 1e300", edit("fea", "torque_nm", "1e300"), "fea.torque_nm"),
    # garbage that was accepted
    ("typo clearence_um", edit("profile", "clearence_um", "10.0"), "profile.clearence_um"),
    ("typo step_degs", edit("analysis", "step_degs", "0.5"), "analysis.step_degs"),
    ("typo modul_mm", edit("gear", "modul_mm", "0.3"), "gear.modul_mm"),
    ("mesh_tolerance 1e300", edit("analysis", "mesh_tolerance_um", "1e300"), "analysis.mesh_tolerance_um"),
    ("contact_tolerance 1e300", edit("analysis", "contact_tolerance_um", "1e300"), "analysis.contact_tolerance_um"),
    ("contact above mesh tolerance", edit("analysis", "contact_tolerance_um", "5.0"), "analysis.contact_tolerance_um"),
    ("rim 1e-300", edit("gear", "rim_thickness_mm", "1e-300"), "gear.rim_thickness_mm"),
    ("blend radius 1e300", edit("profile", "blend_min_radius_um", "1e300"), "profile.blend_min_radius_um"),
    ("relief angle 360", edit("profile", "pitch_relief_theta_deg", "360.0"), "profile.pitch_relief_theta_deg"),
    ("designs twice", lambda t: t.replace('designs = ["traditional", "conjugate"]', 'designs = ["conjugate", "conjugate"]'),
     "designs"),
    ("flank size 0", edit("mesh.quick", "flank_size_um", "0.0"), "mesh.quick.flank_size_um"),
    ("flank size negative", edit("mesh.quick", "flank_size_um", "-30.0"), "mesh.quick.flank_size_um"),
    ("flank size 1e300", edit("mesh.quick", "flank_size_um", "1e300"), "mesh.quick.flank_size_um"),
    ("coarse size 1e300", edit("mesh.paper", "coarse_size_um", "1e300"), "mesh.paper.coarse_size_um"),
    ("refine depth 1e300", edit("mesh.quick", "refine_depth_um", "1e300"), "mesh.quick.refine_depth_um"),
    ("refine depth negative", edit("mesh.quick", "refine_depth_um", "-1.0"), "mesh.quick.refine_depth_um"),
    ("far curvature elements negative", edit("mesh.quick", "far_curvature_elements", "-3"),
     "mesh.quick.far_curvature_elements"),
    ("flank penalty 1e300", edit("fea", "flank_penalty_mpa_per_mm", "1e300"), "fea.flank_penalty_mpa_per_mm"),
    ("generator penalty 1e-300", edit("fea", "wave_generator_penalty_mpa_per_mm", "1e-300"),
     "fea.wave_generator_penalty_mpa_per_mm"),
    ("gap tolerance 1e-300", edit("fea", "penetration_tol_um", "1e-300"), "fea.penetration_tol_um"),
    ("newton_tol 1e300", edit("fea", "newton_tol", "1e300"), "fea.newton_tol"),
    ("max_newton_iterations 10**18", edit("fea", "max_newton_iterations", "1000000000000000000"),
     "fea.max_newton_iterations"),
    ("E 1e300", lambda t: t + "\n[fea.flexspline]\nE_mpa = 1e300\n", "fea.flexspline.E_mpa"),
    ("search 1e300", edit("fea", "contact_search_um", "1e300"), "fea.contact_search_um"),
    # misleading messages
    ("hf 79", edit("gear", "hf", "79.0"), "gear.hf"),
    ("w0 1e-300", edit("gear", "w0", "1e-300"), "gear.w0"),
    ("ha 1e-300", edit("gear", "ha", "1e-300"), "gear.ha"),
    ("fea.quick not a table", lambda t: set_key(t, "fea", "quick", "5"), "fea.quick: must be a table"),
    ("mesh preset not a table", lambda t: (t[:t.index("[mesh.fine]")] + t[t.index("# The FE model"):]).replace(
        "element_order = 2", "element_order = 2\nfine = 5"), "mesh.fine: must be a table"),
    ("integer written as text", edit("gear", "z_f", '"160"'), "gear.z_f: must be an integer"),
]
