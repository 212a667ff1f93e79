"""``gaitbench run``: plan the jobs of a suite, execute them, keep the results table.

The table is rewritten (atomically) by this process after every finished job, so Ctrl-C or
a kill leaves every finished run in it, and a rerun skips them. A row counts as finished
only while it still stands for its run: its scenario's digest (``Scenario.digest``) equals
that of the scenario now selected, the digest of the code that computed it
(``code_digest``: the problem, the method and its guesses' methods, the package versions)
equals that of the code now installed, and its MCAP log, when it names one, is there and
reads back; otherwise the run is done again and says why. Jobs run in this process
(--jobs 1), in local worker processes (--jobs N) or on a Dask cluster (--executor dask).
One command writes a directory at a time (``paths.directory_lock``).
"""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from .code_digest import label_digest
from .errors import UsageError
from .executors import check, stream
from .jobs import Job, log_file, plan_jobs, run_job
from .paths import directory_lock, not_its_log, output_dir
from .results import frame, read_results, run_id, upsert, write_results
from .results import unfinished as unfinished_tables
from .specs import SPECS, MethodLabel, guess_chain, split_labels

if TYPE_CHECKING:
    import pandas as pd


def _run_key(lab: MethodLabel) -> tuple:
    """What makes two labels the same run: method, built options and guess label.

    Raises:
        MethodError: the label's overrides do not build its options.
    """
    from .specs import build_options

    return lab.method, lab.guess_from, build_options(lab)


def _same_run(key: tuple, others: list[tuple[tuple, str]], label: str) -> str | None:
    """The first of ``others`` (run key, label) with ``key`` under another label."""
    return next((text for k, text in others if k == key and text != label), None)


def _labels(methods: str | None, defaults: tuple[str, ...], err: TextIO) -> list[MethodLabel]:
    """Labels to run; a default label whose method is not installed is skipped with a note,
    an explicitly requested one is an error."""
    from gaitbench.methods import available
    from gaitbench.methods.registry import MethodError

    explicit = methods is not None
    labels = split_labels(methods if explicit else ",".join(defaults))
    have = set(available())
    out = []
    seen: list[tuple[tuple, str]] = []  # (run key, label); keys hold dicts, so no dict
    for lab in labels:
        if lab.method not in have:
            msg = (f"method {lab.method!r} (label {lab.label!r}) is not available; "
                   f"registered methods: {sorted(have)}")
            if explicit:
                raise MethodError(msg)
            print(f"gaitbench: note: {msg}; skipped", file=err)
            continue
        key = _run_key(lab)  # bad overrides stop here, before any run
        same = _same_run(key, seen, lab.label)
        if same:
            raise UsageError(f"method labels {same!r} and {lab.label!r} are the same run "
                             "(the same method, options and guess); keep one")
        seen.append((key, lab.label))
        out.append(lab)
    if not out:
        raise UsageError("no method to run")
    keys: dict[str, str] = {}
    for lab in out:  # run ids clean a label's punctuation: two labels must not meet there
        key = run_id("", lab.label)
        if key in keys and keys[key] != lab.label:
            raise UsageError(f"method labels {keys[key]!r} and {lab.label!r} would share one "
                             "results row and log; write the overrides the same way")
        keys[key] = lab.label
    return _with_guesses(out, err)


def _with_guesses(labels: list[MethodLabel], err: TextIO) -> list[MethodLabel]:
    """``labels`` with the labels they take their guesses from put before them: a guess run
    is solved anyway, so it is recorded as a row of its own (and resumed like any other)."""
    out: list[MethodLabel] = []
    for lab in labels:
        for item in reversed(guess_chain(lab)):
            if item.label not in {o.label for o in out}:
                if item is not lab and item not in labels:
                    print(f"gaitbench: note: {lab.label!r} takes its guess from "
                          f"{item.label!r}; added to the selection", file=err)
                out.append(item)
    return out


