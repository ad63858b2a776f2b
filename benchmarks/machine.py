"""What a benchmark ran on: the CPU, its cores, and the kernels MKL chose for PARDISO.

MKL dispatches to its AVX2 / AVX-512 kernels on Intel CPUs only: on this project's 2-core AMD
EPYC machines (Zen 4, AVX-512) MKL 2026.2 runs its generic kernels (libmkl_def), and the paper
preset's solves took 292-318 s there against 237-279 s on earlier sessions' machines (docs/fea.md,
"The paper preset on an AMD machine"). So a benchmark says which machine and which kernels its
figures are from.

    .venv/bin/python benchmarks/machine.py
"""

from __future__ import annotations

import json
import os
import platform
import re


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def mkl_kernels() -> str | None:
    """The kernel library MKL dispatched to in this process ('def', 'avx2', 'avx512', 'avx10',
    ...; comma-separated if several), read from /proc/self/maps after one tiny PARDISO solve (MKL
    loads its kernels at its first call); None without pypardiso or /proc."""
    try:
        import numpy as np
        import pypardiso
        import scipy.sparse as sp
    except ImportError:
        return None
    pypardiso.spsolve(sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 3.0]])), np.ones(2))
    try:
        with open("/proc/self/maps") as f:
            names = set(re.findall(r"libmkl_(def|avx\w*|mc3?)\.so", f.read()))
    except OSError:
        return None
    return ",".join(sorted(names)) or None


def describe() -> dict:
    """CPU model, cores available to this process and MKL's kernels: a benchmark's header."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": _cpu_model(), "cores": cores, "mkl_kernels": mkl_kernels()}


if __name__ == "__main__":
    print(json.dumps(describe()))
