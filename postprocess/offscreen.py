"""Whether VTK can render off screen on this machine, probed once per process in a child process.

Off-screen rendering on a machine without a screen. VTK's Linux wheels (9.4 and newer) load
their OpenGL window at run time: X when a display is set, else EGL (Mesa's software
rasteriser through Debian's libegl1, libegl-mesa0 and libgl1-mesa-dri) or OSMesa (libosmesa6).
A missing library makes VTK crash the process rather than raise, and an unreachable display
can block it, so the first render of a process is preceded by a probe in a child process with
a time limit (:func:`check_offscreen`). When no display is set the probe tries EGL first and
the working window class is handed to VTK through its ``VTK_DEFAULT_OPENGL_WINDOW`` variable
(without it VTK first tries X, fails and warns on every run). Any failure ends in one
:class:`RuntimeError` sentence that the report can print instead of the picture.

``python -m postprocess.offscreen`` runs the probe (the Makefile's install check).
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import time

PROBE_TIMEOUT_S = 60.0  # whole probe, all window classes: importing VTK on a busy machine takes seconds
WINDOW_VAR = "VTK_DEFAULT_OPENGL_WINDOW"
HEADLESS_WINDOWS = ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow")  # EGL, OSMesa

# Run in a child process: renders a sphere off screen and prints the window class used.
_PROBE = """
import pyvista as pv
p = pv.Plotter(off_screen=True, window_size=(64, 48))
p.add_mesh(pv.Sphere(), color="red")
img = p.screenshot(return_img=True)
name = p.ren_win.GetClassName()
p.close()
assert img.std() > 0, "blank image"
print(name)
"""

_probe_result: tuple[str | None, str | None] | None = None  # (window class or None, failure)


def _candidates() -> list[str | None]:
    """Window classes to try: the user's choice, else VTK's default with a display, else EGL, OSMesa."""
    if os.environ.get(WINDOW_VAR):
        return [os.environ[WINDOW_VAR]]
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return [None, *HEADLESS_WINDOWS]
    return list(HEADLESS_WINDOWS)


def _probe(window: str | None, timeout_s: float) -> str | None:
    """Failure text of the probe with ``window`` (None: VTK's default), or None when it rendered."""
    env = dict(os.environ)
    if window:
        env[WINDOW_VAR] = window
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                           timeout=max(timeout_s, 1.0), stdin=subprocess.DEVNULL, check=False)
    except subprocess.TimeoutExpired:
        return f"no picture within {timeout_s:.0f} s"
    if r.returncode != 0:
        # VTK's log lines carry terminal colour codes; the last line is the Python error
        lines = re.sub(r"\x1b\[[0-9;]*m", "", r.stderr).strip().splitlines()
        last = lines[-1].strip() if lines else f"exit status {r.returncode}"
        return last if r.returncode > 0 else f"crashed (signal {-r.returncode})"
    return None


def check_offscreen(timeout_s: float = PROBE_TIMEOUT_S) -> str | None:
    """Make sure VTK can render off screen here; the result is kept for the process.

    Parameters
    ----------
    timeout_s : float
        Time limit (s) of the whole probe.

    Returns
    -------
    str or None
        The window class set in ``VTK_DEFAULT_OPENGL_WINDOW`` for this process, or None when
        VTK's own choice works (a display is set).

    Raises
    ------
    RuntimeError
        When no window class renders (missing libraries, no display, a crash, the time limit).
    """
    global _probe_result
    if _probe_result is None:
        _probe_result = _find_window(timeout_s)
    window, failure = _probe_result
    if failure:
        raise RuntimeError(failure)
    if window:
        os.environ[WINDOW_VAR] = window
    return window


def _find_window(timeout_s: float) -> tuple[str | None, str | None]:
    if importlib.util.find_spec("pyvista") is None:
        return None, "Off-screen rendering needs pyvista, which is not installed (pip install pyvista)."
    deadline = time.monotonic() + timeout_s
    tried = []
    for window in _candidates():
        left = deadline - time.monotonic()
        if left <= 0:
            break
        failure = _probe(window, left)
        if failure is None:
            return window, None
        tried.append(f"{window or 'default window'}: {failure}")
    return None, ("VTK cannot render off screen on this machine (" + ("; ".join(tried) or "no time to probe")
                  + "); install "
                  "Debian's libegl1 libegl-mesa0 libgl1-mesa-dri, or set DISPLAY to a running X server.")


def main() -> int:
    """``python -m postprocess.offscreen``: probe off-screen rendering (the Makefile's install check)."""
    try:
        window = check_offscreen()
    except RuntimeError as e:
        print(e, file=sys.stderr)
        return 1
    print(f"off-screen rendering works ({window or 'VTK default window'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
