"""Benchmark: SCP against IPOPT on the same mesh NLP, and against collocation ``hard``.

    python -m gaitbench.methods.scp.bench [--scenarios table1 table2 obstacle] [--N 20]
        [--solver CLARABEL] [--no-collocation]

One line per scenario: SCP status, iterations, QP iterations, time per SCP iteration and in
total (canonicalisation, QP solver, linearisation), cost; IPOPT on ``reference`` (the same
defects, constraints and cost) from the same start: iterations, time, cost; the relative
cost gap; and, unless disabled, the cost of collocation ``hard`` trapezoidal on N intervals
through the registry (another engineer's method, run only through its public name).

Measured with the defaults (Clarabel), hard formulation, 2 shared cores, from
``problem.initial_guess`` (s/it = solve time per iteration; gap = SCP cost / IPOPT - 1):

    scenario  N   SCP it  QP it  s/it   total s  cost      IPOPT it  s/it   s    cost      gap
    table1    20   80     1037   0.040   3.9     0.081966   44      0.016  0.7  0.081966  +3e-6
    table2    20   63      842   0.040   3.1     0.123721   39      0.012  0.5  0.123721  +1e-6
    obstacle  20  288     3707   0.046  14.6     0.131674  122      0.019  2.3  0.124479  +5.8 %
    table1    50  103     1384   0.079   9.2     0.072466   67      0.031  2.1  0.113744  -36 %
    table2    50   68      901   0.103   8.1     0.121223   48      0.047  2.2  0.122035  -0.7 %
    obstacle  50  359     5176   0.100  38.1     0.121778  106      0.039  4.2  0.121114  +0.5 %

Different signs of the gap are different local optima of the same NLP from the same start
(table1 N=50: SCP's is 36 % cheaper; obstacle N=20: IPOPT's is 5.8 % cheaper). With OSQP
(eps 1e-7) table1 N=20 converges to the same cost in 81 iterations but 3.7e6 ADMM
iterations and 245 s (see ``SCPOptions.solver``). table5_flexed_knee N=20: IPOPT 0.27478;
SCP reaches a feasible 0.27493 but is not converged after 500 iterations, and started from
IPOPT's solution it drifts to 0.27553 without converging either.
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
