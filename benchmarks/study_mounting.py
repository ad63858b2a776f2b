"""Study: the flexspline (with its teeth) mounted on the rigid wave generator.

Mounts the FS of the paper's conjugate design (quick mesh) on the inextensible elliptical
generator with small-strain and with total Lagrangian (St Venant-Kirchhoff) kinematics, and
measures (1) how far apart the two place the flank nodes of the teeth near the major axis and
(2) how far each is from the rigid-tooth kinematic placement the synthesis assumes
(M01: rotation phi1 + mu about the deformed neutral point). Figures go to docs/studies/mounting.md.

Run: `.venv/bin/python benchmarks/study_mounting.py [--steps 3] [--preset quick]`
(`--case cases/small.toml` for the demonstration gear, `--out` for the figures as JSON).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from skfem import Basis, ElementTriP2, ElementVector, asm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from convergence_sector import synthesized  # noqa: E402  (benchmarks/)
from fea.core.contact_rigid import RigidContact  # noqa: E402
from fea.core.elasticity import LinearBulk, SVKBulk, stiffness  # noqa: E402
from fea.core.facets import FacetSet  # noqa: E402
from fea.core.material import STEEL  # noqa: E402
from fea.core.solver import solve_contact  # noqa: E402
from fea.gear.mounting import guess  # noqa: E402
from fea.gear.wave_generator import WaveGenerator  # noqa: E402
from meshing.io import to_skfem  # noqa: E402
from meshing.pipeline import mesh_alone  # noqa: E402

FLANK_WITHIN_DEG = 60.0  # the teeth compared: within this of either major axis
NEAR_AXIS_DEG = 5.0


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=str(ROOT / "cases" / "paper.toml"))
    ap.add_argument("--design", default="conjugate")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--eps", type=float, default=1e5, help="generator penalty (MPa/mm)")
    ap.add_argument("--guess", action="store_true", help="start from the kinematic field in one step")
    ap.add_argument("--out", help="also write the figures here (JSON); none by default")
    return ap.parse_args(argv)


def rim_vertices_on_axis(m, boundary: str) -> np.ndarray:
    """The two vertices of ``boundary`` nearest the +Y and -Y axis: holding their u_x fixes the
    FS's rigid rotation, which the frictionless generator leaves free, and its sideways shift."""
    rim = np.unique(m.facets[:, m.boundaries[boundary]])
    top = rim[np.argmin(np.abs(np.arctan2(m.p[0, rim], m.p[1, rim])))]
    bot = rim[np.argmin(np.abs(np.arctan2(m.p[0, rim], -m.p[1, rim])))]
    return np.array([top, bot])


def mount(bulk, basis, fs_dofs: np.ndarray, fixed: np.ndarray, slave: FacetSet, gear, steps: int, eps: float,
          first_guess: bool, on_step: Callable[[int, dict], None] = lambda k, step: None
          ) -> tuple[np.ndarray, list[dict]]:
    """Push the FS onto the generator: ``steps`` growing deflections from rest, or the full one
    from the kinematic field (``first_guess``); ``eps`` the generator penalty (MPa/mm).

    Returns the displacements (mm) and, per step, its Newton iterations and largest rim
    penetration (um), each also passed to ``on_step(k, step)`` as it is reached."""
    n = basis.N
    u = guess(basis, fs_dofs, gear.kinematics) if first_guess else np.zeros(n)
    u[fixed] = 0.0
    contact, log = None, []
    for k in range(1, steps + 1):
        wk = WaveGenerator.inextensible(gear.r_m, gear.w0 * gear.m * k / steps, gear.rim_thickness / 2)
        lam_prev = None if contact is None else contact.lam
        contact = RigidContact(slave, wk.distance, eps)
        if lam_prev is not None:
            contact.lam = lam_prev  # the last step's pressures: the next deflection differs by a fraction
        u, rep = solve_contact(bulk, np.zeros(n), fixed, u, [contact], max_iter=60)
        log.append({"newton": rep.newton_iterations, "penetration_um": rep.max_penetration_mm * 1e3})
        on_step(k, log[-1])
    return u, log


