"""``gaitbench run``: plan the jobs of a suite, execute them, keep the results table.

The table is rewritten (atomically) by this process after every finished job, so Ctrl-C or
a kill leaves every finished run in it, and a rerun skips them. Jobs run in this process
(--jobs 1), in local worker processes (--jobs N) or on a Dask cluster (--executor dask).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TextIO

from .errors import UsageError
from .jobs import Job, plan_jobs, run_job
from .results import read_results, upsert, write_results
from .specs import SPECS, MethodLabel, split_labels


def _labels(methods: str | None, defaults: tuple[str, ...], err: TextIO) -> list[MethodLabel]:
    """Labels to run; a default label whose method is not installed is skipped with a note,
    an explicitly requested one is an error."""
    from gaitbench.methods import available
    from gaitbench.methods.registry import MethodError

    explicit = methods is not None
    labels = split_labels(methods if explicit else ",".join(defaults))
    have = set(available())
    out = []
    for lab in labels:
        if lab.method not in have:
            msg = (f"method {lab.method!r} (label {lab.label!r}) is not available; "
                   f"registered methods: {sorted(have)}")
            if explicit:
                raise MethodError(msg)
            print(f"gaitbench: note: {msg}; skipped", file=err)
            continue
        from .specs import build_options

        build_options(lab)  # bad overrides stop here, before any run
        out.append(lab)
    if not out:
        raise UsageError("no method to run")
    return out


def status_line(done: int, total: int, row: dict[str, Any]) -> str:
    """One line per finished run."""
    def f(key, fmt):
        v = row.get(key)
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    word = "ok" if row.get("success") else "FAIL"
    tail = f"  ({row['message']})" if not row.get("success") and row.get("message") else ""
    return (f"[{done:>{len(str(total))}}/{total}] {row['scenario']:<20} {row['method']:<24} "
            f"{word:<4} {str(row.get('status'))[:24]:<24} E={f('energy_J', '.2f')} J "
            f"viol={f('max_violation', '.1e')} t={f('total_s', '.1f')} s{tail}")


def _local(jobs: list[Job], workers: int) -> Iterator[list[dict[str, Any]]]:
    if workers <= 1:
        for job in jobs:
            yield run_job(job)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # fork: workers inherit the imported model and registered methods (no re-import cost)
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        futures = [pool.submit(run_job, job) for job in jobs]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _dask(jobs: list[Job], scheduler: str | None, workers: int) -> Iterator[list[dict]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise UsageError("--executor dask needs dask[distributed]: pip install "
                         "'gaitbench[dask]'") from None
    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="20s")
    else:
        cluster = LocalCluster(n_workers=max(workers, 1), threads_per_worker=1,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    try:
        futures = [client.submit(run_job, job, pure=False) for job in jobs]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def execute(
    jobs: list[Job], out: Path, *, workers: int = 1, executor: str = "local",
    scheduler: str | None = None, on_row: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run jobs and upsert their rows into out/results.csv as each job finishes.

    Returns:
        The rows of this call's runs.
    """
    df = read_results(out)
    rows: list[dict[str, Any]] = []
    stream = _dask(jobs, scheduler, workers) if executor == "dask" else _local(jobs, workers)
    for job_rows in stream:
        df = upsert(df, job_rows)
        write_results(out, df)
        for row in job_rows:
            rows.append(row)
            if on_row:
                on_row(row)
    return rows


def run_suite(args, out_stream: TextIO | None = None, err: TextIO | None = None) -> int:
    """The ``gaitbench run`` command (args from cli); streams default to stdout/stderr."""
    out_stream = out_stream or sys.stdout
    err = err or sys.stderr
    from .suites import select

    if args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.scheduler and args.executor != "dask":
        raise UsageError("--scheduler needs --executor dask")
    sel = select(args.targets)
    labels = _labels(args.methods, sel.methods, err)
    out = Path(args.out or Path("runs") / sel.name)
    out.mkdir(parents=True, exist_ok=True)
    df = read_results(out)
    finished = df if args.retry_failed is False else df[df["success"].fillna(False)]
    done = set(finished["run_id"].dropna())
    scen = [(ref, sc.name) for ref, sc in sel.scenarios]
    jobs = plan_jobs(scen, labels, str(out), done, SPECS | {lab.label: lab for lab in labels})
    total = sum(len(j.record) for j in jobs)
    skipped = len(scen) * len(labels) - total
    print(f"gaitbench run: {sel.name}: {len(scen)} scenario(s) x {len(labels)} method(s), "
          f"{total} to run, {skipped} already finished -> {out}", file=out_stream, flush=True)
    count = 0

    def on_row(row):
        nonlocal count
        count += 1
        if not args.quiet:
            print(status_line(count, total, row), file=out_stream, flush=True)

    rows = execute(jobs, out, workers=args.jobs, executor=args.executor,
                   scheduler=args.scheduler, on_row=on_row)
    # the exit code speaks for the whole selection, resumed runs included
    from .results import run_id

    wanted = {run_id(name, lab.label) for _, name in scen for lab in labels}
    table = read_results(out)
    failed = int((~table[table["run_id"].isin(wanted)]["success"].fillna(False)).sum())
    print(f"gaitbench run: {len(rows)} run(s) now, {failed} of {len(wanted)} failed in the "
          f"selection; results in {out / 'results.csv'}", file=out_stream, flush=True)
    return 1 if failed else 0
