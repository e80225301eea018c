"""One campaign runner under every report script: tasks -> worker -> rows in one CSV.

A *campaign* is a list of tasks (JSON-able dicts, e.g. ``{"farm": 17, "method": "oga",
"objective": "time"}``) and a *worker*, a top-level function ``worker(task) -> list[dict]``
returning the result rows of one task. :func:`run_campaign` runs every task not yet in
the CSV and appends its rows as soon as it finishes, so:

* **resume** is free: run the same command again and the tasks whose ``key`` values
  already appear in the CSV are skipped (``--fresh`` starts over, keeping a ``.bak``);
* a crash loses at most the tasks in flight; a partial last line left by the crash is
  dropped on the next run;
* a task that raises does not stop the campaign: it leaves one row with its key and an
  ``error`` message, is logged, counted in the summary, and is **retried on resume**
  (error rows do not count as done; the stale error row is removed when it is retried).

Backends
--------
``processes=1``
    In this process, in task order (no pool): for tests, debugging and ``pdb``.
default / ``processes=N``
    A :class:`concurrent.futures.ProcessPoolExecutor` of N processes (default: the cores
    this process may use). It uses the **spawn** start method: the parent may already hold
    threads (OR-Tools and HiGHS thread pools, BLAS pools, the executor's own manager
    thread) and ``fork`` copies only the calling thread, so a lock held by another thread
    stays locked forever in the child; spawn starts clean interpreters and behaves the same
    on Linux, macOS and Windows. Its cost (one interpreter start and import per worker,
    about a second) is paid once per process, not per task. BLAS/OpenMP thread counts are
    pinned to 1 in the workers' environment (``OMP_NUM_THREADS`` etc.) so N processes use
    N cores, not N x cores; solver thread options are task parameters and should be 1 too.
``scheduler="tcp://HOST:PORT"``
    A Dask ``distributed`` cluster (``pip install 'edvrp[dask]'``); tasks are submitted to
    ``distributed.Client(scheduler)`` and gathered as completed, with the same CSV append,
    resume and error rows. Start workers with ``dask worker ADDR --nthreads 1 --nworkers N``:
    tasks run in worker threads, so one thread per worker process keeps solvers apart.

CSV format
----------
The header is the union of all row keys (key columns first, new columns appended; when a
new column appears the file is rewritten with the extended header). Missing cells are
empty and read back as ``None``. Cells are written with ``str`` (floats round-trip
exactly), lists/tuples/dicts as compact JSON, and newlines in strings become spaces so
every row is exactly one line. Reading parses ints, floats (``nan``/``inf`` too) and
``True``/``False`` back; everything else stays a string.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import copy
import csv
import io
import json
import logging
import multiprocessing
import os
import pickle
import re
import shutil
import signal
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from instances.errors import EdvrpError
from reports.campaign.progress import Progress

__all__ = [
    "run_campaign",
    "read_rows",
    "add_campaign_args",
    "campaign_kwargs",
    "available_cores",
    "ERROR_COLUMN",
    "lock_path",
    "run_main",
    "lock_holder",
    "THREAD_ENV",
]

log = logging.getLogger(__name__)

ERROR_COLUMN = "error"
#: Environment variables that cap BLAS/OpenMP thread pools in worker processes.
THREAD_ENV = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)
_MAX_ERROR_CHARS = 500
#: how often a worker process checks that its parent is alive
_WATCH_SECONDS = 0.5

# When this many tasks in a row kill their process and none has finished, stop the campaign.
_MAX_DEATHS_BEFORE_ANY_RESULT = 3

Row = dict[str, Any]
Worker = Callable[[dict], list[dict]]


# ------------------------------------------------------------------------------------------------
# cells: format for the CSV, parse back
# ------------------------------------------------------------------------------------------------
_INT_RE = re.compile(r"[+-]?\d+\Z")
_FLOAT_RE = re.compile(
    r"[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|nan|inf|infinity)\Z", re.IGNORECASE
)


def _cell(value: Any) -> str:
    """The CSV text of one value (one line, ``str`` for scalars, JSON for containers)."""
    if value is None:
        return ""
    if hasattr(value, "item") and callable(value.item) and getattr(value, "ndim", None) == 0:
        value = value.item()  # numpy scalar / 0-d array -> Python scalar
    if isinstance(value, (bool, int, str)):
        text = str(value)
    elif isinstance(value, float):
        text = repr(value)
    elif isinstance(value, (list, tuple, dict)):
        text = json.dumps(_jsonable(value), separators=(",", ":"))
    elif hasattr(value, "tolist"):
        text = json.dumps(_jsonable(value.tolist()), separators=(",", ":"))
    else:
        text = str(value)
    if "\n" in text or "\r" in text:
        text = text.replace("\r\n", " ").replace("\n", " ").replace("\r", " ")
    return text


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item") and getattr(value, "ndim", None) == 0:
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def parse_cell(text: str) -> Any:
    """Parse one CSV cell back: ``""`` -> None, ints, floats, ``True``/``False``, else str."""
    if text == "":
        return None
    if _INT_RE.match(text):
        return int(text)
    if _FLOAT_RE.match(text):
        return float(text)
    if text == "True":
        return True
    if text == "False":
        return False
    return text


# ------------------------------------------------------------------------------------------------
# the CSV file
# ------------------------------------------------------------------------------------------------
def _read_raw(path: Path, key: Sequence[str] | None = None) -> tuple[list[str], list[dict[str, str]], bool]:
    """Header, raw rows and whether the file needs rewriting (partial/corrupt lines dropped).

    A partial last line (a crash mid-write) is dropped. With ``key``, the complete rows just
    before it are dropped too when the partial line may belong to the same task, so a task
    is never left with only some of its rows (it runs again instead).
    """
    if not path.exists():
        return [], [], False
    data = path.read_bytes()
    dirty = False
    partial = b""
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        partial = data[cut:]
        log.warning("%s: dropping a partial last line (%d bytes) left by an interrupted run", path, len(partial))
        data = data[:cut]
        dirty = True
    text = data.decode("utf-8", errors="replace")
    lines = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(lines)
    except StopIteration:
        return [], [], dirty
    if len(set(header)) != len(header) or any(h == "" for h in header):
        raise EdvrpError(f"csv_path: {path} has an invalid header (empty or duplicate column names)")
    rows: list[dict[str, str]] = []
    for lineno, fields in enumerate(lines, start=2):
        if not fields:
            dirty = True
            continue
        if len(fields) != len(header):
            log.warning("%s: dropping line %d (%d fields, header has %d)", path, lineno, len(fields), len(header))
            dirty = True
            continue
        rows.append(dict(zip(header, fields)))
    if partial and key and rows and all(k in header for k in key):
        last = _key_of(rows[-1], key)
        if _may_belong(partial.decode("utf-8", errors="replace"), header, key, last):
            n = len(rows)
            while rows and _key_of(rows[-1], key) == last:
                rows.pop()
            log.warning("%s: also dropping %d row(s) of the interrupted task %s", path, n - len(rows),
                        dict(zip(key, last)))
    return header, rows, dirty


def _may_belong(partial: str, header: list[str], key: Sequence[str], target: tuple[str, ...]) -> bool:
    """Whether a cut-off CSV line is consistent with a row whose key cells are ``target``."""
    try:
        fields = next(csv.reader([partial]))
    except (csv.Error, StopIteration):
        return True  # unreadable: assume the worst, rerun the task
    for k, want in zip(key, target):
        j = header.index(k)
        if j < len(fields) - 1 and fields[j] != want:
            return False
        if j == len(fields) - 1 and not want.startswith(fields[j]):
            return False
    return True


def read_rows(csv_path: str | Path) -> list[Row]:
    """All rows of a campaign CSV with values parsed back (see module docstring).

    A missing file gives ``[]``; a partial last line is ignored.
    """
    _, raw, _ = _read_raw(Path(csv_path))
    return [{k: parse_cell(v) for k, v in r.items()} for r in raw]


class _CsvSink:
    """Append-only CSV writer with a stable header that grows by rewriting the file."""

    def __init__(self, path: Path, header: list[str], rows: list[dict[str, str]], rewrite: bool) -> None:
        self.path = path
        self.header = list(header)
        self._fh: io.TextIOWrapper | None = None
        if rewrite or not path.exists():
            self._rewrite(rows)
        self._open()

    def _open(self) -> None:
        self._fh = open(self.path, "a", newline="", encoding="utf-8")

    def _rewrite(self, rows: list[dict[str, str]]) -> None:
        """Atomically replace the file with ``header`` + ``rows`` (raw strings)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            if self.header:
                w = csv.DictWriter(fh, fieldnames=self.header, lineterminator="\n", restval="")
                w.writeheader()
                w.writerows(rows)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def append(self, rows: list[Row]) -> None:
        cells = [{k: _cell(v) for k, v in r.items()} for r in rows]
        new = [k for r in cells for k in r if k not in self.header]
        if new:
            # A column nobody had before: rewrite the file with the extended header.
            _, old, _ = _read_raw(self.path)  # the file is clean here: we wrote it
            self.header.extend(dict.fromkeys(new))
            if old:
                log.info("%s: new column(s) %s, rewriting the header", self.path, ", ".join(dict.fromkeys(new)))
            self._rewrite(old)
            self._open()
        assert self._fh is not None
        # One write per task, so a kill leaves whole tasks or one partial last line.
        buf = io.StringIO()
        csv.DictWriter(buf, fieldnames=self.header, lineterminator="\n", restval="").writerows(cells)
        self._fh.write(buf.getvalue())
        self._fh.flush()

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def lock_path(csv_path: str | Path) -> Path:
    """The lock file of a campaign's CSV (``<csv>.lock``, holding the writer's process id)."""
    p = Path(csv_path)
    return p.with_name(p.name + ".lock")