def flank_dofs(m, basis, z_f: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x dofs, y dofs and owning tooth of the flank nodes (vertices and mid-side nodes) of the FS
    teeth within ``FLANK_WITHIN_DEG`` of either major axis."""
    pts, owner = [], []
    for i in range(z_f):
        ang = np.degrees(2 * np.pi * i / z_f) % 180.0
        if min(ang, 180.0 - ang) > FLANK_WITHIN_DEG:
            continue
        for side in ("right", "left"):
            f = m.boundaries[f"fs_t{i:03d}_{side}"]
            nodes = np.unique(np.r_[basis.nodal_dofs[0, np.unique(m.facets[:, f])], basis.facet_dofs[0, f]])
            pts.append(nodes)
            owner.append(np.full(len(nodes), i))
    d0 = np.concatenate(pts)
    return d0, d0 + 1, np.concatenate(owner)  # y dofs follow x for nodal and facet dofs alike


def kinematic_placement(P: np.ndarray, owner: np.ndarray, gear) -> np.ndarray:
    """Rigid-tooth placement (N, 2) mm, in the generator's frame S0, of undeformed points P
    (N, 2) mm of the teeth ``owner``: each tooth turned by phi1 + mu about its deformed neutral
    point, as the synthesis assumes."""
    kin = gear.kinematics
    ang0 = 2 * np.pi * owner / gear.z_f
    phi1 = kin.phi1_from_phi(ang0)
    r, r1 = kin.radius(phi1, order=1)
    mu = np.arctan(-r1 / r)
    # undeformed point in the tooth frame S1: rotate back by the tooth's angle, shift by r_m
    c0, s0 = np.cos(ang0), np.sin(ang0)
    p1 = np.stack([c0 * P[:, 0] - s0 * P[:, 1], s0 * P[:, 0] + c0 * P[:, 1] - gear.r_m], axis=1)
    c1, s1 = np.cos(phi1 + mu), np.sin(phi1 + mu)
    return np.stack([c1 * p1[:, 0] + s1 * p1[:, 1] + r * np.sin(phi1),
                     -s1 * p1[:, 0] + c1 * p1[:, 1] + r * np.cos(phi1)], axis=1)


def spread_um(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (um) between corresponding points (N, 2) mm."""
    return np.linalg.norm(a - b, axis=1) * 1e3


def max_rms(d: np.ndarray) -> dict:
    """Largest and RMS of the distances ``d`` (um)."""
    return {"max": float(d.max()), "rms": float(np.sqrt(np.mean(d ** 2)))}


def compare(m, basis, gear, results: dict[str, np.ndarray]) -> dict:
    """The flank nodes of the teeth near the major axes as each formulation of ``results``
    (displacements, mm) places them: the two against each other and each against the rigid-tooth
    kinematics. Max and RMS distances (um); against the kinematics also the max over the teeth
    less than ``NEAR_AXIS_DEG`` past a major axis."""
    X = basis.doflocs
    d0, d1, owner = flank_dofs(m, basis, gear.z_f)

    def placed(u: np.ndarray) -> np.ndarray:
        return np.stack([X[0, d0] + u[d0], X[1, d1] + u[d1]], axis=1)

    xs, xt = placed(results["small strain"]), placed(results["total Lagrangian"])
    xk = kinematic_placement(np.stack([X[0, d0], X[1, d1]], axis=1), owner, gear)
    near = np.abs(np.degrees(2 * np.pi * owner / gear.z_f) % 180.0) < NEAR_AXIS_DEG
    out = {"teeth": int(len(np.unique(owner))), "tl_vs_small_strain_um": max_rms(spread_um(xs, xt)),
           "vs_kinematics_um": {}}
    for name, x in (("small strain", xs), ("total Lagrangian", xt)):
        dk = spread_um(x, xk)
        out["vs_kinematics_um"][name] = max_rms(dk) | {"near_axis_max": float(dk[near].max())}
    return out


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    case, res = synthesized(args.case, args.design)
    gear = case.synthesis.gear
    t = time.perf_counter()
    mres = mesh_alone(res.designs[args.design], res.analyses[args.design], case.mesh_preset(args.preset), args.preset)
    m = to_skfem(mres.data)
    print(f"mesh {args.preset}: {mres.summary['elements']} elements ({time.perf_counter() - t:.1f} s)")
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e)
    fs = Basis(m, e, elements=m.subdomains["fs_body"])
    lam, mu = STEEL.lame("strain")
    # FS dofs only: everything touching a CS element is held
    fs_dofs = np.unique(fs.element_dofs)
    cs_dofs = np.setdiff1d(np.arange(basis.N), fs_dofs)
    fixed = np.r_[cs_dofs, basis.nodal_dofs[0, rim_vertices_on_axis(m, "fs_inner_rim")]]
    slave = FacetSet.of(basis, m.boundaries["fs_inner_rim"])
    K = asm(stiffness, fs, lam=lam, mu=mu)
    steps = 1 if args.guess else args.steps
    results, logs = {}, {}
    for name, bulk in (("small strain", LinearBulk(K)), ("total Lagrangian", SVKBulk([(fs, lam, mu)]))):
        t = time.perf_counter()

        def say(k: int, step: dict, name: str = name) -> None:
            print(f"  {name}: step {k}/{steps}, {step['newton']} Newton iterations, "
                  f"penetration {step['penetration_um']:.2e} um", flush=True)

        results[name], logs[name] = mount(bulk, basis, fs_dofs, fixed, slave, gear, steps, args.eps, args.guess, say)
        print(f"{name}: {time.perf_counter() - t:.1f} s")
    out = compare(m, basis, gear, results)
    d = out["tl_vs_small_strain_um"]
    print(f"flank nodes of {out['teeth']} teeth: |TL - small strain| max {d['max']:.3f} um, RMS {d['rms']:.3f} um")
    for name, d in out["vs_kinematics_um"].items():
        print(f"{name} vs rigid-tooth kinematics: max {d['max']:.2f} um, RMS {d['rms']:.2f} um, "
              f"within {NEAR_AXIS_DEG:g} deg of the major axis max {d['near_axis_max']:.2f} um")
    if args.out:
        out = {"case": case.name, "design": args.design, "preset": args.preset,
               "elements": mres.summary["elements"], "mounting": logs} | out
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
