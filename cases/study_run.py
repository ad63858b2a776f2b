"""A study's variants as tasks on Dask distributed: a LocalCluster here, or any scheduler.

Every variant is one ``swg run`` of its derived case in ``DIR/variants/<name>/`` (the case file
written there), executed by :func:`run_variant` on a Dask worker. The client records each
finished variant in ``variant.json`` under its content key (:attr:`cases.study.Variant.key`); a
rerun submits only the variants without a matching record, and inside a variant ``swg run``
reuses every stage it finished before an interruption. Inputs the model refuses (exit 2) or
cannot solve (exit 3, each with swg's one-line error) are recorded with their reason and reused
as such: the same inputs fail the same way with the same code (``retry_failed`` tries them again,
after a change of swg). Anything else (a killed worker, a library that failed to load) is
reported and tried again next time.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Iterator

from common.files import publish, staging

from .study import Study, Variant, folder_name

# memory of one design's `swg run` at each preset (GB; benchmarks/bench_solve.py): a worker runs
# one variant at a time and a variant one design at a time
PRESET_MEMORY_GB = {"quick": 3.0, "paper": 6.2, "fine": 13.0}
REUSED_FAILURES = (2, 3)  # bad input, a model that cannot be solved: deterministic
SCHEDULER_ENV = "SWG_DASK_SCHEDULER"
RECORD = "variant.json"
POLL_SECONDS = 5.0  # how often a study looks for a free slot or a finished variant


def _die_with_parent() -> None:
    """In the child: be sent SIGTERM when the worker that started it dies (Linux), so a killed
    study leaves no solve running on its own."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def start_from(source: Path, out: Path) -> list[str]:
    """Copy the solved design folders of ``source`` (those with a solve.key) that ``out`` does
    not have into ``out``; ``swg run`` there reuses each whose keys match its case. Files are
    hard-linked where the file system allows it (swg replaces files, it never writes into
    one). Returns the designs copied."""
    copied = []
    for d in sorted(source.glob("*/solve.key")) if source.is_dir() else []:
        dst = out / d.parent.name
        if dst.exists():
            continue
        tmp = out / f".{d.parent.name}.copy"
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(d.parent, tmp, copy_function=_link_or_copy)
        os.replace(tmp, dst)
        copied.append(d.parent.name)
    return copied


def _link_or_copy(src: str, dst: str) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def run_variant(case_toml: str, preset: str, folder: str, threads: int | None = None,
                start: str | None = None) -> dict:
    """One variant on a worker: write ``folder``/case.toml, run ``swg run`` on it there (its
    progress in run.log) and return the record: status "done" with the ``swg run --json``
    object, or "failed" with the exit status and the run's last error line. ``start``: the
    folder of a variant whose solved designs this one starts from (:func:`start_from`)."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    if start:
        start_from(Path(start), out)
    (out / "case.toml").write_text(case_toml)
    env = dict(os.environ)
    if threads:
        env.update(OMP_NUM_THREADS=str(threads), MKL_NUM_THREADS=str(threads))
    t0 = time.perf_counter()
    with open(out / "run.log", "w") as log:
        p = subprocess.run([sys.executable, "-m", "cases.cli", "run", str(out / "case.toml"), "--preset", preset,
                            "--out", str(out), "--json"], stdout=subprocess.PIPE, stderr=log, text=True, env=env,
                           preexec_fn=_die_with_parent if sys.platform == "linux" else None)
    seconds = round(time.perf_counter() - t0, 1)
    if p.returncode == 0:
        return {"status": "done", "exit": 0, "seconds": seconds, "run": json.loads(p.stdout)}
    lines = [ln.strip() for ln in (out / "run.log").read_text().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("swg: error:")]
    reason = (errors or lines or [f"swg run exited with status {p.returncode}"])[-1].removeprefix("swg: error: ")
    # refused: swg's own verdict on these inputs (its one-line error), not a library or the
    # system failing on the way (MKL, for one, exits 2 when it cannot load)
    refused = p.returncode in REUSED_FAILURES and any(ln.startswith("swg: error:") for ln in lines)
    return {"status": "failed", "exit": p.returncode, "refused": refused, "seconds": seconds, "reason": reason[:500]}


def local_workers(preset: str, cores: int | None = None, available_gb: float | None = None) -> int:
    """Workers for a LocalCluster: one per core, never more than the available memory holds
    (PRESET_MEMORY_GB a worker), at least one."""
    import psutil

    cores = cores or os.cpu_count() or 1
    available_gb = available_gb if available_gb is not None else psutil.virtual_memory().available / 2**30
    return max(1, min(cores, int(available_gb // PRESET_MEMORY_GB[preset])))


@contextlib.contextmanager
def client(scheduler: str | None, preset: str, workers: int | None, say) -> Iterator[tuple[object, int | None]]:
    """A Dask client: on ``scheduler`` (an address, or $SWG_DASK_SCHEDULER) when given, else on a
    LocalCluster of :func:`local_workers` processes (one thread each). Yields (client, threads
    per task: the cores a local worker may use; None on a cluster, whose workers set their own)."""
    from distributed import Client, LocalCluster

    scheduler = scheduler or os.environ.get(SCHEDULER_ENV)
    if scheduler:
        say(f"study: connecting to the Dask scheduler at {scheduler}")
        try:
            c = Client(scheduler, timeout="20s")
        except OSError as e:
            from .case import CaseError

            raise CaseError("--scheduler", f"no Dask scheduler answers at {scheduler} ({e}); start one with "
                                           "`dask scheduler` or leave --scheduler out for a local cluster") from None
        with c:
            _dashboard(c, say)
            yield c, None
        return
    n = workers or local_workers(preset)
    threads = max(1, (os.cpu_count() or 1) // n)
    say(f"study: a local Dask cluster of {n} worker{'s' * (n > 1)} ({PRESET_MEMORY_GB[preset]:g} GB and "
        f"{threads} core{'s' * (threads > 1)} each at the {preset} preset)")
    # the swg runs are child processes of the workers, outside Dask's memory monitor: no limit
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, memory_limit=0,
                      dashboard_address=":0") as cluster, Client(cluster) as c:
        _dashboard(c, say)
        yield c, threads


def _dashboard(c, say) -> None:
    """The dashboard's address (its pages need bokeh, a dependency of dask[diagnostics])."""
    try:
        import bokeh  # noqa: F401

        link = c.dashboard_link
    except (ImportError, KeyError, AttributeError):
        return
    say(f"study: Dask dashboard at {link}")