def lock_holder(csv_path: str | Path) -> tuple[int | None, bool]:
    """(process id written in the CSV's lock file or None, whether that process is alive)."""
    try:
        text = lock_path(csv_path).read_text().strip()
    except OSError:
        return None, False
    if not text.isdigit():
        return None, False
    pid = int(text)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return pid, False
    except PermissionError:
        return pid, True
    return pid, True


@contextlib.contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """Refuse to run two campaigns on one CSV at once (advisory lock, POSIX only).

    The lock file holds the writer's process id. A lock file left by a process
    that died without removing it (SIGKILL, a power cut) is detected -- its
    advisory lock died with the process -- and taken over with a warning.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = lock_path(path)
    while True:
        fh = open(lock, "a+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            pid, _ = lock_holder(path)
            who = f" by process {pid}" if pid is not None else ""
            raise EdvrpError(f"csv_path: another campaign is writing {path} (lock {lock} is held{who})") from None
        try:
            same = os.fstat(fh.fileno()).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        fh.close()  # the holder removed the file as we opened it: lock the new one
    fh.seek(0)
    stale = fh.read().strip()
    if stale and stale != str(os.getpid()):
        log.warning("%s: taking over the stale lock of process %s, which ended without releasing it", lock, stale)
    fh.seek(0)
    fh.truncate()
    fh.write(str(os.getpid()))
    fh.flush()
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()  # before unlocking, so nobody locks a file that is going away
        fcntl.flock(fh, fcntl.LOCK_UN)
        fh.close()


# ------------------------------------------------------------------------------------------------
# running one task (in whichever process)
# ------------------------------------------------------------------------------------------------
def _one_line(text: str, limit: int = _MAX_ERROR_CHARS) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _error_message(exc: BaseException) -> str:
    return _one_line(f"{type(exc).__name__}: {exc}")


def _run_task(worker: Worker, task: dict) -> tuple[str, Any, str]:
    """Run one task, never raising: ``("ok", rows, "")`` or ``("error", message, traceback)``."""
    try:
        rows = worker(task)
        if isinstance(rows, Mapping):
            raise TypeError("worker returned a dict; it must return a list of row dicts")
        rows = list(rows)
        if not rows:
            raise ValueError("worker returned no rows (return at least one row per task)")
        for r in rows:
            if not isinstance(r, Mapping):
                raise TypeError(f"worker returned a row of type {type(r).__name__}; rows must be dicts")
        return "ok", [dict(r) for r in rows], ""
    except Exception as exc:  # noqa: BLE001 - one failing task must not end the campaign
        return "error", _error_message(exc), traceback.format_exc()


def _init_worker_process(parent: int | None = None) -> None:
    # Belt and braces: spawned children already inherit the pinned environment.
    for name in THREAD_ENV:
        os.environ[name] = "1"
    if parent is not None:
        threading.Thread(target=_die_with_parent, args=(parent,), name="parent-watch", daemon=True).start()


def _die_with_parent(parent: int) -> None:
    """A worker ends itself within a second of its campaign's parent process dying (SIGKILL included):
    an orphan is re-parented, so its parent id changes."""
    while True:
        time.sleep(_WATCH_SECONDS)
        if os.getppid() != parent:
            os._exit(1)


@contextlib.contextmanager
def _pinned_thread_env() -> Iterator[None]:
    """Set the BLAS/OpenMP thread caps in this process' environment while workers spawn.

    Spawned children copy the parent's environment at start, before they import numpy, so
    this is what makes the cap effective (an initializer would run after the imports of the
    parent's ``__main__``). The parent's own, already loaded, libraries are unaffected.
    """
    saved = {name: os.environ.get(name) for name in THREAD_ENV}
    try:
        for name in THREAD_ENV:
            os.environ[name] = "1"
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def available_cores() -> int:
    """Cores this process may run on (affinity mask where the OS has one)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):  # pragma: no cover - macOS, Windows
        return max(os.cpu_count() or 1, 1)