def status_line(done: int, total: int, row: dict[str, Any]) -> str:
    """One line per finished run."""
    def f(key, fmt):
        v = row.get(key)
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    word = "ok" if row.get("success") else "FAIL"
    tail = f"  ({row['message']})" if not row.get("success") and row.get("message") else ""
    if row.get("success") and row.get("feasible") is False:
        tail = f"  (converged, infeasible: {row.get('failed_checks')})"
    if row.get("success") and not row.get("log") and row.get("message"):
        tail = f"  ({row['message']})"  # the run has no log: say why now, not at --recheck
    return (f"[{done:>{len(str(total))}}/{total}] {row['scenario']:<20} {row['method']:<24} "
            f"{word:<4} {str(row.get('status'))[:24]:<24} E={f('energy_J', '.2f')} J "
            f"viol={f('max_violation', '.1e')} t={f('total_s', '.1f')} s{tail}")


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
    for job_rows in stream(run_job, jobs, workers=workers, executor=executor,
                           scheduler=scheduler):
        df = upsert(df, job_rows)
        write_results(out, df)
        for row in job_rows:
            rows.append(row)
            if on_row:
                on_row(row)
    return rows


def finished_runs(finished, out: Path, digests: dict[str, str], wanted: set[str],
                  note: TextIO, code: dict[str, str] | None = None
                  ) -> tuple[set[str], dict[str, str]]:
    """(run ids to skip, run id -> log path) from the rows of ``finished``.

    A row of a selected scenario is finished only when its scenario_hash equals
    ``digests[scenario]``, its code_digest equals ``code[method label]`` (labels not in
    ``code`` are not checked) and its log (if the row names one) passes ``logs.check``; the
    others are run again (as a row when their run id is in ``wanted``, which says so on
    ``note``; else only if a wanted run takes its guess from them). Rows of other scenarios
    are left alone.
    """
    from gaitbench.logs import LogError, check

    code = code or {}
    done, logs = set(), {}
    for rid, name, digest, log, label, made_by, commit in zip(
            finished["run_id"], finished["scenario"], finished["scenario_hash"],
            finished["log"], finished["method"], finished["code_digest"], finished["commit"],
            strict=True):
        if not isinstance(rid, str):
            continue
        why = ""
        if (isinstance(name, str) and name in digests
                and not (isinstance(digest, str) and digest == digests[name])):
            why = ("its scenario has changed since" if isinstance(digest, str) and digest
                   else "it has no scenario digest (an older results table, or its "
                   "scenario could not be read)")
        elif isinstance(label, str) and label in code and not (isinstance(made_by, str)
                                                                and made_by == code[label]):
            at = f" (it was run at commit {commit})" if isinstance(commit, str) and commit \
                else ""
            why = (f"the code or package versions it depends on have changed since{at}"
                   if isinstance(made_by, str) and made_by
                   else "it has no code digest (an older results table)")
        elif isinstance(log, str) and log and name in digests and label in code:
            try:  # only rows this selection runs or takes guesses from (about 10 ms a log)
                why = not_its_log(check(out / log), name, made_by)
            except LogError as exc:
                why = f"its log cannot be read ({exc})"
        if why:
            if rid in wanted:
                print(f"gaitbench run: {rid}: running again: {why}", file=note, flush=True)
            continue
        done.add(rid)
        if isinstance(log, str) and log:
            logs[rid] = log
    return done, logs


def _same_as_recorded(labels: list[MethodLabel], df: pd.DataFrame, out: Path) -> None:
    """Refuse a label that builds the same run as another label already in the results
    directory (``collocation-hard-hs:N=010`` beside ``...:N=10``): it would be solved
    again as a second column of the same method. Labels in the table that no longer
    parse are left alone."""
    from .specs import parse_label

    mine = [(_run_key(lab), lab.label) for lab in labels]
    for text in dict.fromkeys(df["method"].dropna().astype(str)) if len(df) else ():
        try:
            key = _run_key(parse_label(text))
        except Exception:  # a label of older code: nothing to compare with
            continue
        same = _same_run(key, mine, text)
        if same:
            raise UsageError(f"method label {same!r} is the same run as {text!r}, "
                             f"already in {out}; use {text!r}")


