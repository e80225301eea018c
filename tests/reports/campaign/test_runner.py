"""reports.campaign.runner: backends agree, resume skips done work, errors become rows, one writer per CSV."""

from __future__ import annotations

import argparse
import fcntl
import logging
import os
from pathlib import Path

import pytest

from instances.errors import EdvrpError
from reports.campaign import add_campaign_args, campaign_kwargs, read_rows, run_campaign
from reports.campaign.runner import lock_path

KEY = ("x", "method")


# Workers must be top-level functions so spawned processes can import them.
def square_worker(task: dict) -> list[dict]:
    """Two rows per task; appends one line per call to ``task['calls']``."""
    with open(task["calls"], "a") as fh:
        fh.write(f"{task['x']}\n")
    x = task["x"]
    if task.get("fail_on") == x:
        raise ValueError(f"boom at {x}\nsecond line")
    rows = []
    for rep in range(2):
        row = {"x": x, "method": task["method"], "rep": rep, "sq": x * x + rep, "half": x / 3,
               "name": f"n|{x}", "even": x % 2 == 0}
        if task.get("extra_from") is not None and x >= task["extra_from"]:
            row["late"] = 10 * x  # a column that appears only in later tasks
        rows.append(row)
    return rows


def thread_env_worker(task: dict) -> list[dict]:
    return [{"x": task["x"], "method": task["method"], "omp": os.environ.get("OMP_NUM_THREADS")}]


def dying_worker(task: dict) -> list[dict]:
    if task["x"] == 1:
        os._exit(3)  # the process dies without a Python exception
    return [{"x": task["x"], "method": task["method"], "ok": True}]


def no_key_worker(task: dict) -> list[dict]:
    return [{"value": task["x"] + 0.5}]  # key fields filled in by the runner


def make_tasks(calls: Path, n: int = 6, **extra) -> list[dict]:
    return [{"x": x, "method": "m", "calls": str(calls), **extra} for x in range(n)]


def n_calls(calls: Path) -> list[int]:
    return [int(v) for v in calls.read_text().split()] if calls.exists() else []


def check_square_rows(rows: list[dict], xs) -> None:
    assert [(r["x"], r["rep"]) for r in rows] == [(x, rep) for x in xs for rep in (0, 1)]
    for r in rows:
        assert r["sq"] == r["x"] ** 2 + r["rep"] and isinstance(r["sq"], int)
        assert r["half"] == r["x"] / 3 and isinstance(r["half"], float)  # exact float round trip
        assert r["name"] == f"n|{r['x']}" and r["even"] is (r["x"] % 2 == 0)
        assert r["method"] == "m"


def test_in_process_and_two_processes_give_identical_rows(tmp_path):
    calls = tmp_path / "calls.txt"
    a = run_campaign(make_tasks(calls), square_worker, tmp_path / "a.csv", KEY, processes=1)
    b = run_campaign(make_tasks(calls), square_worker, tmp_path / "b.csv", KEY, processes=2)
    check_square_rows(a, range(6))
    assert a == b
    assert sorted(n_calls(calls)) == sorted(list(range(6)) * 2)
    back = read_rows(tmp_path / "b.csv")
    assert back != [] and sorted(map(str, back)) == sorted(map(str, a))


def test_pool_workers_pin_blas_threads(tmp_path, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "7")
    rows = run_campaign([{"x": i, "method": "env"} for i in range(2)], thread_env_worker,
                        tmp_path / "env.csv", KEY, processes=2)
    assert [r["omp"] for r in rows] == [1, 1]
    assert os.environ["OMP_NUM_THREADS"] == "7"  # the parent's environment is restored