# ------------------------------------------------------------------------------------------------
# the campaign
# ------------------------------------------------------------------------------------------------
def _key_of(mapping: Mapping[str, Any], key: Sequence[str]) -> tuple[str, ...]:
    return tuple(_cell(mapping.get(k)) for k in key)


def _check_inputs(tasks: Sequence[dict], key: Sequence[str]) -> list[tuple[str, ...]]:
    if isinstance(key, str):
        raise EdvrpError(f"key: must be a sequence of column names, not the string {key!r} (use [{key!r}])")
    key = list(key)
    if not key:
        raise EdvrpError("key: needs at least one column name")
    if len(set(key)) != len(key):
        raise EdvrpError(f"key: duplicate column names in {key}")
    if ERROR_COLUMN in key:
        raise EdvrpError(f"key: {ERROR_COLUMN!r} is reserved for error messages")
    keys: list[tuple[str, ...]] = []
    seen: dict[tuple[str, ...], int] = {}
    for i, task in enumerate(tasks):
        if not isinstance(task, dict):
            raise EdvrpError(f"tasks[{i}]: must be a dict, got {type(task).__name__}")
        missing = [k for k in key if k not in task]
        if missing:
            raise EdvrpError(f"tasks[{i}]: missing key field(s) {', '.join(missing)}")
        for k in key:
            v = task[k]
            if not (v is None or isinstance(v, (str, int, float, bool))):
                raise EdvrpError(f"tasks[{i}].{k}: key values must be str/int/float/bool, got {type(v).__name__}")
        try:
            json.dumps(task)
        except (TypeError, ValueError) as exc:
            raise EdvrpError(f"tasks[{i}]: not JSON-able ({exc})") from None
        k = _key_of(task, key)
        if k in seen:
            raise EdvrpError(f"tasks[{i}]: same key {dict(zip(key, k))} as tasks[{seen[k]}]")
        seen[k] = i
        keys.append(k)
    return keys


