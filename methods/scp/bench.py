"""Benchmark: SCP against IPOPT on the same mesh NLP, and against collocation ``hard``.

    python -m gaitbench.methods.scp.bench [--scenarios table1 table2 obstacle] [--N 20]
        [--solver CLARABEL] [--no-collocation]

One line per scenario: SCP status, iterations, QP iterations, time per SCP iteration and in
total (canonicalisation, QP solver, linearisation), cost; IPOPT on ``reference`` (the same
defects, constraints and cost) from the same start: iterations, time, cost; the relative
cost gap; and, unless disabled, the cost of collocation ``hard`` trapezoidal on N intervals
through the registry (another engineer's method, run only through its public name).
"""

from __future__ import annotations

import argparse
import time

from gaitbench.methods import solve
from gaitbench.problems import paper_problem

from .method import starting_point, subproblem
from .options import SCPOptions
from .reference import ipopt_reference


def bench_one(name: str, N: int, solver: str, collocation: bool) -> dict:
    """SCP, IPOPT on the same mesh and (optionally) collocation on one scenario."""
    problem = paper_problem(name)
    t0 = time.perf_counter()
    res = solve(problem, "scp", SCPOptions(N=N, solver=solver))
    scp_wall = time.perf_counter() - t0
    st = res.stats
    mesh = subproblem(problem, N).mesh
    X0, U0, _ = starting_point(problem, N, None)
    ref = ipopt_reference(mesh, X0, U0)
    row = {
        "scenario": name, "N": N, "solver": solver,
        "scp_status": res.status, "scp_iter": st.get("iterations"),
        "qp_iter": st.get("qp_iterations"), "scp_total_s": st.get("total_s", scp_wall),
        "scp_qp_s": st.get("osqp_s"), "scp_canon_s": st.get("canonicalisation_s"),
        "scp_lin_s": st.get("linearise_s"), "scp_cost": st.get("objective"),
        "ipopt_status": ref.status, "ipopt_iter": ref.stats["iterations"],
        "ipopt_s": ref.stats["solve_s"], "ipopt_build_s": ref.stats["build_s"],
        "ipopt_cost": ref.cost,
    }
    it = max(row["scp_iter"] or 1, 1)
    row["scp_s_per_iter"] = (st.get("solve_s") or scp_wall) / it
    row["ipopt_s_per_iter"] = ref.stats["solve_s"] / max(ref.stats["iterations"], 1)
    row["gap_vs_ipopt"] = (row["scp_cost"] - ref.cost) / ref.cost if ref.success else None
    if res.evaluation is not None:
        row["eval_max_violation_mesh"] = res.evaluation.max_violation_mesh
        row["eval_energy_J"] = res.evaluation.energy_J
    if collocation:
        from gaitbench.methods.collocation import CollocationOptions  # the public options
        col = solve(problem, "collocation",
                    CollocationOptions(formulation="hard", scheme="trapezoidal", N=N))
        row["colloc_status"] = col.status
        row["colloc_cost"] = col.stats.get("objective")
        row["colloc_total_s"] = col.stats.get("total_s")
    return row


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the benchmark and print one line per scenario."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["table1", "table2", "obstacle"])
    ap.add_argument("--N", type=int, default=20)
    ap.add_argument("--solver", default="CLARABEL", choices=["CLARABEL", "OSQP"])
    ap.add_argument("--no-collocation", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for name in args.scenarios:
        row = bench_one(name, args.N, args.solver, not args.no_collocation)
        rows.append(row)
        print(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in row.items()), flush=True)
    return rows


if __name__ == "__main__":
    main()
