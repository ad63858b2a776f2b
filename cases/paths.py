"""Paths the CLI is given, checked before any work: the case file and the output folder.

The stages stage their files in ``DIR/.<name>.tmp-<pid>-*`` folders (:func:`common.files.staging`)
and remove them at the end; a run killed hard (SIGKILL, out of memory) leaves them behind, so the
next run over the same folder removes those whose process is gone (:func:`clean_stale`).
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

from .schema import CaseError

# Linux's PATH_MAX and NAME_MAX (bytes); the staging folders add about 25 characters to ``--out``.
PATH_MAX, NAME_MAX, STAGING_SUFFIX = 4096, 255, 32
# a staging folder untouched for this long is stale even if its process id is alive again (ids are
# reused); no stage runs this long without writing
STALE_SECONDS = 86400.0


def check_length(path: Path, field: str, reserve: int = 0) -> None:
    """CaseError on ``field`` when ``path`` (plus ``reserve`` bytes of names below it) is longer
    than the system allows."""
    raw = os.fsencode(os.path.abspath(path))
    if len(raw) + reserve >= PATH_MAX:
        raise CaseError(field, f"the path is {len(raw)} bytes long; the system allows {PATH_MAX - 1 - reserve} here")
    for part in Path(os.fsdecode(raw)).parts:
        if len(os.fsencode(part)) + (reserve and STAGING_SUFFIX) > NAME_MAX:
            raise CaseError(field, f"a folder or file name of the path is longer than {NAME_MAX} bytes: "
                                   f"{part[:40]}...")


def check_out(out: str | None) -> Path | None:
    """The ``--out`` folder, refused (CaseError on ``--out``) when it is a file, lies below a
    file, cannot be created or written, or is too long; nothing is created here."""
    if out is None:
        return None
    p = Path(out)
    if not str(out).strip():
        raise CaseError("--out", "is empty; give a folder path")
    check_length(p, "--out", reserve=STAGING_SUFFIX + 40)
    p = Path(os.path.abspath(p))
    if p.exists() and not p.is_dir():
        raise CaseError("--out", f"{p} exists and is not a folder; pick a folder path")
    anc = p
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise CaseError("--out", f"{p} lies below {anc}, which is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise CaseError("--out", f"cannot write in {anc} (permission denied); pick a folder you can write")
    return Path(out)


def clean_stale(out: Path, now: float | None = None) -> list[Path]:
    """Remove the staging folders ``out/.*.tmp-*`` (and a design's, one level down) left by a
    killed run: those whose process is gone, or untouched for STALE_SECONDS. Returns them."""
    if not out.is_dir():
        return []
    now = time.time() if now is None else now
    gone = []
    for d in [*out.glob(".*.tmp-*"), *out.glob("*/.*.tmp-*")]:
        try:
            if d.is_dir() and not d.is_symlink() and (not _owner_alive(d) or now - _newest(d) > STALE_SECONDS):
                shutil.rmtree(d, ignore_errors=True)
                gone.append(d)
        except OSError:
            continue
    return gone


def _owner_alive(d: Path) -> bool:
    """Whether the process that made staging folder ``d`` (``.<name>.tmp-<pid>-...``) still runs."""
    pid = d.name.partition(".tmp-")[2].partition("-")[0]
    if not pid.isdigit():
        return True  # not named by a process: only its age decides
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process
        return True
    return True


def _newest(d: Path) -> float:
    """Latest modification time of ``d`` and everything in it (s since the epoch)."""
    t = d.stat().st_mtime
    for p in d.rglob("*"):
        try:
            t = max(t, p.stat().st_mtime)
        except OSError:
            pass
    return t
