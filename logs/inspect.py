"""``gaitbench inspect FILE...``: a readable summary of run logs, CSV export, quick-look plot,
and ``--recheck``: the evaluator's numbers re-derived from each log alone (``recheck``).

The ``gaitbench`` command wires ``add_arguments`` and ``run_inspect`` into its ``inspect``
sub-command; ``python -m gaitbench.logs.inspect`` runs the same thing on its own.

``--export csv DIR`` writes a self-contained folder ``DIR/<log name>/`` (``export_csv``):

- ``<topic>.csv`` per topic (``biped_state.csv``, ...), the values exactly as ``read`` gives
  them; headers are plain names (q_1..q_6 for joints 1..6, ...). The costate columns are
  named by the coordinate they belong to, as the figures label them: ``w_q<j>`` conjugate to
  the angle of active joint j, ``w_p<j>`` to its momentum (the log's w_1..w_2n in that
  order). Foxglove topics hold the message as JSON text.
- ``units.csv``: the units, one row per column of every CSV above (file, column, unit,
  description), taken from the schemas' ``unit`` annotations ('1': dimensionless, the
  reduced units of eqs. 13-15; empty for text and flags).
- ``metadata.json`` (the metadata records), the attached scenario file under its own name
  (e.g. ``table1.toml``) and ``schemas/<name>.json``, the schemas embedded in the log.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import Any, TextIO

from .encoding import dumps, schema
from .errors import LogError
from .layout import FOXGLOVE_TOPICS, TOPICS
from .reader import RunLog, read, time_range
from .recheck import load as load_whole
from .recheck import recheck as recheck_log
from .recheck import table as recheck_table


class _ExportAction(argparse.Action):
    """``--export csv DIR``: sets ``export_csv`` to DIR (csv is the one format)."""

    def __call__(self, parser, namespace, values, option_string=None):
        fmt, folder = values
        if fmt != "csv":
            parser.error(f"{option_string}: unknown format {fmt!r}; valid: ['csv']")
        namespace.export_csv = folder


RECHECK_HELP = (
    "instead of the summary, re-derive from each log alone the evaluator's E, J, J_r, "
    "N_A/N_B/F_X at every sample, peak torque, violation per constraint family, mean speed, "
    "P and feasibility verdict (the logged samples through the evaluator's own functions: "
    "tolerance 1e-9 of each quantity's scale, for round-off; where the log was written they "
    "agree bit for bit), check that the samples' angles and rates are the method's logged "
    "nodes' interpolant and recompute the violations at the nodes, rebuild every torque "
    "sample from the nodes by the log's 'interpolant' record (tolerance 1e-12 of the "
    "largest torque; not possible for a log without the record, which "
    "the output says), and re-simulate for the dynamic consistency (under the rebuilt "
    "torques, the evaluator's own integration: tolerance 1e-8 m; where they cannot be "
    "rebuilt, under straight lines between the samples: tolerance 1e-8 m plus 3x the "
    "change that re-simulating under every other sample makes; measured differences, "
    "5e-14 to 6e-6 m on converged runs, in gaitbench.logs.recheck). Prints "
    "logged | recomputed | difference | tolerance | agrees per quantity; exit 0 when all "
    "agree, 1 when one disagrees (named), 2 for a damaged file or one with no motion to "
    "recheck")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``files``, ``--export csv DIR`` (-> ``export_csv``), ``--plot`` and ``--recheck``
    to ``parser``."""
    parser.add_argument("files", nargs="+", metavar="FILE", help="MCAP run logs")
    parser.add_argument("--export", nargs=2, metavar=("csv", "DIR"), action=_ExportAction,
                        dest="export_csv", default=None,
                        help="write each topic as DIR/<log name>/<topic>.csv (costate "
                        "columns w_q<j>, w_p<j> by joint), their units as units.csv (file, "
                        "column, unit, description), the metadata as metadata.json, the "
                        "attached scenario file and the embedded schemas (schemas/)")
    parser.add_argument("--plot", action="store_true",
                        help="write a quick-look PNG of q, torques and N_A/N_B next to each log")
    parser.add_argument("--recheck", action="store_true", help=RECHECK_HELP)


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    if isinstance(v, dict | list):
        return dumps(v)
    return str(v)


