"""Readers of what CalculiX writes back for swg's decks: the .dat print blocks, the .frd results.

The decks of :mod:`fea.calculix.inp` ask ccx for reaction forces, contact stresses and contact
forces in ``job.dat`` (:func:`read_dat`) and for nodal results in ``job.frd`` (:func:`read_frd`).
Node and element numbers are the deck's (1-based); units are swg's: mm, N, MPa.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

# block headings of a ccx .dat file (every heading ends with the block's time)
_BLOCK = re.compile(r"^\s*(forces \(fx,fy,fz\) for set (\S+)"
                    r"|contact stress \(slave element\+face,press,tang1,tang2\)"
                    r"|statistics for slave set (\S+), master set \S+)")


def read_dat(path: str | Path) -> dict:
    """The last increment's blocks of a ccx .dat file: ``{"RF <set>": (n, 4) node, fx, fy, fz;
    "CSTR": (n, 5) element, face, pressure, shear 1, shear 2; "CF <slave>": (6,) total force and
    its moment about the origin}``. Node and element numbers as in the deck (1-based)."""
    out, key = {}, None
    for line in Path(path).read_text().splitlines():
        m = _BLOCK.match(line)
        if m:
            key = f"RF {m.group(2)}" if m.group(2) else (f"CF {m.group(3)}" if m.group(3) else "CSTR")
            out[key] = []  # a later increment replaces an earlier one
            continue
        if " time " in line:  # a block this reader does not know
            key = None
        try:
            nums = [float(v) for v in line.split()]
        except ValueError:  # a heading inside a block
            continue
        if key is None or not nums:
            continue
        if key.startswith("CF"):
            out[key], key = nums, None  # its first numbers: force and moment about the origin
        elif len(nums) == (4 if key.startswith("RF") else 5):  # not the totals line
            out[key].append(nums)
    return {k: np.array(v) for k, v in out.items()}


def read_frd(path: str | Path, block: str = "CONTACT") -> tuple[np.ndarray, np.ndarray]:
    """Node numbers (1-based) and values of the last nodal result ``block`` of a ccx .frd file
    (CONTACT: COPEN, CSLIP1, CSLIP2, CPRESS, CSHEAR1, CSHEAR2)."""
    ids, vals, inside = [], [], False
    for line in Path(path).read_text().splitlines():
        if line.startswith(" -4"):
            inside = line.split()[1] == block
            if inside:
                ids, vals = [], []
        elif inside and line.startswith(" -1"):
            # fixed columns: node number in 3-13, then 12-character values
            ids.append(int(line[3:13]))
            vals.append([float(line[k:k + 12]) for k in range(13, len(line) - 11, 12)])
        elif line.startswith(" -3"):
            inside = False
    return np.array(ids), np.array(vals)