def _finish_rows(task: dict, key: Sequence[str], rows: list[Row]) -> list[Row]:
    """Rows with the task's key fields (filled in where the worker left them out)."""
    want = _key_of(task, key)
    out = []
    for r in rows:
        for k in key:
            if k not in r:
                r = {k: task[k], **r}
        got = _key_of(r, key)
        if got != want:
            raise ValueError(f"worker returned a row with key {dict(zip(key, got))} "
                             f"for task key {dict(zip(key, want))}")
        out.append(r)
    return out


def _error_row(task: dict, key: Sequence[str], message: str) -> Row:
    return {**{k: task[k] for k in key}, ERROR_COLUMN: message}


def _is_error(raw: Mapping[str, str]) -> bool:
    return bool(raw.get(ERROR_COLUMN))


def run_campaign(
    tasks: list[dict],
    worker: Worker,
    csv_path: str | Path,
    key: Sequence[str],
    processes: int | None = None,
    scheduler: str | None = None,
    desc: str = "",
    *,
    fresh: bool = False,
    progress: bool | None = None,
) -> list[Row]:
    """Run every task not yet in ``csv_path`` and return all rows of the CSV.

    Parameters
    ----------
    tasks
        JSON-able dicts, one per unit of work; each holds the ``key`` fields, and no two
        tasks share key values.
    worker
        Top-level (picklable) function ``worker(task) -> list[dict]``; each row carries
        the task's key fields (missing ones are filled in from the task). It must return at
        least one row; an exception (or no rows) becomes an error row.
    csv_path
        The campaign's CSV: read for resume, appended to as tasks finish.
    key
        Columns identifying a task. A task is *done* when a row without an ``error`` has
        its key values; done tasks are skipped, failed ones retried.
    processes
        Worker processes (default: the available cores, at most the number of tasks);
        ``1`` runs in this process. Ignored with ``scheduler``.
    scheduler
        Address of a Dask scheduler (``tcp://HOST:PORT``) to run the tasks on instead.
    desc
        Label for the progress bar, the summary line and log messages.
    fresh
        Ignore (move to ``<csv>.bak``) the existing CSV and run every task.
    progress
        Live progress bar on stderr: default only when stderr is a terminal. The final
        summary line is written in any case.

    Returns
    -------
    list of dict
        Every row of the CSV, parsed back (numbers as numbers, empty cells ``None``): the
        rows of ``tasks`` in task order (each task's rows in worker order), then rows of
        other tasks already in the file, in file order. Identical whatever the backend.

    Raises
    ------
    EdvrpError
        Bad tasks or key, a worker that cannot be pickled, ``processes < 1``, another
        campaign writing the same CSV, or ``distributed`` missing for ``scheduler``.
    """
    csv_path = Path(csv_path)
    key = list(key) if not isinstance(key, str) else key
    task_keys = _check_inputs(tasks, key)
    if processes is not None and (isinstance(processes, bool) or not isinstance(processes, int) or processes < 1):
        raise EdvrpError(f"processes: must be a positive integer, got {processes!r}")
    if scheduler is not None and not isinstance(scheduler, str):
        raise EdvrpError(f"scheduler: must be an address string like tcp://HOST:PORT, got {type(scheduler).__name__}")
    label = desc or csv_path.stem

    with _exclusive(csv_path), _terminate_as_exit():
        if fresh and csv_path.exists():
            bak = csv_path.with_name(csv_path.name + ".bak")
            shutil.move(csv_path, bak)
            log.info("%s: --fresh, moved the existing CSV to %s", label, bak)
        header, raw, dirty = _read_raw(csv_path, key)
        # Done = a task key with at least one row without an error.
        done = {_key_of(r, key) for r in raw if not _is_error(r)} if all(k in header for k in key) else set()
        if raw and not all(k in header for k in key):
            missing = ", ".join(k for k in key if k not in header)
            raise EdvrpError(f"csv_path: {csv_path} has no column(s) {missing} of key {key}")
        todo_idx = [i for i, k in enumerate(task_keys) if k not in done]
        # Stale error rows of tasks about to be retried go (a retry writes a fresh one).
        retry = {task_keys[i] for i in todo_idx}
        kept = [r for r in raw if not (_is_error(r) and _key_of(r, key) in retry)]
        if len(kept) != len(raw):
            log.info("%s: retrying %d task(s) that failed before", label, len({_key_of(r, key) for r in raw} & retry))
            dirty = True
        if not header:
            header = list(key)
        sink = _CsvSink(csv_path, header, kept, rewrite=dirty)
        n_skip = len(tasks) - len(todo_idx)
        if n_skip:
            log.info("%s: %d of %d task(s) already in %s, skipping them", label, n_skip, len(tasks), csv_path)
        bar = Progress(len(tasks), desc=label, skipped=n_skip, enabled=progress)
        interrupted = False
        try:
            todo = [tasks[i] for i in todo_idx]
            if not todo:
                pass
            elif scheduler is not None:
                _run_dask(todo, worker, key, scheduler, sink, bar, label)
            else:
                n = available_cores() if processes is None else processes
                if processes is None:
                    n = min(n, len(todo))
                elif n > available_cores():
                    log.warning("%s: %d processes on %d available cores", label, n, available_cores())
                if n <= 1:
                    _run_inline(todo, worker, key, sink, bar, label)
                else:
                    _run_pool(todo, worker, key, n, sink, bar, label)
        except BaseException:
            interrupted = True
            raise
        finally:
            sink.close()
            bar.close(interrupted=interrupted)
        return _ordered_rows(csv_path, key, task_keys)


