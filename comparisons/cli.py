"""``gaitbench``: run comparison suites and turn their logs into tables and figures.

Every sub-command documents itself (``gaitbench CMD --help``). Exit codes a script can rely
on: 0 success; 1 some runs failed (``run``) or cells (``sweep``), or results without a
run that ``features`` can measure; 2 bad input (unknown suite, scenario or method,
malformed file, a directory without results for ``report``, ``plot`` or ``features``; one
line on stderr, no traceback); 130 Ctrl-C; 143 SIGTERM (handled as Ctrl-C).
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence

from .errors import UsageError

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143

BENCH_SIZES = (25, 50, 100, 200, 400, 1000)
"""Mesh sizes of ``gaitbench bench`` by default (the issue's list)."""

_EPILOG = """\
examples:
  gaitbench scenarios                      list the paper scenarios and the paper's values
  gaitbench scenarios show table1          every resolved parameter of one scenario
  gaitbench run                            the paper suite into runs/paper/
  gaitbench run smoke --jobs 2             a tiny fast suite on two local processes
  gaitbench report runs/paper              Markdown tables (also --format latex|csv)
  gaitbench plot runs/paper                figures (PNG and PDF) next to the results
  gaitbench features runs/paper            the paper's statements about its motions, checked
  gaitbench inspect runs/paper/logs/*.mcap summary of MCAP logs
"""


def _formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


def _add_scenarios(sub) -> None:
    p = sub.add_parser(
        "scenarios", help="list the bundled paper scenarios, or show one resolved",
        formatter_class=_formatter,
        description="List the bundled paper scenarios with the paper's published data, or "
        "print every resolved parameter of one (defaults filled in, end postures solved).",
        epilog="examples:\n  gaitbench scenarios\n  gaitbench scenarios show table3_heel_up\n"
        "  gaitbench scenarios show my_step.toml\n",
    )
    p.add_argument("action", nargs="?", choices=["list", "show"], default="list",
                   help="list (default) or show one scenario")
    p.add_argument("scenario", nargs="?", help="paper scenario name or TOML file (for show)")
    p.set_defaults(func=_cmd_scenarios)


def _cmd_scenarios(args) -> int:
    from .scenarios import list_scenarios, show_scenario

    if args.action == "list":
        if args.scenario:
            return show_scenario(args.scenario, sys.stdout)
        return list_scenarios(sys.stdout)
    if not args.scenario:
        raise UsageError("scenarios show needs a scenario name or file")
    return show_scenario(args.scenario, sys.stdout)


def _add_run(sub) -> None:
    from .specs import SPECS
    from .suites import SUITES

    labels = "\n".join(f"  {k:<24} {v.description}" for k, v in SPECS.items())
    suites = "\n".join(f"  {k:<24} {v.description}" for k, v in SUITES.items())
    p = sub.add_parser(
        "run", help="run a suite (default: paper) or scenario files x methods",
        formatter_class=_formatter,
        description="Solve every scenario x method of a suite, write one MCAP log per run and "
        "one row per run to DIR/results.csv (and results.parquet when pyarrow is installed). "
        "Finished runs are skipped, "
        "so an interrupted suite resumes where it stopped; a failing run is a row. A run is "
        "done again when its scenario has changed since (edited file), when the code or package "
        "versions it depends on have (its problem, method and guess's method), or when its log "
        "is missing or damaged; a damaged results.csv is refused, not rewritten.",
        epilog=f"suites:\n{suites}\n\nmethod labels (LABEL or LABEL:key=value,...):\n{labels}"
        "\n\nexamples:\n"
        "  gaitbench run                 the paper suite: 36 runs, 7-15 min in one process\n"
        "  gaitbench run smoke --out /tmp/smoke\n"
        "  gaitbench run table1 my_step.toml --methods collocation-hard-hs:N=50,pmp\n"
        "  gaitbench run paper --jobs 2\n"
        "  gaitbench run paper --executor dask --scheduler tcp://127.0.0.1:8786\n",
    )
    p.add_argument("targets", nargs="*", metavar="SUITE|SCENARIO",
                   help="one suite name, or paper scenario names / TOML files (default: paper)")
    p.add_argument("--methods", help="comma-separated method labels (default: the suite's)")
    p.add_argument("--out", help="output directory (default: runs/<suite>/, and "
                   "runs/custom/ for scenarios named one by one)")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--executor", choices=["local", "dask"], default="local",
                   help="local processes (default) or a Dask cluster")
    p.add_argument("--scheduler", help="Dask scheduler address (default: a local cluster)")
    p.add_argument("--retry-failed", action="store_true",
                   help="run again the runs whose earlier row failed")
    p.add_argument("--quiet", action="store_true", help="no status line per run")
    p.add_argument("--dry-run", action="store_true",
                   help="say which runs would be done (and why a finished one would be done "
                   "again), run nothing, write nothing")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args) -> int:
    from .runner import run_suite

    return run_suite(args)


