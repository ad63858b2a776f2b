"""Resources estimated before they are spent: elements of a mesh preset, memory of a solve, jobs.

The element estimate is a sum of zones, per body: a strip of flank-size elements along the
engaging flanks graded out to the coarse size, the same at the far-flank size on the other
flanks, the teeth filled at the far-flank size, the band spots, the FS rim at s / rim_layers and
the CS body at the coarse size. Half the flanks are taken as engaging (the paper's gear: 112 of
320 at the quick preset's 10 um) and the sum is scaled by 1.5; against the recorded meshes of
cases/paper.toml (quick 107 k, paper 270 k, fine about 575 k elements) it lies within a factor
of 1.5 either way, which is enough to refuse what is absurd without refusing the fine preset.
"""

from __future__ import annotations

import math
import os

from meshing.model import MeshSettings
from synthesis.gear import Gear

from .schema import CaseError

MAX_ELEMENTS = 5.0e6  # about 20 M dofs: nine times the fine preset, beyond any machine this runs on
FILL = math.sqrt(3.0) / 4.0  # area of an equilateral triangle of side h, over h^2
ENGAGING, SCALE, SPOTS_PER_FLANK = 0.5, 1.5, 2.0
# solve memory: measured 3 GB at 465 k dofs (quick) and 6.2 GB at 1.15 M dofs (paper preset)
BASE_GB, GB_PER_DOF = 1.0, 4.5e-6


def _strip(h: float, depth: float, grading: float, coarse: float) -> float:
    """Elements per mm of a curve refined to size ``h`` (mm) to ``depth`` and graded to ``coarse``."""
    return depth / (FILL * h * h) + (1.0 / h - 1.0 / max(coarse, h)) / (FILL * grading)


def estimate(settings: MeshSettings, gear: Gear) -> dict[str, float]:
    """Estimated elements of one design's mesh by zone (keys: the settings that set them)."""
    um, s = 1e-3, settings
    h, far, coarse = s.flank_size_um * um, s.far_flank_size_um * um, s.coarse_size_um * um
    tooth = (gear.ha + gear.hf) * gear.m
    sides = 2.0 * (gear.z_f + gear.z_c)  # flanks of both bodies
    length = 1.3 * tooth  # a flank is a little longer than the tooth is high
    zones = {
        "flank_size_um": ENGAGING * sides * length * _strip(h, s.refine_depth_um * um, s.grading, coarse),
        "far_flank_size_um": (1 - ENGAGING) * sides * length * _strip(far, 0.5 * s.refine_depth_um * um, s.grading,
                                                                      coarse)
        + 2.0 * math.pi * gear.r_pf * tooth / (FILL * far * far),
        "rim_layers": 2.0 * math.pi * gear.r_m * s.rim_layers ** 2 / (FILL * gear.rim_thickness),
        "coarse_size_um": math.pi * (s.cs_outer_radius_mm ** 2 - gear.r_fc ** 2) / (FILL * coarse * coarse),
        "band_size_um": 0.0,
    }
    if s.band_size_um > 0:
        hb, reach = s.band_size_um * um, s.band_reach_um * um
        per_spot = (2 * reach) ** 2 / (FILL * hb * hb) + 2.0 * math.pi * reach / (FILL * s.grading * hb)
        zones["band_size_um"] = ENGAGING * sides * SPOTS_PER_FLANK * per_spot
    return {k: SCALE * v for k, v in zones.items()}


def dofs(elements: float, order: int) -> float:
    """Displacement dofs of a triangle mesh: about 2.2 nodes per 6-node triangle, 0.5 per 3-node."""
    return 2.0 * elements * (2.2 if order == 2 else 0.5)


def solve_gb(settings: MeshSettings, gear: Gear) -> float:
    """Estimated peak memory (GB) of one design's solve."""
    return BASE_GB + GB_PER_DOF * dofs(sum(estimate(settings, gear).values()), settings.order)


def check_mesh(settings: MeshSettings, gear: Gear, section: str) -> float:
    """Refuse (CaseError naming the setting that costs most) a preset whose estimated mesh is
    beyond MAX_ELEMENTS. Returns the estimate."""
    zones = estimate(settings, gear)
    total = sum(zones.values())
    if not total <= MAX_ELEMENTS:  # also catches an overflow to inf or nan
        worst = max(zones, key=lambda k: zones[k] if math.isfinite(zones[k]) else math.inf)
        raise CaseError(f"{section}.{worst}", f"the mesh would have about {_count(total)} elements (at most "
                        f"{_count(MAX_ELEMENTS)} are allowed), most of them set by this key; coarsen it")
    return total


def _count(n: float) -> str:
    return "infinitely many" if not math.isfinite(n) else (f"{n / 1e6:.1f} M" if n >= 1e6 else f"{n / 1e3:.0f} k")


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def memory_gb(kind: str = "MemAvailable") -> float | None:
    """Memory of this machine from /proc/meminfo (GB), None where there is none."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith(kind + ":"):
                    return int(line.split()[1]) / 1024 ** 2
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_jobs(jobs: int, per_job_gb: float, designs: int = 2) -> None:
    """Refuse (CaseError on --jobs) fewer than one job, more jobs than cores, or more solves at
    once (at most ``designs``) than the available memory holds at ``per_job_gb`` each."""
    if jobs < 1:
        raise CaseError("--jobs", f"must be at least 1 (got {jobs})")
    if jobs > cores():
        raise CaseError("--jobs", f"this machine has {cores()} cores; use at most {cores()} (got {jobs})")
    free, at_once = memory_gb(), min(jobs, designs)
    if at_once > 1 and free is not None and at_once * per_job_gb > free:
        raise CaseError("--jobs", f"{at_once} solves of about {per_job_gb:.1f} GB each do not fit in the "
                        f"{free:.1f} GB available; use --jobs {max(1, int(free // per_job_gb))}")


def check_solve(settings: MeshSettings, gear: Gear, section: str) -> float:
    """Refuse a solve whose estimated memory is beyond 1.5 times the machine's (the estimate's
    uncertainty: the fine preset must pass where it runs). Returns the estimate (GB)."""
    need, total = solve_gb(settings, gear), memory_gb("MemTotal")
    if total is not None and need > 1.5 * total:
        raise CaseError(f"{section}.flank_size_um", f"the solve needs about {need:.0f} GB and this machine has "
                        f"{total:.0f} GB; coarsen the preset")
    return need
