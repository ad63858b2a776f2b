"""The ``swg study`` command: its arguments, and the study's outputs kept current as it runs.

A study file (:mod:`cases.study`) derives one case per variant; each runs as ``swg run`` on Dask
(:mod:`cases.study_run`). The command rewrites DIR/study.csv, study.json and study.html after
every solved variant, the others marked as not solved yet, so a long study can be read while it
runs. The study's modules are imported only when the command runs, so the other commands do not
load them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable

from cases.case import CaseError
from cases.console import EXIT_MODEL, progress
from cases.paths import check_out, clean_stale
from common.files import publish, staging


def add_study_command(command: Callable[..., argparse.ArgumentParser]) -> None:
    """Add ``swg study`` with :func:`cases.cli.build_parser`'s ``command``, the factory of a
    subcommand with the options every command shares."""
    st = command("study", cmd_study, "vary a case's inputs: every variant a swg run, as tasks on Dask",
                 "Derive one case per variant of a study file (one input at a time around the base case, full "
                 "grids, a calibration), run each as `swg run` on a Dask cluster (a local one by default) and "
                 "write DIR/study.csv, study.json and study.html. A rerun solves only the variants whose inputs "
                 "changed or that never finished. Exit status 3 when a variant failed (its reason is in the outputs).",
                 "print study.json on stdout", design=False,
                 case_meta=("STUDY", "TOML study file, e.g. cases/paper_study.toml"))
    st.add_argument("--out", metavar="DIR", required=True, help="write DIR/study.* and DIR/variants/<variant>/ here")
    st.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786; or set "
                                                           "SWG_DASK_SCHEDULER); default: a local cluster")
    st.add_argument("--workers", type=int, metavar="N", help="local cluster size (default: the cores, as far as "
                                                               "memory allows)")
    st.add_argument("--reuse", metavar="STUDY_JSON", help="reuse the variants solved in an earlier study.json "
                                                          "(e.g. another clone's) whose inputs are unchanged")
    st.add_argument("--retry-failed", action="store_true", help="solve again the variants that failed (by "
                                                                "default a failure of the same inputs is reused)")


def cmd_study(args: argparse.Namespace) -> int:
    """``swg study STUDY --out DIR``: every variant solved, the outputs written; exit 3 when one failed."""
    import threading

    from cases.study import load_study
    from cases.study_run import run_study, seed
    from postprocess.study import QUEUED, write_outputs

    out = check_out(args.out)
    study = load_study(args.case)
    if args.workers is not None and args.workers < 1:
        raise CaseError("--workers", "give 1 or more, or leave it out to fit the cores and memory")
    clean_stale(out)
    say = progress(args.quiet)
    if args.reuse:
        say(f"study: {seed(out, Path(args.reuse))} variant records taken from {args.reuse}")
    meta, lock, solved, variants = study.meta(), threading.Lock(), {}, study.variants()

    def write(records: dict, calibration: dict | None) -> dict:
        with lock, staging(out, "study") as tmp:
            paths = write_outputs(meta, records, calibration, tmp)
            publish(tmp, out)
        return paths

    def on_record(new: dict[str, dict]) -> None:
        """The outputs after every solved variant (and the reused ones), the others marked as
        not solved yet."""
        solved.update(new)
        queued = {v.name: {"kind": v.kind, "settings": [list(x) for x in v.settings], "status": QUEUED,
                           "reason": "not solved yet"} for v in variants if v.name not in solved}
        try:
            write({**solved, **queued}, None)
        except Exception as e:  # noqa: BLE001 (the outputs of a running study are a convenience)
            say(f"study: the intermediate outputs were not written ({type(e).__name__}: {e})")

    records, calibration = run_study(study, out, scheduler=args.scheduler, workers=args.workers, say=say,
                                     on_record=on_record, retry_failed=args.retry_failed)
    paths = write(records, calibration)
    failed = [n for n, r in records.items() if r["status"] != "done"]
    say(f"study: {len(records) - len(failed)} variants solved, {len(failed)} failed; {out / paths['html'].name}")
    if args.json:
        print(json.dumps(json.loads((out / "study.json").read_text()), indent=2))
    else:
        print(f"{out / 'study.csv'}\n{out / 'study.html'}")
    return EXIT_MODEL if failed else 0
