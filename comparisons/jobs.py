"""One unit of work: a scenario and the method labels run together in one worker.

A label that takes another label's result as its guess (PMP from collocation-paper) runs in
the same job, after it; when that guess run has already finished in the results directory,
its result is read back from its MCAP log instead of being solved again (``guess``). Jobs
are plain picklable data so local processes and Dask workers can run them; ``run_job``
returns the results rows and writes the MCAP logs itself.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from .code_digest import label_digest
from .environment import environment
from .results import make_row, run_id
from .specs import MethodLabel, guess_chain


@dataclass(frozen=True)
class Job:
    """Runs of one scenario executed in order by one worker."""

    scenario_ref: str
    """Paper scenario name or absolute path of a scenario file."""
    scenario: str
    """Scenario name (for rows of runs that fail before the problem is built)."""
    labels: tuple[MethodLabel, ...]
    """Labels to run, dependencies first."""
    record: tuple[str, ...]
    """Labels whose runs become rows (the others only provide a guess)."""
    out: str
    """Results directory; logs go to out/logs/<run_id>.mcap."""
    guess_logs: tuple[tuple[str, str], ...] = ()
    """(label, log path) of finished guess runs read back instead of solved again."""


def plan_jobs(
    scenarios: list[tuple[str, str]], labels: list[MethodLabel], out: str,
    done: set[str], lookup: dict[str, MethodLabel], logs: dict[str, str] | None = None,
) -> list[Job]:
    """Jobs for scenarios x labels, leaving out finished runs (run ids in ``done``).

    Args:
        scenarios: (reference, name) pairs.
        labels: labels to record.
        out: results directory.
        done: run ids already in the results table.
        lookup: every label by name, to resolve ``guess_from`` outside the selection.
        logs: run id -> log path of finished runs; a finished guess run with a log is read
            back from it rather than solved again.
    """
    logs = logs or {}
    groups: dict[str, list[MethodLabel]] = {}
    for lab in labels:
        chain = guess_chain(lab, lookup)
        groups.setdefault(chain[-1].label, [])
        for item in reversed(chain):
            if item not in groups[chain[-1].label]:
                groups[chain[-1].label].append(item)
    wanted = {lab.label for lab in labels}
    jobs = []
    for ref, name in scenarios:
        for group in groups.values():
            record = tuple(g.label for g in group
                           if g.label in wanted and run_id(name, g.label) not in done)
            if not record:
                continue
            last = max(i for i, g in enumerate(group) if g.label in record)
            needed = _needed(group[: last + 1], record)
            reuse = {g.label: logs[run_id(name, g.label)] for g in group
                     if g.label in needed and g.label not in record
                     and run_id(name, g.label) in done and run_id(name, g.label) in logs}
            run = tuple(g for g in group[: last + 1]
                        if g.label in needed and g.label not in reuse)
            jobs.append(Job(ref, name, run, record, out, tuple(reuse.items())))
    return jobs


def _needed(group: list[MethodLabel], record: tuple[str, ...]) -> set[str]:
    """Labels of ``group`` that the recorded ones are or take their guesses from."""
    by = {g.label: g for g in group}
    need: set[str] = set()
    for label in record:
        while label and label not in need:
            need.add(label)
            label = by[label].guess_from if label in by else None
    return need


def _scenario(ref: str):
    from gaitbench.problems import PAPER_SCENARIOS, load_scenario, paper_scenario

    return paper_scenario(ref) if ref in PAPER_SCENARIOS else load_scenario(ref)


def _problem(ref: str, scenario):
    from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem

    return paper_problem(ref) if ref in PAPER_SCENARIOS else Problem(scenario)


def log_file(out: Path, run: str) -> Path:
    """Where the log of run id ``run`` goes in results directory ``out``."""
    return out / "logs" / f"{run}.mcap"


def _write_log(path: Path, problem, result) -> tuple[str, str]:
    """Write the MCAP log; return (path relative to the results directory, note)."""
    try:
        from gaitbench.logs import write_log
    except ImportError as exc:
        return "", f"no log: gaitbench.logs unavailable ({exc})"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        written = Path(write_log(path, problem, result))
        return str(written.resolve().relative_to(path.parent.parent.resolve())), ""
    except Exception as exc:  # a log failure must not lose the run's row
        return "", f"log failed: {type(exc).__name__}: {exc}"


def _read_back(path: Path, problem):
    """(result, None) of a finished guess run from its log, or (None, why) when it cannot
    be read (a cold start then, not a lost run; the row's guess_from says why)."""
    from .guess import result_from_log

    try:
        return result_from_log(path, problem), None
    except Exception as exc:
        return None, f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"


def guess_source(label: str, guess, sources: dict[str, str]) -> str:
    """Where a run's guess came from, for its row and log: the guess label and whether its
    result was solved in this job or read back from a log (whose time is then not in
    this run's), or that there was none (a cold start)."""
    if guess is None:
        return f"{label}: no motion (cold start)"
    return f"{label}: {sources.get(label, 'solved in this job, before this run')}"


def run_job(job: Job) -> list[dict[str, Any]]:
    """Run a job's labels in order; return one results row per recorded label.

    Never raises for a failing run: a scenario whose problem cannot be built, a method that
    crashes or a log that cannot be written all become rows with the reason.
    """
    from gaitbench.methods import solve
    from gaitbench.methods.interrupts import honour_stop

    from .specs import SPECS, build_options

    env = environment()
    lookup = SPECS | {lab.label: lab for lab in job.labels}
    code = {lab.label: label_digest(lab.label, lookup) for lab in job.labels}
    scenario = None
    try:
        scenario = _scenario(job.scenario_ref)
        problem = _problem(job.scenario_ref, scenario)
    except Exception as exc:
        honour_stop()  # an interrupt lost in the build (as a SystemError) is no failed run
        msg = f"{type(exc).__name__}: {exc}"
        # a scenario that was read keeps its digest (an unreachable step): the row is
        # then finished like any failed run until the scenario or the code changes
        digest = {"scenario_hash": scenario.digest()} if scenario is not None else {}
        return [make_row(job.scenario, lab, status="error", message=msg, env=env)
                | {"code_digest": code[lab.label]} | digest
                for lab in job.labels if lab.label in job.record]
    paper, digest = problem.scenario.paper, problem.scenario.digest()
    results: dict[str, Any] = {}
    sources: dict[str, str] = {}
    unread: dict[str, str] = {}
    for label, path in job.guess_logs:
        results[label], why = _read_back(Path(job.out) / path, problem)
        sources[label] = f"read back from {path}"
        if why:
            unread[label] = f"its log {path} could not be read back ({why})"
    rows = []
    for lab in job.labels:
        guess = results.get(lab.guess_from) if lab.guess_from else None
        if guess is not None and guess.solution is None:
            guess = None
        t0 = time.perf_counter()
        try:
            result = solve(problem, lab.method, build_options(lab), guess)
        except Exception as exc:
            honour_stop()  # an error that an interrupt raised is not a failed run
            result = None
            msg = f"{type(exc).__name__}: {exc} | {traceback.format_exc(limit=2)!r}"
        if result is not None and lab.guess_from:
            source = guess_source(lab.guess_from, guess, sources)
            if lab.guess_from in unread:
                source = f"{source}: {unread[lab.guess_from]}"
                if not result.success:  # the failure's likely cause, where it is read
                    result = replace(result, message=f"{result.message} [no guess: "
                                     f"{lab.guess_from}: {unread[lab.guess_from]}]")
            result = replace(result, stats={**result.stats, "guess_from": source})
        if result is not None:  # the log's stats name the code as the row does
            result = replace(result, stats={**result.stats, "code_digest": code[lab.label]})
        results[lab.label] = result
        if lab.label not in job.record:
            continue
        if result is None:
            row = make_row(problem.name, lab, paper=paper, status="error", message=msg, env=env)
            row["total_s"] = time.perf_counter() - t0
        else:
            log_path = log_file(Path(job.out), run_id(problem.name, lab.label))
            log, note = _write_log(log_path, problem, result)
            row = make_row(problem.name, lab, result, paper=paper, log=log, env=env)
            if note:
                row["message"] = f"{row['message']} [{note}]" if row["message"] else note
        row["scenario_hash"] = digest
        row["code_digest"] = code[lab.label]
        rows.append(row)
    honour_stop()  # one lost where no solve followed (e.g. writing the last log)
    return rows