@contextlib.contextmanager
def _terminate_as_exit() -> Iterator[None]:
    """While a campaign runs, SIGTERM ends it like Ctrl-C (SystemExit 143): the lock is removed, the
    rows written so far are kept and the worker processes are stopped (in the main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _ordered_rows(csv_path: Path, key: Sequence[str], task_keys: list[tuple[str, ...]]) -> list[Row]:
    _, raw, _ = _read_raw(csv_path)
    rank = {k: i for i, k in enumerate(task_keys)}
    n = len(task_keys)
    order = sorted(range(len(raw)), key=lambda j: (rank.get(_key_of(raw[j], key), n), j))
    return [{k: parse_cell(v) for k, v in raw[j].items()} for j in order]


def _record(
    task: dict, key: Sequence[str], outcome: tuple[str, Any, str], sink: _CsvSink, bar: Progress, label: str
) -> None:
    """Write one finished task's rows (or its error row) and advance the bar."""
    status, payload, tb = outcome
    if status == "ok":
        try:
            rows = _finish_rows(task, key, payload)
        except ValueError as exc:
            status, payload, tb = "error", _error_message(exc), ""
    if status != "ok":
        kv = ", ".join(f"{k}={task[k]!r}" for k in key)
        bar.clear()
        log.error("%s: task %s failed: %s%s", label, kv, payload, ("\n" + tb.rstrip()) if tb else "")
        rows = [_error_row(task, key, payload)]
    sink.append(rows)
    bar.update(1, failed=int(status != "ok"))