def feasibility(log: RunLog) -> str:
    """The evaluator's verdict on the logged motion (``problems.evaluator.infeasibilities``:
    every constraint family within FEASIBILITY_TOL, the dynamic consistency within
    DYNAMICS_TOL), apart from the solver's status: 'feasible', 'infeasible: <check>
    <value> > <tolerance>' for each check failed, or 'no evaluation'."""
    from gaitbench.problems.evaluator import infeasibilities

    ev = log.metadata.get("evaluation", {})
    families = ev.get("violations")
    if not isinstance(families, dict) or not families:
        return "no evaluation"
    failed = infeasibilities(families, ev.get("dyn_consistency"))
    if not failed:
        return "feasible"
    return "infeasible: " + ", ".join(f"{k} {_fmt(v)} > {tol:.3g}" for k, v, tol in failed)


def _iterations(log: RunLog) -> str:
    """The ``iterations`` stat, with the number of /solver/iteration messages when they
    differ: collocation logs IPOPT's iteration 0 of each of its solves too, and the
    iterations of IPOPT's restoration phase (a 'solve' column numbers the solves: table1
    hard HS N=20, 61 iterations in a 45 + 16 homotopy, 63 rows), and a PMP path
    following counts corrector iterations but logs one row per step."""
    its = log.run.get("iterations")
    df = log.topics.get("/solver/iteration")
    logged = 0 if df is None else len(df)
    if its is None or logged == its:
        return _fmt(its)
    solves = ""
    if df is not None and "solve" in df and df["solve"].notna().any():
        n = int(df["solve"].nunique())
        solves = f"; {n} solve(s), each with its iteration 0 and any restoration steps"
    return f"{_fmt(its)} ({logged} logged on /solver/iteration{solves})"


def summary(log: RunLog) -> str:
    """The readable summary of one log."""
    run = log.run
    sc = log.metadata.get("scenario", {})
    ev = log.metadata.get("evaluation", {})
    lines = [f"{log.path}  ({log.path.stat().st_size / 1024:.1f} KiB)"]

    def row(label: str, text: str):
        lines.append(f"  {label:<10} {text}")

    row("scenario", f"{_fmt(run.get('scenario'))}  {sc.get('title', '')}".rstrip())
    details = ", ".join(f"{k}={_fmt(run.get(k))}" for k in ("formulation", "scheme", "N")
                        if run.get(k) is not None)
    row("method", f"{_fmt(run.get('method'))}" + (f"  ({details})" if details else ""))
    ok = "success" if run.get("success") else "FAILED"
    row("status", f"{_fmt(run.get('status'))}  [{ok}]")
    row("feasible", feasibility(log))
    if run.get("message"):
        row("message", str(run["message"]).strip().replace("\n", "\n" + " " * 13))
    row("energy", f"{_fmt(run.get('energy_J'))} J   cost J = {_fmt(run.get('cost'))}   "
                  f"max violation = {_fmt(run.get('max_violation'))}   dyn consistency = "
                  f"{_fmt(run.get('dyn_consistency'))} m")
    if ev.get("violations"):
        row("violations", _fmt(ev["violations"]))
    state = log.topics.get("/biped/state")
    rng = time_range(state) if state is not None else None
    if rng:
        row("motion", f"{rng[1] - rng[0]:.6g} s  (t = {rng[0]:.6g} .. {rng[1]:.6g} s, "
                      f"{len(state)} samples from {_fmt(run.get('motion_source'))})")
    else:
        row("motion", "none recorded")
    row("solver", f"iterations = {_iterations(log)}   setup = "
                  f"{_fmt(run.get('setup_s'))} s   solve = {_fmt(run.get('solve_s'))} s")
    lines.append("  topics")
    for topic, df in log.topics.items():
        r = time_range(df)
        span = f"{r[0]:.6g} .. {r[1]:.6g} s" if r else "-"
        if topic == "/solver/iteration" and not df.empty:
            span = f"iterations {int(df['iter'].min())} .. {int(df['iter'].max())}"
        lines.append(f"    {topic:<20} {len(df):>6} msgs   {span}")
    lines.append("  metadata")
    shown = ("scenario", "method", "formulation", "scheme", "N", "status", "success", "message",
             "energy_J", "cost", "max_violation", "dyn_consistency", "setup_s", "solve_s",
             "iterations")
    for k, v in run.items():
        if k not in shown:
            lines.append(f"    run.{k:<22} {_fmt(v)}")
    for name, rec in log.metadata.items():
        if name != "run":
            lines.append(f"    record {name!r}: {len(rec)} fields")
    for name, data in log.attachments.items():
        lines.append(f"    attachment {name!r}: {len(data)} bytes")
    return "\n".join(lines)


