"""``python -m reports.campaign``: run, resume and inspect experiment campaigns.

Running
    Every study is a campaign script with the shared options of
    :func:`reports.campaign.add_campaign_args`::

        python -m reports.studies.<study> [its options] [--processes N] [--scheduler tcp://HOST:PORT]
                                          [--out DIR] [--csv PATH] [--fresh]

    ``python -m reports.campaign studies`` lists them. Rows are appended to the
    CSV as each task finishes; worker processes end with their parent (Ctrl-C,
    SIGTERM or SIGKILL of the campaign: within a second).

Resuming
    Run the same command again: every task whose key already has a row is
    skipped, error rows are retried, a partial last line from a crash is
    dropped. ``--fresh`` starts over (the old CSV is kept as ``<csv>.bak``). A
    lock file ``<csv>.lock`` (the writer's process id) stops two campaigns from
    writing one CSV; one left by a process that died is taken over with a
    warning.

Inspecting
    ``python -m reports.campaign status CSV [--key farm,objective]``: rows, tasks
    done, error rows (and their messages), the lock's holder, the columns.
"""

from __future__ import annotations

import argparse
import pkgutil
import sys
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from reports.campaign.runner import ERROR_COLUMN, lock_holder, lock_path, read_rows


def _studies() -> list[str]:
    import reports.studies as studies

    return sorted(m.name for m in pkgutil.iter_modules(studies.__path__))


def cmd_studies(args: argparse.Namespace) -> int:
    import importlib

    for name in _studies():
        doc = (importlib.import_module(f"reports.studies.{name}").__doc__ or "").strip().splitlines()
        print(f"python -m reports.studies.{name:<18} {doc[0] if doc else ''}")
    return 0


def cmd_status(args: argparse.Namespace) -> int:
    path = Path(args.csv)
    if not path.exists():
        print(f"{path}: no such file (the campaign has not run yet)", file=sys.stderr)
        return 2
    rows = read_rows(path)
    errors = [r for r in rows if r.get(ERROR_COLUMN)]
    columns = list(rows[0]) if rows else []
    print(f"{path}: {len(rows)} row(s), {len(errors)} error row(s), last written "
          f"{time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(path.stat().st_mtime))}")
    if args.key:
        key = [k.strip() for k in args.key.split(",") if k.strip()]
        missing = [k for k in key if k not in columns]
        if missing:
            print(f"--key: {path} has no column(s) {', '.join(missing)}", file=sys.stderr)
            return 2
        done = {tuple(r[k] for k in key) for r in rows if not r.get(ERROR_COLUMN)}
        failed = {tuple(r[k] for k in key) for r in errors} - done
        print(f"tasks by ({', '.join(key)}): {len(done)} done, {len(failed)} failed (retried on resume)")
    for message, n in Counter(str(r[ERROR_COLUMN]) for r in errors).most_common(5):
        print(f"  error x{n}: {message}")
    pid, alive = lock_holder(path)
    lock = lock_path(path)
    if not lock.exists():
        print("lock: none (no campaign is writing it)")
    elif pid is None:
        print(f"lock: {lock} (no process id in it)")
    else:
        print(f"lock: {lock}, process {pid} " + ("running: a campaign is writing it" if alive else
                                                  "dead: stale, taken over by the next run"))
    print("columns: " + ", ".join(columns))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m reports.campaign", description=__doc__.split("\n\n")[0],
                                epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("studies", help="list the campaign scripts (python -m reports.studies.<name>)")
    s.set_defaults(func=cmd_studies)
    st = sub.add_parser("status", help="inspect a campaign's CSV: rows, tasks done, errors, lock")
    st.add_argument("csv", metavar="CSV")
    st.add_argument("--key", default=None, help="comma-separated key columns, e.g. farm,objective")
    st.set_defaults(func=cmd_status)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