def _add_report(sub) -> None:
    p = sub.add_parser(
        "report", help="tables from a results directory",
        formatter_class=_formatter,
        description="Reproduction tables (the paper's data beside ours per method), the method "
        "comparison (success rate, energy, violation, dynamic consistency, runtimes, "
        "iterations as shifted geometric means normalised to the best method) and an "
        "environment header, from DIR/results.csv. LaTeX: booktabs tables with the best "
        "values bold, long text wrapped and a table wider than the line shrunk to it; "
        "the preamble needs \\usepackage{booktabs,array,graphicx} (the output's first line "
        "says so).",
        epilog="examples:\n  gaitbench report runs/paper\n"
        "  gaitbench report runs/paper --format latex > tables.tex\n"
        "  gaitbench report runs/paper --format csv --output tables/\n"
        "  gaitbench report runs/scp --reference collocation-hard-trap:N=50\n"
        "  gaitbench report runs/paper --recheck --jobs 2\n"
        "\n--recheck: instead of the tables, one line per row of DIR/results.csv: the row\n"
        "against the MCAP log it names ('row = log', or each differing column with both\n"
        "values; compared exactly, as gaitbench.comparisons.table_recheck derives each\n"
        "column from the log's run, options, scenario, stats and evaluation records),\n"
        "and that log rechecked from its own samples as `gaitbench inspect --recheck`\n"
        "does ('agrees', 'N disagree: ...', or 'nothing to recheck: ...' for a run that\n"
        "left no motion). Not checked: log (the path the log is found by) and\n"
        "finished_utc (when the row was made, after the log was written). Then\n"
        "results.parquet, when there is one, against results.csv: the same columns, rows,\n"
        "dtypes and values (floats bit for bit; an empty string is a missing one, as\n"
        "the CSV writes both alike). Exit 0 when every row is its log's, every log\n"
        "agrees and the parquet is the CSV's table, 1 when a value differs, a log\n"
        "disagrees or the parquet differs, 2 when a row has no readable log (missing,\n"
        "damaged), the parquet cannot be read or there is no results.csv. About 1.4 s a\n"
        "log on one process.\n",
    )
    p.add_argument("dir", help="results directory (holds results.csv)")
    p.add_argument("--format", choices=["md", "latex", "csv"], default="md")
    p.add_argument("--output", help="write to this file (md, latex) or directory (csv)")
    p.add_argument("--reference", metavar="LABEL",
                   help="add a table of each method's cost relative to this method's, "
                   "per scenario (the `scp` suite's reference is "
                   "collocation-hard-trap:N=50, the same NLP on the same mesh)")
    p.add_argument("--recheck", action="store_true",
                   help="check every row against its log and recheck the log, instead of "
                   "the tables (see below)")
    p.add_argument("--jobs", type=int, default=1,
                   help="with --recheck: local processes rechecking logs (default 1)")
    p.set_defaults(func=_cmd_report)


def _cmd_report(args) -> int:
    from .report import report_command

    if args.recheck:
        from .table_recheck import table_recheck_command

        given = [o for o, v in (("--output", args.output), ("--reference", args.reference),
                                ("--format", args.format != "md")) if v]
        if given:
            raise UsageError(f"--recheck prints its own lines; not with {', '.join(given)}")
        return table_recheck_command(args.dir, sys.stdout, args.jobs)
    if args.jobs != 1:
        raise UsageError("--jobs is for --recheck (the tables take no time to make)")
    return report_command(args.dir, args.format, args.output, sys.stdout, args.reference)


def _add_plot(sub) -> None:
    p = sub.add_parser(
        "plot", help="figures (PNG and PDF) from a results directory and its logs",
        formatter_class=_formatter,
        description="Per scenario, with the methods overlaid: stick diagram of the step, "
        "torques against time, stance-foot normal forces N_A and N_B (read from the MCAP "
        "logs); for the suite: cost against runtime.",
        epilog="examples:\n  gaitbench plot runs/paper\n  gaitbench plot runs/smoke --out figs/\n",
    )
    p.add_argument("dir", help="results directory (holds results.csv)")
    p.add_argument("--out", help="figure directory (default: DIR/figures)")
    p.set_defaults(func=_cmd_plot)


def _cmd_plot(args) -> int:
    from .figures import plot_command

    return plot_command(args.dir, args.out, sys.stdout)