def costate_columns(active_joints: list[int]) -> list[str]:
    """Names of the costate columns w_1..w_2n by coordinate: ``w_q<j>`` then ``w_p<j>`` for
    the active joints j in order (as the figures label them)."""
    return [f"w_q{j}" for j in active_joints] + [f"w_p{j}" for j in active_joints]


def _costate_names(log: RunLog, df) -> dict[str, str]:
    """w_i -> w_q<j> / w_p<j>, empty if the log's active joints do not fit its columns."""
    active = log.run.get("active_joints") or []
    old = [f"w_{i}" for i in range(1, 2 * len(active) + 1)]
    w_cols = [c for c in df.columns if c.startswith("w_")]
    if not active or sorted(w_cols) != sorted(old):
        return {}
    return dict(zip(old, costate_columns(active), strict=True))


def _unit_rows(file: str, topic: str, columns: list[str], renamed: dict[str, str]):
    """(file, column, unit, description) of each column, from the topic's schema."""
    if topic in FOXGLOVE_TOPICS:
        for col in columns:
            yield (file, col, "ns" if col == "log_time_ns" else "",
                   "log time" if col == "log_time_ns" else f"{TOPICS[topic]} message (JSON)")
        return
    props = schema(TOPICS[topic]).get("properties", {})
    back = {v: k for k, v in renamed.items()}
    for col in columns:
        orig = back.get(col, col)
        field, _, index = orig.rpartition("_")
        if field in props and index.isdigit() and props[field].get("type") == "array":
            prop, part = props[field], f"{field}[{index}]: "
        else:
            prop, part = props.get(orig), ""
        if prop is None:
            yield file, col, "", f"not declared in {TOPICS[topic]}"
            continue
        desc = part + prop.get("description", "")
        if col != orig:
            kind = "angle" if col.startswith("w_q") else "momentum"
            desc = f"costate conjugate to the scaled {kind} of joint {col[3:]} ({orig})"
        yield file, col, prop.get("unit", ""), desc


def _safe_name(name: str, taken: set[str]) -> str:
    base = Path(name).name or "attachment"
    return base if base not in taken else f"attachment_{base}"


def export_csv(log: RunLog, folder: Path) -> Path:
    """Write ``log`` as the self-contained folder ``folder/<log stem>/`` of the module
    docstring (topic CSVs, units.csv, metadata.json, the attached scenario file, schemas/).
    Returns that folder."""
    out = folder / log.path.stem
    out.mkdir(parents=True, exist_ok=True)
    units = [("file", "column", "unit", "description")]
    written = {"units.csv", "metadata.json", "schemas"}
    for topic, df in log.topics.items():
        name = topic.strip("/").replace("/", "_") + ".csv"
        renamed = {}
        if topic in FOXGLOVE_TOPICS:
            df = df.assign(message=[dumps(m) for m in df["message"]])
        elif topic == "/biped/costate":
            renamed = _costate_names(log, df)
            df = df.rename(columns=renamed)
        df.to_csv(out / name, index=False)
        written.add(name)
        units.extend(_unit_rows(name, topic, list(df.columns), renamed))
    with open(out / "units.csv", "w", newline="") as f:
        csv.writer(f).writerows(units)
    (out / "metadata.json").write_text(json.dumps(log.metadata, indent=2) + "\n")
    for name, data in log.attachments.items():
        name = _safe_name(name, written)
        (out / name).write_bytes(data)
        written.add(name)
    if log.schemas:
        (out / "schemas").mkdir(exist_ok=True)
        for name, data in log.schemas.items():
            (out / "schemas" / f"{Path(name).name}.json").write_bytes(data)
    return out