def test_resume_skips_done_tasks_and_recovers_from_a_truncated_line(tmp_path):
    calls, out = tmp_path / "calls.txt", tmp_path / "r.csv"
    run_campaign(make_tasks(calls)[:3], square_worker, out, KEY, processes=1)
    assert n_calls(calls) == [0, 1, 2]
    rows = run_campaign(make_tasks(calls), square_worker, out, KEY, processes=1)
    assert n_calls(calls) == [0, 1, 2, 3, 4, 5]  # the first three were not recomputed
    check_square_rows(rows, range(6))

    # A crash mid-write: the last row (task 5, rep 1) is cut. Task 5 must run again, whole.
    data = out.read_bytes()
    out.write_bytes(data[:-7])
    rows = run_campaign(make_tasks(calls), square_worker, out, KEY, processes=1)
    assert n_calls(calls) == [0, 1, 2, 3, 4, 5, 5]
    check_square_rows(rows, range(6))
    assert out.read_text().endswith("\n") and len(out.read_text().splitlines()) == 1 + 12

    # Cut inside the first row of task 5: task 4 just before it is whole and stays done.
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:-2]) + lines[-2][:3])
    rows = run_campaign(make_tasks(calls), square_worker, out, KEY, processes=1)
    assert n_calls(calls) == [0, 1, 2, 3, 4, 5, 5, 5]
    check_square_rows(rows, range(6))

    # Nothing left to do: no calls, same rows.
    again = run_campaign(make_tasks(calls), square_worker, out, KEY, processes=2)
    assert n_calls(calls) == [0, 1, 2, 3, 4, 5, 5, 5] and again == rows


def test_fresh_reruns_everything_and_keeps_a_backup(tmp_path):
    calls, out = tmp_path / "calls.txt", tmp_path / "r.csv"
    run_campaign(make_tasks(calls, 2), square_worker, out, KEY, processes=1)
    rows = run_campaign(make_tasks(calls, 2), square_worker, out, KEY, processes=1, fresh=True)
    assert n_calls(calls) == [0, 1, 0, 1]
    check_square_rows(rows, range(2))
    assert read_rows(out.with_name("r.csv.bak")) == rows


def test_failing_task_gives_an_error_row_and_is_retried_on_resume(tmp_path, caplog, capsys):
    calls, out = tmp_path / "calls.txt", tmp_path / "e.csv"
    with caplog.at_level(logging.ERROR, logger="reports.campaign"):
        rows = run_campaign(make_tasks(calls, fail_on=3), square_worker, out, KEY, processes=2, desc="t")
    err = [r for r in rows if r["error"]]
    assert [(r["x"], r["error"]) for r in err] == [(3, "ValueError: boom at 3 second line")]
    assert err[0]["sq"] is None
    check_square_rows([r for r in rows if not r["error"]], [0, 1, 2, 4, 5])
    assert "x=3" in caplog.text and "boom at 3" in caplog.text
    assert "1 failed" in capsys.readouterr().err

    # Resume retries only the failed task and replaces its error row.
    rows = run_campaign(make_tasks(calls), square_worker, out, KEY, processes=1)
    assert sorted(n_calls(calls)) == [0, 1, 2, 3, 3, 4, 5]
    assert all(r["error"] is None for r in rows)
    check_square_rows(rows, range(6))
    assert "0 failed" in capsys.readouterr().err


def test_dead_worker_process_is_an_error_row_not_a_dead_campaign(tmp_path, caplog):
    tasks = [{"x": x, "method": "die"} for x in range(4)]
    with caplog.at_level(logging.WARNING, logger="reports.campaign"):
        rows = run_campaign(tasks, dying_worker, tmp_path / "d.csv", KEY, processes=2)
    assert [r["x"] for r in rows] == [0, 1, 2, 3]
    assert [r["x"] for r in rows if r["error"]] == [1]
    assert "worker process died" in rows[1]["error"]
    assert all(r["ok"] is True for r in rows if r["x"] != 1)
    assert "restarting the pool" in caplog.text and "x=1" in caplog.text


def test_new_column_rewrites_the_header(tmp_path):
    calls, out = tmp_path / "calls.txt", tmp_path / "c.csv"
    rows = run_campaign(make_tasks(calls, 4, extra_from=2), square_worker, out, KEY, processes=1)
    lines = out.read_text().splitlines()
    assert lines[0].split(",")[:2] == ["x", "method"] and lines[0].endswith(",late")
    assert len({len(line.split(",")) for line in lines}) == 1
    assert [r["late"] for r in rows] == [None, None, None, None, 20, 20, 30, 30]


def test_missing_key_fields_are_filled_from_the_task(tmp_path):
    rows = run_campaign([{"x": 2, "method": "k"}], no_key_worker, tmp_path / "k.csv", KEY, processes=1)
    assert rows == [{"x": 2, "method": "k", "value": 2.5}]


