"""Plane geometry every stage shares: the rotation of points in the x-y plane.

The synthesis export turns one tooth outline into the whole gear with it, the meshing builds its
clockwise homogeneous matrix as its transpose and the outline self-intersection check places the
neighbouring teeth with it, so all three agree on one sign convention.
"""

from __future__ import annotations

import numpy as np


def rotation(angle: float) -> np.ndarray:
    """Counter-clockwise rotation (2, 2) about the origin by ``angle`` (rad), the usual x-y sense.

    Rotate row points ``p`` (n, 2) with ``p @ rotation(angle).T``.
    """
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])