def _run_inline(todo: list[dict], worker: Worker, key, sink, bar, label) -> None:
    for task in todo:
        _record(task, key, _run_task(worker, copy.deepcopy(task)), sink, bar, label)


def _check_picklable(worker: Worker) -> None:
    try:
        pickle.dumps(worker)
    except Exception as exc:  # noqa: BLE001 - any pickling failure means the same thing
        name = getattr(worker, "__qualname__", repr(worker))
        raise EdvrpError(
            f"worker: {name} cannot be sent to worker processes ({type(exc).__name__}); "
            "use a top-level function, or processes=1"
        ) from None


def _run_pool(todo: list[dict], worker: Worker, key, n: int, sink, bar, label) -> None:
    """Run on ``n`` spawned processes, at most ``2n`` tasks in flight.

    When a worker process dies (segfault, ``os._exit``, out of memory) the pool breaks and
    every task in flight fails with it, so the culprit is unknown: those tasks are rerun
    one at a time in a one-process pool, which pins the crash on exactly the task that
    causes it (its error row says so) and lets the innocent ones finish.
    """
    _check_picklable(worker)
    pending = deque(range(len(todo)))
    deaths = 0
    while pending:
        suspects = _pool_pass(todo, worker, key, pending, n, 2 * n, sink, bar, label)
        if not suspects:
            continue
        bar.clear()
        log.warning("%s: a worker process died with %d task(s) in flight; restarting the pool and "
                    "rerunning them one at a time", label, len(suspects))
        alone = deque(sorted(suspects))
        while alone:
            for i in _pool_pass(todo, worker, key, alone, 1, 1, sink, bar, label):
                outcome = ("error", "worker process died (crash, kill or out of memory) running this task", "")
                _record(todo[i], key, outcome, sink, bar, label)
                deaths += 1
                if deaths >= _MAX_DEATHS_BEFORE_ANY_RESULT and bar.done == deaths:
                    # Nothing ever finished: the processes die on start, not on a task.
                    raise EdvrpError(
                        f"worker: {deaths} tasks killed their worker process and none finished; a report "
                        "script must guard its main() with `if __name__ == '__main__':` (processes are "
                        "spawned, which re-imports it); try processes=1 to see the error"
                    )


def _pool_pass(todo, worker, key, pending: deque, n: int, window: int, sink, bar, label) -> list[int]:
    """Run tasks from ``pending`` on a fresh pool until it is empty or the pool breaks.

    Returns the indices of the tasks lost with a broken pool (empty if none broke).
    """
    lost: list[int] = []
    with _pinned_thread_env(), cf.ProcessPoolExecutor(
        max_workers=n, mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker_process,
        initargs=(os.getpid(),),
    ) as pool:
        inflight: dict[cf.Future, int] = {}
        try:
            while pending or inflight:
                while pending and len(inflight) < window and not lost:
                    i = pending.popleft()
                    inflight[pool.submit(_run_task, worker, todo[i])] = i
                if not inflight:
                    break
                done, _ = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in done:
                    i = inflight.pop(fut)
                    try:
                        outcome = fut.result()
                    except cf.process.BrokenProcessPool:
                        lost.append(i)
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. rows that cannot be pickled
                        outcome = ("error", _error_message(exc), "")
                    _record(todo[i], key, outcome, sink, bar, label)
                if lost and not inflight:
                    break
        except BaseException:
            # Ctrl-C or SIGTERM: the tasks in flight are lost (they rerun on resume); stop their
            # processes now instead of letting them finish
            for fut in inflight:
                fut.cancel()
            for proc in list(getattr(pool, "_processes", {}).values()):
                with contextlib.suppress(Exception):
                    proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return lost


