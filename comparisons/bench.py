"""``gaitbench bench``: collocation solve time against mesh size N, cold and warm.

Cold runs start from the problem's neutral guess; warm runs from the solution of the same
scheme on the next coarser mesh. The fitted exponent is the slope of log(solve_s) against
log(N) over the successful runs of each (scheme, start); ``exponent_per_iteration`` is the
same slope of the solve time per IPOPT iteration. The two differ because the iteration
count changes with N (other local optima, other paths: table1 hard HS takes 26 iterations
at N = 100 and 150 at N = 200), so the per-iteration slope is the one that measures how
the cost of the linear algebra grows. Warm solves start from the coarser solution's
primal and dual values (``methods/collocation/mesh_transfer.py``) and so stay on its local
optimum; cold and warm rows of one N can therefore show different energies (other optima).
bench.csv and bench_fit.csv carry the scenario, formulation, date, cpu, versions and
commit of the run.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from .errors import UsageError
from .paths import check_outputs, directory_lock, output_dir, remove_outputs
from .render import to_markdown
from .specs import MethodLabel, build_options

OUTPUTS = ("bench.csv", "bench_fit.csv", "bench.png", "bench.pdf")
"""The files a benchmark writes into its directory."""


def parse_list(text: str, conv, what: str) -> list:
    """Comma-separated values. Raises UsageError on a bad item."""
    try:
        items = [conv(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"{what}: cannot read {text!r} as a comma-separated list") from None
    if not items:
        raise UsageError(f"{what}: empty list")
    if len(set(items)) != len(items):
        raise UsageError(f"{what}: {text!r} names a value twice")
    return items


def fitted_exponent(N, seconds) -> float:
    """Slope of log(seconds) against log(N) (NaN with fewer than two finite points)."""
    N, s = np.asarray(N, float), np.asarray(seconds, float)
    keep = np.isfinite(s) & (s > 0)
    if keep.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(N[keep]), np.log(s[keep]), 1)[0])


def _per_iteration_ms(stats: dict) -> float:
    """Solve time per iteration in ms (NaN without a positive iteration count)."""
    it, solve_s = stats.get("iterations"), stats.get("solve_s", math.nan)
    return 1e3 * solve_s / it if isinstance(it, int) and it > 0 else math.nan


def _label(formulation: str, scheme: str, N: int) -> MethodLabel:
    return MethodLabel(f"collocation-{formulation}-{scheme}", "collocation",
                       {"formulation": formulation, "scheme": scheme, "N": N})


def run_bench(problem, sizes: list[int], schemes: list[str], formulation: str,
              stream: TextIO) -> pd.DataFrame:
    """One row per (scheme, N, start) with status, success, solve_s, total_s, iterations,
    ms_per_iteration, energy_J."""
    from gaitbench.methods import solve

    rows = []
    for scheme in schemes:
        previous = None
        for N in sorted(sizes):
            options = build_options(_label(formulation, scheme, N))
            starts = [("cold", None)] + ([("warm", previous)] if previous is not None else [])
            cold = None
            for start, guess in starts:
                res = solve(problem, "collocation", options, guess)
                ev = res.evaluation
                row = dict(scheme=scheme, N=N, start=start, success=bool(res.success),
                           status=res.status, solve_s=res.stats.get("solve_s", math.nan),
                           total_s=res.stats.get("total_s", math.nan),
                           iterations=res.stats.get("iterations"),
                           ms_per_iteration=_per_iteration_ms(res.stats),
                           energy_J=ev.energy_J if ev else math.nan)
                rows.append(row)
                print(f"{scheme:<16} N={N:<5} {start:<4} {'ok' if res.success else 'FAIL':<4} "
                      f"solve={row['solve_s']:.2f} s it={row['iterations']}", file=stream,
                      flush=True)
                if start == "cold":
                    cold = res
            previous = cold if cold is not None and cold.success else None
    return pd.DataFrame(rows)


def bench_figure(ok: pd.DataFrame, sizes: list[int], schemes: list[str], title: str):
    """Log-log solve time against N of the successful runs: one colour per scheme, solid
    cold and dashed warm, the fitted exponent in the legend."""
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from .figures import _plt

    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for (s, st), g in ok.groupby(["scheme", "start"]):
        k = fitted_exponent(g["N"], g["solve_s"])
        slope = f"slope {k:.2f}, {len(g)} points" if math.isfinite(k) else \
            "no slope: 1 point"
        ax.loglog(g["N"], g["solve_s"], "o-" if st == "cold" else "s--",
                  color=f"C{schemes.index(s) % 10}" if s in schemes else None,
                  label=f"{s}, {st} start ({slope})")
    ax.set_xticks(sorted(sizes))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("mesh size N (intervals)")
    ax.set_ylabel("solve time (s)")
    ax.set_title(f"{title}: solve time against N\n"
                 "(successful runs; slope = fitted exponent of N)", fontsize=10)
    if not ok.empty:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no successful runs (see bench.csv)", transform=ax.transAxes,
                ha="center", va="center", color="C3")
    return fig


def provenance(scenario: str, formulation: str) -> dict[str, str]:
    """Columns that name what produced a bench table: scenario, formulation and
    ``environment.stamp()`` (date, cpu, versions, commit), taken when the benchmark starts
    (a commit made while it runs is not the code it ran)."""
    from .environment import stamp

    return {"scenario": scenario, "formulation": formulation, **stamp()}


def bench_command(args, stream: TextIO) -> int:
    """The ``gaitbench bench`` command."""
    from gaitbench.problems import Problem, get_scenario

    sizes = parse_list(args.sizes, int, "--sizes")
    schemes = parse_list(args.schemes, str, "--schemes")
    problem = Problem(get_scenario(args.scenario))
    for scheme in schemes:  # a bad scheme or formulation stops before any solve
        for N in sizes:
            build_options(_label(args.formulation, scheme, N))
    out = output_dir(args.out, "--out")
    with directory_lock(out):  # one writing command per directory
        check_outputs(out, OUTPUTS, args.overwrite)
        return _bench_in(args, problem, sizes, schemes, out, stream)


def _bench_in(args, problem, sizes: list[int], schemes: list[str], out: Path,
              stream: TextIO) -> int:
    """``bench_command`` once its directory is held and checked."""
    from .figures import save

    stamp = provenance(problem.name, args.formulation)  # the commit and time it started at
    df = run_bench(problem, sizes, schemes, args.formulation, stream)
    ok = df[df["success"]]
    fits = pd.DataFrame(
        [{"scheme": s, "start": st, "exponent": fitted_exponent(g["N"], g["solve_s"]),
          "exponent_per_iteration": fitted_exponent(g["N"], g["ms_per_iteration"]),
          "points": len(g)}
         for (s, st), g in ok.groupby(["scheme", "start"])],
        columns=["scheme", "start", "exponent", "exponent_per_iteration", "points"],
    )
    remove_outputs(out, OUTPUTS)
    df.assign(**stamp).to_csv(out / "bench.csv", index=False)
    fits.assign(**stamp).to_csv(out / "bench_fit.csv", index=False)
    save(bench_figure(ok, sizes, schemes, f"{problem.name}, {args.formulation}"),
         out / "bench")
    print(to_markdown(df.set_index("scheme")), file=stream)
    print(to_markdown(fits.set_index("scheme")), file=stream)
    print(f"wrote {out}/bench.csv, bench_fit.csv, bench.png, bench.pdf", file=stream)
    return 0 if df["success"].all() else 1
