"""Shared fixtures: the paper's case, synthesized once per test session (about 4 s)."""

from pathlib import Path

import pytest

from cases.case import load_case
from synthesis.pipeline import synthesize

ROOT = Path(__file__).resolve().parents[1]
PAPER_CASE = ROOT / "cases" / "paper.toml"


@pytest.fixture(scope="session")
def paper_inputs():
    return load_case(PAPER_CASE).synthesis


@pytest.fixture(scope="session")
def paper_result(paper_inputs):
    return synthesize(paper_inputs)


@pytest.fixture(scope="session")
def gear(paper_inputs):
    return paper_inputs.gear


@pytest.fixture(params=[False, True], ids=["unsymmetric", "symmetric"])
def pardiso_symmetric(request) -> bool:
    """Whether the matrix is symmetric (PARDISO mtype -2, else 11), with that PARDISO handle
    started afresh (no analysis or LU held from earlier tests); skipped without PARDISO's phases."""
    from fea.core import linsolve

    if linsolve.backend() != "pardiso" or not linsolve.phased():
        pytest.skip("PARDISO phases not available")
    linsolve._SOLVERS.pop(-2 if request.param else 11, None)
    return request.param


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """``swg ARGV`` in this process: (exit status, stdout, stderr)."""
    import contextlib
    import io

    from cases.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse's usage errors (and --help) exit from parse_args
            code = e.code
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """`swg run` of the small demonstration gear (cases/small.toml), both designs, once per
    session (about 3 min): (out folder, the --json object, stderr)."""
    import json

    d = tmp_path_factory.mktemp("run")
    # --jobs 2: the designs solve side by side in `swg solve` processes (cases.run.solve_in_parallel)
    code, out, err = run_cli(["run", str(ROOT / "cases" / "small.toml"), "--out", str(d), "--json", "--jobs", "2"])
    assert code == 0, err[-3000:]
    return d, json.loads(out), err