def plot(log: RunLog, path: Path | None = None) -> Path | None:
    """Quick-look PNG of q (deg), torques and N_A, N_B against t. None without motion."""
    state = log.topics.get("/biped/state")
    if state is None or state.empty:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    torque = log.topics["/biped/torque"]
    contact = log.topics["/biped/contact"]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for j in range(1, 7):
        axes[0].plot(state["t"], state[f"q_{j}"] * 180 / math.pi, label=f"q{j}")
        axes[1].plot(torque["t"], torque[f"tau_{j}"], label=f"Q{j}")
    axes[2].plot(contact["t"], contact["N_A"], label="N_A (heel)")
    axes[2].plot(contact["t"], contact["N_B"], label="N_B (toe)")
    for ax, ylabel in zip(axes, ("joint angle (deg)", "torque (N m)", "normal force (N)"),
                          strict=True):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", ncol=3)
    axes[2].set_xlabel("t (s)")
    run = log.run
    fig.suptitle(f"{run.get('scenario')} / {run.get('method')}: {run.get('status')}; "
                 f"{feasibility(log)}", fontsize=10)
    fig.tight_layout()
    path = path or log.path.with_suffix(".png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def run_inspect(files: list[str], export_csv: str | None = None, plot: bool = False,
                recheck: bool = False, out: TextIO = sys.stdout,
                err: TextIO | None = None) -> int:
    """Summarise (or recheck) each log; optionally export CSV and write quick-look plots.

    Args:
        files: MCAP logs.
        export_csv: folder for the CSV export (None: no export).
        plot: write ``<log>.png`` next to each log.
        recheck: print each log's recheck table (``recheck.recheck``) instead of its
            summary; the log is first checked whole (``reader.check``).
        out: where summaries go; err: where problems go (default stderr).

    Returns:
        0 if every file was read (and, with ``recheck``, every quantity agrees), 1 if a
        recheck disagrees, 2 (bad input, as every ``gaitbench`` command) if a file could
        not be read or rechecked, or its export or plot not written: each failure is
        reported and the other files are still summarised.
    """
    err = err if err is not None else sys.stderr
    if export_csv is not None and Path(export_csv).exists() and not Path(export_csv).is_dir():
        print(f"gaitbench: error: --export csv {export_csv}: exists and is not a directory",
              file=err)
        return 2
    if export_csv is not None:  # one folder per log name: a second would overwrite the first
        by_stem: dict[str, list[str]] = {}
        for name in files:
            by_stem.setdefault(Path(name).stem, []).append(name)
        clash = [names for names in by_stem.values() if len(names) > 1]
        if clash:
            print(f"gaitbench: error: --export csv {export_csv}: "
                  + "; ".join(" and ".join(names) for names in clash)
                  + " would be exported to the same folder (one per log name); export "
                  "them into different directories. Nothing was written.", file=err)
            return 2
    status = 0
    for i, name in enumerate(files):
        try:
            if recheck:
                log = load_whole(name)
                rc = recheck_log(log)
                text, disagrees = recheck_table(rc), bool(rc.disagreements)
            else:
                log = read(name)
                text, disagrees = summary(log), False
        except LogError as exc:
            print(f"gaitbench: error: {exc}", file=err)
            status = 2
            continue
        if i:
            print(file=out)
        print(text, file=out)
        if disagrees:
            status = max(status, 1)
        try:  # a read-only directory, a full disk: that file's problem, the others go on
            if export_csv is not None:
                print(f"  exported   {_export(log, Path(export_csv))}", file=out)
            if plot:
                png = _plot(log)
                print(f"  plot       {png if png else 'none (no motion recorded)'}", file=out)
        except OSError as exc:
            where = exc.filename or (export_csv if export_csv is not None else name)
            print(f"gaitbench: error: {where}: cannot write ({exc.strerror or exc})",
                  file=err)
            status = 2
    return status


_export, _plot = export_csv, plot


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m gaitbench.logs.inspect FILE...``."""
    parser = argparse.ArgumentParser(prog="python -m gaitbench.logs.inspect",
                                     description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    return run_inspect(args.files, export_csv=args.export_csv, plot=args.plot,
                       recheck=args.recheck)


if __name__ == "__main__":
    sys.exit(main())
