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