def _add_features(sub) -> None:
    p = sub.add_parser(
        "features", help="the paper's statements about each motion, checked on the logs",
        formatter_class=_formatter,
        description="Each statement of the paper's section 5 about a scenario's motion (the "
        "sign of the stance-ankle torque, where the weight goes, what the swing foot does "
        "first) as one measure on every run's logged motion, with the thresholds of "
        "gaitbench.comparisons.features; 'yes' when the statement holds for the run.",
        epilog="examples:\n  gaitbench features runs/paper\n"
        "  gaitbench features runs/paper --format csv > features.csv\n",
    )
    p.add_argument("dir", help="results directory (holds results.csv)")
    p.add_argument("--format", choices=["markdown", "csv"], default="markdown")
    p.set_defaults(func=_cmd_features)


def _cmd_features(args) -> int:
    from .features import features_command

    return features_command(args.dir, args.format, sys.stdout, sys.stderr)


def _add_bench(sub) -> None:
    p = sub.add_parser(
        "bench", help="solve time against mesh size N, cold and warm",
        formatter_class=_formatter,
        description="Solve one scenario for each mesh size x scheme, from the neutral guess "
        "(cold) and from the solution on the next coarser mesh (warm): a table and a "
        "log-log plot of solve time against N with the fitted exponent.",
        epilog="examples:\n  gaitbench bench                               the issue's sizes "
        "(slow: N = 1000 takes minutes per solve)\n"
        "  gaitbench bench --sizes 25,50,100             a quick look\n"
        "  gaitbench bench --schemes trapezoidal,hermite-simpson,lgr --scenario obstacle\n",
    )
    p.add_argument("--scenario", default="table1", help="scenario name or file (table1)")
    p.add_argument("--sizes", default=",".join(map(str, BENCH_SIZES)),
                   help=f"comma-separated N (default {','.join(map(str, BENCH_SIZES))})")
    p.add_argument("--schemes", default="trapezoidal,hermite-simpson",
                   help="collocation schemes (default trapezoidal,hermite-simpson)")
    p.add_argument("--formulation", default="hard", help="collocation formulation (hard)")
    p.add_argument("--out", default="runs/bench", help="output directory (runs/bench)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier benchmark's files in --out (refused otherwise)")
    p.set_defaults(func=_cmd_bench)


def _cmd_bench(args) -> int:
    from .bench import bench_command

    return bench_command(args, sys.stdout)


def _add_sweep(sub) -> None:
    p = sub.add_parser(
        "sweep", help="grid over step length and swing time: energy and success maps",
        formatter_class=_formatter,
        description="Solve a grid of step lengths x swing times derived from one scenario, "
        "each run warm-started from a solved neighbour: energy heat map and success map "
        "(the paper's open question of how the optimum depends on the end conditions). "
        "With --jobs N the step lengths are cut into N bands solved in parallel; warm "
        "starts stay inside a band. Each finished cell is appended to OUT/sweep.partial.csv "
        "at once (an interrupted sweep keeps them), and a converged cell's warm-start data "
        "to OUT/sweep.warm/ (removed with the partial file when sweep.csv is written at the "
        "end); an earlier sweep's files in OUT are not replaced without --overwrite. The "
        "same command with --resume continues an interrupted sweep: its finished cells are "
        "kept as they are and only the others are solved, each from the neighbour, kept or "
        "new, it would have started from without the interruption (with the same --jobs, "
        "the same table); a kept cell whose warm data are missing or damaged keeps its row "
        "and starts no neighbour, and the resume names it. It is refused, changing "
        "nothing, when sweep.partial.csv is another sweep's (scenario, method, obstacle, "
        "grid, or the code its cells depend on) or damaged; a last line without its line "
        "end is dropped and its cell solved again. With no sweep.partial.csv, --resume says "
        "so and starts the sweep, or, if OUT/sweep.csv holds this sweep finished, changes "
        "nothing.",
        epilog="examples:\n  gaitbench sweep\n"
        "  gaitbench sweep --lengths 0.4:0.7:7 --durations 0.3:0.45:4 \\\n"
        "                  --method collocation-hard-hs:N=50\n"
        "  gaitbench sweep --lengths 0.4:0.7:8 --jobs 2\n"
        "  gaitbench sweep --lengths 0.4:0.7:8 --jobs 2 --resume   # after a kill\n"
        "  gaitbench sweep --executor dask --scheduler tcp://127.0.0.1:8786 --jobs 4\n",
    )
    p.add_argument("--scenario", default="table1", help="base scenario name or file (table1)")
    p.add_argument("--lengths", default="0.45:0.57:3", help="step lengths START:STOP:COUNT (m)")
    p.add_argument("--durations", default="0.30:0.38:3", help="swing times START:STOP:COUNT (s)")
    p.add_argument("--obstacle", type=float, help="obstacle height (m), default: the scenario's")
    p.add_argument("--method", default="collocation-hard-hs:N=40", help="method label")
    p.add_argument("--out", default="runs/sweep", help="output directory (runs/sweep)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier sweep's files in --out (refused otherwise)")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted sweep in --out from its sweep.partial.csv "
                   "(the same arguments; --jobs may differ; not with --overwrite)")
    p.add_argument("--jobs", type=int, default=1,
                   help="bands of step lengths solved in parallel (default 1: one serpentine)")
    p.add_argument("--executor", choices=["local", "dask"], default="local",
                   help="local processes (default) or a Dask cluster")
    p.add_argument("--scheduler", help="Dask scheduler address (default: a local cluster)")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args) -> int:
    from .sweep_command import sweep_command

    return sweep_command(args, sys.stdout)


