"""What every ``swg`` subcommand shares on the terminal: its exit statuses and its progress lines.

Progress goes to stderr, each line with the seconds since the command started, so stdout holds
only the results (``--json``); ``--quiet`` silences it. Exit statuses: 0 done, 1 an unforeseen
error, 2 bad input, 3 a model that cannot be solved as set up (:func:`cases.cli.main`).
"""

from __future__ import annotations

import sys
import time

EXIT_INPUT = 2
EXIT_MODEL = 3  # the FE model cannot be solved as set up (no convergence, unphysical input)


def progress(quiet: bool):
    """A ``say(msg)`` that prints ``[   t s] msg`` on stderr (t: seconds since this call), or
    nothing when ``quiet``."""
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    return say
