"""Benchmark: SCP against IPOPT on the same mesh NLP, and against collocation ``hard``.

    python -m gaitbench.methods.scp.bench [--scenarios table1 table2 obstacle] [--N 20]
        [--solver CLARABEL] [--no-collocation]

One line per scenario: SCP status, iterations, QP iterations, time per SCP iteration and in
total (canonicalisation, QP solver, linearisation), cost; IPOPT on ``reference`` (the same
defects, constraints and cost) from the same start: iterations, time, cost; the relative
cost gap; and, unless disabled, the cost of collocation ``hard`` trapezoidal on N intervals
through the registry (another engineer's method, run only through its public name).

Measured with the defaults, hard formulation, N=20 and N=50, from ``problem.initial_guess``, on a
loaded 2-core machine (other engineers running; times vary ~2x with the load); s/it =
SCP solve time per iteration; gap = SCP cost / IPOPT - 1:

    scenario  solver    SCP it  QP it    s/it   total s  cost      IPOPT it  s    cost      gap
    table1    CLARABEL    80      1071   0.018    1.9   0.081966   44      0.45 0.081966  +4e-6
    table1    OSQP        84    520600   0.149   12.9   0.081967   44      0.42 0.081966  +1.4e-5
    table2    CLARABEL    64       848   0.018    1.5   0.123721   39      0.35 0.123721  +1e-6
    table2    OSQP        60    274925   0.143    8.9   0.123720   39      0.30 0.123721  -4e-6
    obstacle  CLARABEL   292      3696   0.018    5.7   0.131674  122      1.06 0.124479  +5.8 %
    obstacle  OSQP       419   2238575   0.160   68.3   0.131675  122      1.06 0.124479  +5.8 %

    table1    CLARABEL    99      1378   0.029    3.4   0.072466   67      1.17 0.113744  -36 %
    table1    OSQP       129   1182950   0.53    67.8   0.072466                          -36 %
    table2    CLARABEL    67       908   0.028    2.2   0.121223   48      0.84 0.122035  -0.7 %
    obstacle  CLARABEL   637      9518   0.033   22.6   0.121115  106      1.99 0.121114  +8e-6

(the first six rows N=20, the last four N=50, Clarabel max_iter 1000). IPOPT takes
0.009-0.019 s per iteration, so SCP costs ~2x IPOPT per iteration with Clarabel, ~15-30x
with OSQP, and needs 1.5-6x more iterations. Different signs of the gap are different
local optima of the same NLP from the same start (obstacle N=20: IPOPT's is 5.8 %
cheaper; table1 N=50: SCP's is 36 % cheaper, with either QP solver). OSQP is 6-20x
slower than Clarabel (see ``SCPOptions.solver``). The other scenarios, N=20: Clarabel:
table5_flexed_knee converges (414 it, 0.274879; IPOPT 0.27478); with max_iter 1000
table3_heel_up ends 'infeasible' (861 it, max violation 0.011 at lambda 1e4, 18 s) and
table4_swing_ankle at max_iter (1000 it, 21 s); OSQP (max_iter 500): table3
'infeasible' (342 it, max violation 0.011 at lambda 1e4, 100 s), table4 max_iter (500,
36 s), table5 converges after 499 it and 568 s to 0.28334 with lambda 1e4 (+3 % above
IPOPT).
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
        "qp_iter": st.get("qp_iterations"), "qp_resolves": st.get("qp_resolves"),
        "scp_total_s": st.get("total_s", scp_wall),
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