def recorded(folder: Path, key: str, retry_failed: bool = False) -> dict | None:
    """The record of an earlier run of this variant (same key) that is to be reused, or None;
    with ``retry_failed`` only a solved variant's."""
    f = folder / RECORD
    if not f.is_file():
        return None
    try:
        rec = json.loads(f.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if rec.get("key") != key:
        return None
    if rec.get("status") == "done" or (rec.get("refused") and not retry_failed):
        return rec
    return None


def _record(folder: Path, variant: Variant, result: dict) -> dict:
    rec = {"name": variant.name, "kind": variant.kind, "key": variant.key, "preset": variant.preset,
           "designs": list(variant.designs), "settings": [[n, v] for n, v in variant.settings], **result}
    with staging(folder, "record") as tmp:
        (tmp / RECORD).write_text(json.dumps(rec, indent=2) + "\n")
        publish(tmp, folder)
    return rec


def seed(out: Path, study_json: Path) -> int:
    """Copy the variant records of an earlier study's study.json into ``out``/variants/ where
    ``out`` has none with the same key, so those variants are reused (their keys are checked
    when the study runs: a record of other inputs is ignored then). Returns how many."""
    from .case import CaseError

    try:
        records = json.loads(Path(study_json).read_text())["records"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise CaseError("--reuse", f"{study_json} is not a study.json written by swg study ({e})") from None
    n = 0
    for name, rec in records.items():
        folder = out / "variants" / folder_name(name)
        if not isinstance(rec, dict) or "key" not in rec:
            continue
        here = folder / RECORD
        if here.is_file() and recorded(folder, rec["key"]) is not None:
            continue
        with staging(folder, "record") as tmp:
            (tmp / RECORD).write_text(json.dumps(rec, indent=2) + "\n")
            publish(tmp, folder)
        n += 1
    return n


class Progress:
    """Variants done / running / failed with the elapsed time on stderr, on every change and
    every ``every`` seconds while variants run."""

    def __init__(self, total: int, say, every: float = 60.0, on_workers: Callable[[], int] | None = None):
        self.total, self.say, self.every, self.on_workers = total, say, every, on_workers
        self.done = self.failed = self.running = 0  # running: submitted, not finished
        self.lock = threading.Lock()
        self.t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True)

    def line(self, what: str = "") -> None:
        m, s = divmod(int(time.perf_counter() - self.t0), 60)
        busy = self.running
        if self.on_workers is not None:
            with contextlib.suppress(Exception):  # the count is for the eye; a busy scheduler may not answer
                busy = min(self.running, self.on_workers())
        queued = f", {self.running - busy} queued" if self.running > busy else ""
        self.say(f"study: {self.done}/{self.total} done, {busy} running{queued}, {self.failed} failed, "
                 f"{m} min {s:02d} s{': ' + what if what else ''}")

    def _tick(self) -> None:
        while not self._stop.wait(self.every):
            self.line()

    def __enter__(self) -> "Progress":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()


def run_variants(c, variants: list[Variant], out: Path, threads: int | None, say,
                 progress: Progress | None = None, priority: int = 0,
                 slots: Callable[[], int] | None = None,
                 on_record: Callable[[dict[str, dict]], None] | None = None,
                 retry_failed: bool = False) -> dict[str, dict]:
    """Run every variant without a reusable record (:func:`recorded`) on the cluster (tasks of a higher
    ``priority`` first; at most ``slots()`` of them at once, all when None; ``on_record({name:
    record})`` once for the reused records together, then after each solve); returns name ->
    record, in the order of ``variants``."""
    from distributed import as_completed

    records, todo = {}, []
    for v in variants:
        rec = recorded(out / "variants" / v.folder, v.key, retry_failed)
        if rec is None:
            todo.append(v)
        else:
            records[v.name] = rec
            say(f"study: {v.name}: reusing its {'result' if rec['status'] == 'done' else 'failure'} "
                f"(inputs unchanged)")
    if on_record and records:  # a running study's outputs show the reused records from the start
        on_record(dict(records))
    own = progress is None
    progress = progress or Progress(len(variants), say)
    with progress.lock:
        progress.total = max(progress.total, progress.done + progress.failed + progress.running
                             + len(records) + len(todo))
        progress.done += sum(r["status"] == "done" for r in records.values())
        progress.failed += sum(r["status"] != "done" for r in records.values())
    if not todo:
        return records
    import tomli_w
    from distributed import wait

    def submit(v: Variant) -> None:
        folder = (out / "variants" / v.folder).resolve()
        start = str((out / "variants" / folder_name(v.start_from)).resolve()) if v.start_from else None
        fut = c.submit(run_variant, tomli_w.dumps(v.data), v.preset, str(folder), threads, start,
                       key=f"swg-{v.folder}-{v.key}", pure=False, priority=priority)
        futures[fut] = v

    futures: dict = {}
    queue = list(todo)
    with progress.lock:
        progress.running += len(todo)
    with progress if own else contextlib.nullcontext():
        progress.line(f"{len(todo)} to solve")
        while queue or futures:
            while queue and (slots is None or len(futures) < slots()):
                submit(queue.pop(0))
            if not futures:  # every slot taken by the calibration: wait for one
                time.sleep(POLL_SECONDS)
                continue
            try:
                finished, _ = wait(list(futures), timeout=POLL_SECONDS, return_when="FIRST_COMPLETED")
            except TimeoutError:
                continue
            for fut in finished:
                v = futures.pop(fut)
                try:
                    result = fut.result()
                except Exception as e:  # noqa: BLE001 (a lost worker or a task error: record it, go on)
                    result = {"status": "failed", "exit": None, "reason": f"{type(e).__name__}: {e}"[:500]}
                records[v.name] = _record(out / "variants" / v.folder, v, result)
                if on_record:
                    on_record({v.name: records[v.name]})
                ok = result["status"] == "done"
                with progress.lock:
                    progress.done += ok
                    progress.failed += not ok
                    progress.running -= 1
                progress.line(f"{v.name} {'done' if ok else 'failed: ' + result.get('reason', '')}"
                              f" ({result.get('seconds', 0):.0f} s)")
    return {v.name: records[v.name] for v in variants}


def run_study(study: Study, out: Path, scheduler: str | None = None, workers: int | None = None,
              say: Callable[[str], None] = print,
              on_record: Callable[[dict[str, dict]], None] | None = None,
              retry_failed: bool = False) -> tuple[dict[str, dict], dict | None]:
    """Every variant of ``study`` and its calibration on Dask. The calibration's runs follow one
    another, so while it lasts the variants keep one worker free for it (a task queued behind
    the variants would wait for one of them to end; on a one-worker cluster they wait for it). Returns (name -> record, the calibration
    summary of :func:`cases.calibrate.calibrate` or None)."""
    from .calibrate import calibrate

    variants = study.variants()
    with client(scheduler, study.preset, workers, say) as (c, threads):
        progress = Progress(len(variants), say, on_workers=lambda: sum(map(len, c.processing().values())))
        cal: dict = {}

        def calibration() -> None:
            try:
                cal["records"], cal["summary"] = calibrate(
                    study, lambda vs: run_variants(c, vs, out, threads, say, progress, priority=10,
                                                   on_record=on_record, retry_failed=retry_failed), say)
            except BaseException as e:  # noqa: BLE001 (raised again in the main thread)
                cal["error"] = e

        with progress:
            thread = threading.Thread(target=calibration, daemon=True) if study.calibration else None
            if thread:
                thread.start()
            records = run_variants(c, variants, out, threads, say, progress, on_record=on_record,
                                   retry_failed=retry_failed,
                                   slots=lambda: sum(c.nthreads().values()) - bool(thread and thread.is_alive()))
            if thread:
                thread.join()
                if "error" in cal:
                    raise cal["error"]
                records.update(cal["records"])
    return records, cal.get("summary")