def test_bad_input_is_an_edvrp_error(tmp_path):
    out = tmp_path / "b.csv"
    with pytest.raises(EdvrpError, match=r"tasks\[1\]: same key"):
        run_campaign([{"x": 1, "method": "m"}] * 2, no_key_worker, out, KEY)
    with pytest.raises(EdvrpError, match=r"tasks\[0\]: missing key field\(s\) method"):
        run_campaign([{"x": 1}], no_key_worker, out, KEY)
    with pytest.raises(EdvrpError, match="processes"):
        run_campaign([{"x": 1, "method": "m"}], no_key_worker, out, KEY, processes=0)
    with pytest.raises(EdvrpError, match="worker: .*cannot be sent"):
        run_campaign([{"x": i, "method": "m"} for i in range(2)], lambda t: [t], out, KEY, processes=2)
    with pytest.raises(EdvrpError, match="key: must be a sequence"):
        run_campaign([{"x": 1}], no_key_worker, out, "x")


def test_one_campaign_per_csv_at_a_time(tmp_path):
    out = tmp_path / "l.csv"
    with open(lock_path(out), "a+") as held:  # another writer holds the CSV's lock
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write("12345")
        held.flush()
        with pytest.raises(EdvrpError, match="another campaign is writing .* by process 12345"):
            run_campaign([{"x": 1, "method": "m"}], no_key_worker, out, KEY, processes=1)
        fcntl.flock(held, fcntl.LOCK_UN)
    assert run_campaign([{"x": 1, "method": "m"}], no_key_worker, out, KEY, processes=1)[0]["value"] == 1.5
    assert not out.with_name("l.csv.lock").exists()


def test_csv_without_the_key_columns_is_refused(tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("a,b\n1,2\n")
    with pytest.raises(EdvrpError, match="no column.*method"):
        run_campaign([{"x": 1, "method": "m"}], no_key_worker, out, KEY, processes=1)


def test_dask_backend_gives_the_same_rows_and_resumes(tmp_path):
    from distributed import LocalCluster

    calls = tmp_path / "calls.txt"
    local = run_campaign(make_tasks(calls, 4, fail_on=2), square_worker, tmp_path / "l.csv", KEY, processes=1)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        out = tmp_path / "d.csv"
        run_campaign(make_tasks(calls, 2), square_worker, out, KEY, scheduler=cluster.scheduler_address)
        rows = run_campaign(make_tasks(calls, 4, fail_on=2), square_worker, out, KEY,
                            scheduler=cluster.scheduler_address)
    assert rows == local
    assert sorted(n_calls(calls)) == [0, 0, 1, 1, 2, 2, 3, 3]  # 2 local + 2 then 2 more on Dask


def test_dask_backend_without_distributed_is_a_clear_error(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)  # makes `import distributed` fail
    with pytest.raises(EdvrpError, match=r"scheduler: .*pip install 'edvrp\[dask\]'"):
        run_campaign([{"x": 1, "method": "m"}], no_key_worker, tmp_path / "n.csv", KEY, scheduler="tcp://h:1")


def test_cli_helpers(tmp_path):
    parser = add_campaign_args(argparse.ArgumentParser(), default_out=tmp_path / "out")
    kw = campaign_kwargs(parser.parse_args([]), "gaps.csv")
    assert kw == {"csv_path": tmp_path / "out" / "gaps.csv", "processes": None, "scheduler": None, "fresh": False}
    args = parser.parse_args(["--processes", "3", "--scheduler", "tcp://h:8786", "--csv", "x.csv", "--fresh"])
    assert campaign_kwargs(args) == {"csv_path": Path("x.csv"), "processes": 3, "scheduler": "tcp://h:8786",
                                     "fresh": True}
    with pytest.raises(SystemExit):
        parser.parse_args(["--processes", "0"])


@pytest.mark.slow
def test_dask_backend_on_worker_processes(tmp_path):
    from distributed import LocalCluster

    calls = tmp_path / "calls.txt"
    local = run_campaign(make_tasks(calls, 4, fail_on=1), square_worker, tmp_path / "l.csv", KEY, processes=1)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        rows = run_campaign(make_tasks(calls, 4, fail_on=1), square_worker, tmp_path / "d.csv", KEY,
                            scheduler=cluster.scheduler_address)
    assert cluster.scheduler_address.startswith("tcp://")
    assert rows == local