def _run_dask(todo: list[dict], worker: Worker, key, scheduler: str, sink, bar, label) -> None:
    """Submit every task to a Dask cluster and record results as they complete."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise EdvrpError(
            "scheduler: the Dask backend needs the 'distributed' package (pip install 'edvrp[dask]')"
        ) from None
    try:
        client = Client(scheduler, timeout="30s", set_as_default=False)
    except OSError as exc:
        raise EdvrpError(f"scheduler: cannot connect to {scheduler} ({_one_line(str(exc), 200)})") from None
    try:
        futures = {}
        for i, task in enumerate(todo):
            # pure=False: re-running a failed task on resume must really run it again.
            fut = client.submit(_run_task, worker, task, pure=False, key=f"edvrp-task-{i}-{os.urandom(4).hex()}")
            futures[fut] = i
        try:
            for fut in as_completed(list(futures), loop=client.loop):
                i = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker, lost connection...
                    outcome = ("error", _error_message(exc), "")
                _record(todo[i], key, outcome, sink, bar, label)
                fut.release()
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        client.close()


# ------------------------------------------------------------------------------------------------
# the report scripts' command line
# ------------------------------------------------------------------------------------------------
def run_main(main: Callable[[], int | None]) -> int:
    """Run a campaign script's ``main()``: Ctrl-C ends it with one line and exit code 130 (the rows
    written so far stay; run the same command again to resume), not a traceback."""
    try:
        return int(main() or 0)
    except KeyboardInterrupt:
        print("interrupted: the finished tasks are in the CSV; run the same command again to resume",
              file=sys.stderr)
        return 130


def _processes(text: str) -> int:
    """``--processes``: a whole number of processes, at least 1 (argparse turns the error into exit 2)."""
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of processes (an integer >= 1)")
    return int(text)


def add_campaign_args(parser: argparse.ArgumentParser, default_out: str | Path | None = None,
                      report_only: bool = False) -> argparse.ArgumentParser:
    """Add the common campaign options to a report script's parser.

    ``--processes N``, ``--scheduler tcp://HOST:PORT``, ``--out DIR`` (default
    ``default_out``), ``--csv PATH`` (default ``OUT/<name>.csv``), ``--fresh``
    and, with ``report_only``, ``--report-only`` (write the markdown from the
    existing CSV). Turn the parsed namespace into :func:`run_campaign` keywords
    with :func:`campaign_kwargs`.
    """
    g = parser.add_argument_group("campaign")
    if report_only:
        g.add_argument("--report-only", action="store_true", help="write the markdown from the existing CSV")
    g.add_argument("--processes", type=_processes, default=None, metavar="N",
                   help=f"worker processes (default: available cores, {available_cores()} here; 1 = in-process)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the tasks on this Dask scheduler instead of local processes")
    g.add_argument("--out", type=Path, default=None if default_out is None else Path(default_out), metavar="DIR",
                   help="output directory for the CSV, tables and figures"
                        + (f" (default {default_out})" if default_out else ""))
    g.add_argument("--csv", type=Path, default=None, metavar="PATH",
                   help="the results CSV (default: OUT/<name>.csv); existing rows are reused (resume)")
    g.add_argument("--fresh", action="store_true",
                   help="ignore existing rows: move the CSV to <csv>.bak and rerun every task")
    return parser


def campaign_kwargs(args: argparse.Namespace, csv_name: str = "results.csv") -> dict[str, Any]:
    """``run_campaign`` keywords (csv_path, processes, scheduler, fresh) from parsed args.

    ``csv_path`` is ``--csv`` if given, else ``--out``/``csv_name``.
    """
    csv_path = getattr(args, "csv", None)
    if csv_path is None:
        out = getattr(args, "out", None)
        if out is None:
            raise EdvrpError("--out: give an output directory or --csv PATH")
        csv_path = Path(out) / csv_name
    return {
        "csv_path": Path(csv_path),
        "processes": getattr(args, "processes", None),
        "scheduler": getattr(args, "scheduler", None),
        "fresh": bool(getattr(args, "fresh", False)),
    }