def _add_inspect(sub) -> None:
    p = sub.add_parser(
        "inspect", help="summarise MCAP run logs (delegates to gaitbench.logs.inspect)",
        formatter_class=_formatter,
        description="Summarise MCAP run logs: metadata, topics, message counts; export topics "
        "to CSV or plot them; or recheck them: re-derive the evaluator's numbers from each "
        "log alone and compare them with the ones it reports.",
        epilog="examples:\n  gaitbench inspect runs/paper/logs/table1__pmp.mcap\n"
        "  gaitbench inspect FILE --export csv out/     every topic as CSV\n"
        "  gaitbench inspect --recheck runs/paper/logs/*.mcap\n"
        "                                               recompute E, J, N_A, N_B, the "
        "violations,\n"
        "                                               the verdict and the dynamic "
        "consistency\n",
    )
    try:
        from gaitbench.logs import inspect as log_inspect

        log_inspect.add_arguments(p)
    except ImportError:
        p.add_argument("files", nargs="+", help="MCAP files")
    p.set_defaults(func=_cmd_inspect)


def _cmd_inspect(args) -> int:
    try:
        from gaitbench.logs.inspect import run_inspect
    except ImportError as exc:
        raise UsageError(f"inspect: gaitbench.logs.inspect is not available ({exc})") from None
    kwargs = {k: getattr(args, k) for k in ("export_csv", "plot", "recheck")
              if hasattr(args, k)}
    return run_inspect(args.files, out=sys.stdout, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    """The ``gaitbench`` argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="gaitbench", formatter_class=_formatter,
        description="Optimal swing step of the 7-link biped BIP (Rostami & Bessonnet): run "
        "comparison suites of PMP shooting, direct collocation and SCP, and make tables and "
        "figures from their logs.",
        epilog=_EPILOG,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in (_add_scenarios, _add_run, _add_report, _add_plot, _add_features, _add_bench,
                _add_sweep, _add_inspect):
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gaitbench`` console script.

    Returns:
        The exit code (see the module docstring).
    """
    from gaitbench.problems.errors import GaitbenchError

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    from gaitbench.methods.interrupts import clear_stop

    terminated: list[int] = []
    clear_stop()
    previous = _route_sigterm(terminated)
    previous_int = _route_sigint()
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        if terminated:
            print("gaitbench: terminated (SIGTERM)", file=sys.stderr)
            return EXIT_TERMINATED
        print("gaitbench: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `gaitbench report DIR | head`: the reader had enough
        sys.stdout = None
        return EXIT_OK
    except (GaitbenchError, FileNotFoundError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"gaitbench: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if previous_int is not None:
            signal.signal(signal.SIGINT, previous_int)
        clear_stop()


def _route_sigterm(terminated: list[int]):
    """Make SIGTERM (``kill``, a batch scheduler's stop) end a command the way Ctrl-C does:
    finished rows kept, local workers ended, exit 143. By default the process died at once
    and left its workers solving the queued runs (crash audit, 2026-12-21). Inside a solve
    of this process it still ends at once, by SIGTERM's default action (``methods.solve``
    restores it there: the solver may not return to Python for minutes); the next run
    removes the log fragment that may leave.
    Returns the handler it replaced (None when it installed none: not the main thread, or
    SIGTERM already handled)."""
    import threading

    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL):
        return None

    from gaitbench.methods.interrupts import request_stop

    def on_term(signum, frame):
        terminated.append(signum)
        request_stop("SIGTERM")  # honoured at the next solve where this exception is lost
        raise KeyboardInterrupt

    on_term.at_once_in_solves = True  # methods.solve: SIG_DFL while a solve runs
    return signal.signal(signal.SIGTERM, on_term)


def _route_sigint():
    """Ctrl-C raises KeyboardInterrupt as by default, and notes the stop, so that a solve
    after the place where that exception was lost still stops the command
    (``methods.interrupts``). Returns the handler it replaced (None when it installed none:
    not the main thread, or SIGINT not at Python's default, e.g. ignored)."""
    import threading

    from gaitbench.methods.interrupts import request_stop

    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        return None

    def on_int(signum, frame):
        request_stop("SIGINT")
        raise KeyboardInterrupt

    return signal.signal(signal.SIGINT, on_int)


if __name__ == "__main__":
    sys.exit(main())