def run_suite(args, out_stream: TextIO | None = None, err: TextIO | None = None) -> int:
    """The ``gaitbench run`` command (args from cli); streams default to stdout/stderr."""
    out_stream = out_stream or sys.stdout
    err = err or sys.stderr
    from .suites import select

    check(args.jobs, args.executor, args.scheduler)
    sel = select(args.targets)
    labels = _labels(args.methods, sel.methods, err)
    dry = getattr(args, "dry_run", False)
    out = output_dir(args.out or Path("runs") / sel.name, "--out", create=not dry)
    with contextlib.ExitStack() as held:
        if not dry:  # one writing command per directory; a dry run only reads
            held.enter_context(directory_lock(out))
            _remove_fragments(out, out_stream)
        return _run_in(args, sel, labels, out, dry, out_stream)


def _remove_fragments(out: Path, note: TextIO) -> None:
    """Delete the temporary files that a killed command was writing: logs
    (``logs/.NAME.PID.HEX.part``, ``logs.writer.write_log``) and the results table
    (``.results.csv.*.tmp``, ``results.write_results``). The directory is held, so no live
    command is writing them."""
    from gaitbench.logs.writer import unfinished as unfinished_logs

    fragments = [*unfinished_tables(out), *unfinished_logs(out / "logs")]
    for path in fragments:
        path.unlink(missing_ok=True)
    if fragments:
        print(f"gaitbench run: removed {len(fragments)} unfinished file(s) left by a "
              f"killed run (e.g. {fragments[0].name})", file=note)


def _check_log_paths(jobs: list[Job], out: Path) -> None:
    """Refuse, before anything is solved, a run whose log name is taken by something that
    is not a file (a directory, say): the log would land inside it, or be lost."""
    for job in jobs:
        for label in job.record:
            path = log_file(out, run_id(job.scenario, label))
            if path.exists() and not path.is_file():
                raise UsageError(f"{path}: is where the log of run {run_id(job.scenario, label)}"
                                 " goes, but it is not a file; move it away and run again")


def _run_in(args, sel, labels: list[MethodLabel], out: Path, dry: bool,
            out_stream: TextIO) -> int:
    """``run_suite`` once its directory is held."""
    df = read_results(out) if out.is_dir() else frame([])
    _same_as_recorded(labels, df, out)
    finished = df if args.retry_failed is False else df[df["success"].fillna(False)]
    scen = [(ref, sc.name) for ref, sc in sel.scenarios]
    wanted = {run_id(name, lab.label) for _, name in scen for lab in labels}
    lookup = SPECS | {lab.label: lab for lab in labels}
    done, logs = finished_runs(finished, out, {sc.name: sc.digest() for _, sc in sel.scenarios},
                               wanted, out_stream,
                               {c.label: label_digest(c.label, lookup) for lab in labels
                                for c in guess_chain(lab, lookup)})
    jobs = plan_jobs(scen, labels, str(out), done, lookup, logs)
    _check_log_paths(jobs, out)
    total = sum(len(j.record) for j in jobs)
    skipped = len(scen) * len(labels) - total
    print(f"gaitbench run: {sel.name}: {len(scen)} scenario(s) x {len(labels)} method(s), "
          f"{total} to run, {skipped} already finished -> {out}", file=out_stream, flush=True)
    if dry:
        for job in jobs:
            guesses = [g.label for g in job.labels if g.label not in job.record]
            extra = f" (first solving {', '.join(guesses)} for its guess)" if guesses else ""
            for label in job.record:
                print(f"  would run {run_id(job.scenario, label)}{extra}", file=out_stream)
        print("gaitbench run: --dry-run: nothing run, nothing written", file=out_stream)
        return 0
    count = 0

    def on_row(row):
        nonlocal count
        count += 1
        if not args.quiet:
            print(status_line(count, total, row), file=out_stream, flush=True)

    rows = execute(jobs, out, workers=args.jobs, executor=args.executor,
                   scheduler=args.scheduler, on_row=on_row)
    # the exit code speaks for the whole selection, resumed runs included
    table = read_results(out)
    failed = int((~table[table["run_id"].isin(wanted)]["success"].fillna(False)).sum())
    print(f"gaitbench run: {len(rows)} run(s) now, {failed} of {len(wanted)} failed in the "
          f"selection; results in {out / 'results.csv'}", file=out_stream, flush=True)
    ref = sel.reference if sel.reference in {lab.label for lab in labels} else None
    print(f"gaitbench run: tables: gaitbench report {out}"
          + (f" --reference {ref}" if ref else ""), file=out_stream, flush=True)
    return 1 if failed else 0
