"""Files and folders that appear whole or not at all.

A file is written to a temporary name beside its target and moved onto it with
:func:`os.replace` (:func:`atomic_target`, :func:`write_text_atomic`); a stage's outputs are
collected in a temporary folder beside the output folder (:func:`staging`) and moved in file by
file once all of them exist (:func:`publish`). The temporary names sit on the target's file
system, so each move is an atomic rename: a failure or a kill never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success fsync it and move it onto ``path``.

    On any exception the temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        The file to write; its folder must exist.

    Yields
    ------
    Path
        An empty file beside ``path`` (``.<name>.<random>.tmp``) for the caller to write. It
        gets the mode of the file it replaces, else 0644.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        # mkstemp creates 0600: keep the mode of a file being replaced, else the usual 0644
        # (reading the umask would mean setting it, which races with other threads)
        try:
            mode = stat.S_IMODE(os.stat(path).st_mode)
        except FileNotFoundError:
            mode = 0o644
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def write_text_atomic(path: str | os.PathLike, chunks: Iterable[str], *, newline: str | None = None) -> Path:
    """Stream ``chunks`` of text (UTF-8) into ``path`` through :func:`atomic_target`.

    The chunks are written as they come, so a long document is never held whole; if producing
    one fails, ``path`` is left as it was.

    Parameters
    ----------
    path : path-like
        The file to write; its folder must exist.
    chunks : iterable of str
        The text, in order.
    newline : str, optional
        As for :func:`open`: ``""`` writes line ends as they are in the text (CSV wants that),
        the default writes the platform's line end for each one.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    with atomic_target(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline=newline) as f:
            f.writelines(chunks)
    return path


def publish(tmp: Path, out: Path) -> None:
    """Move every file of ``tmp`` into ``out`` (created if needed), replacing same-named files."""
    out.mkdir(parents=True, exist_ok=True)
    for src in sorted(tmp.rglob("*")):
        if src.is_file():
            dst = out / src.relative_to(tmp)
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, dst)


@contextlib.contextmanager
def staging(out: Path, name: str) -> Iterator[Path]:
    """A temporary folder beside ``out`` (same file system: renames are atomic), removed at
    the end; publish it with :func:`publish` before leaving the block to keep its files. Its name
    carries the process id, so a later run can tell one left by a killed run (cases.paths)."""
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}.tmp-{os.getpid()}-", dir=out))
    try:
        yield tmp
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
