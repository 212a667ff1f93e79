"""Benchmark: SCP against IPOPT on the same mesh NLP, and against collocation ``hard``.

Figures in this module's docstrings are dated; those from before commit ``29322c4`` read
O of eqs. (16)-(17) under the stance ankle, and cold starts before ``8ed075b`` began from
the straight-interpolation guess (docs/results.md says what each change moved).

    python -m gaitbench.methods.scp.bench [--scenarios table1 table2 obstacle] [--N 20]
        [--solver CLARABEL] [--no-collocation] [--second-order-correction]

One line per scenario: SCP status, iterations, QP iterations, time per SCP iteration and in
total (canonicalisation, QP solver, linearisation), cost; IPOPT on ``reference`` (the same
defects, constraints and cost) from the same start: iterations, time, cost, largest
multiplier; the relative cost gap. Then each method from the other's answer: IPOPT
(``reference.WARM_START``, primal only) from SCP's converged trajectory, and SCP from
IPOPT's (again with the penalty weight above IPOPT's largest multiplier when the default
is not). Unless disabled, collocation ``hard`` trapezoidal on N intervals through the
registry (another engineer's method, run only through its public name): its NLP's
objective and primal infeasibility at SCP's answer (max_iter 0), its own run from its
default start (the paper formulation first), that answer on SCP's mesh, and IPOPT and
SCP started from it.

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
with OSQP, and needs 1.5-6x more iterations. OSQP is 6-12x slower than Clarabel at
N=20, 20-25x at N=50 (see ``SCPOptions.solver``). The other scenarios, N=20: Clarabel:
table5_flexed_knee converges (414 it, 0.274879; IPOPT 0.27478); with max_iter 1000
table3_heel_up ends 'infeasible' (861 it, max violation 0.011 at lambda 1e4, 18 s) and
table4_swing_ankle at max_iter (1000 it, 21 s); OSQP (max_iter 500): table3
'infeasible' (342 it, max violation 0.011 at lambda 1e4, 100 s), table4 max_iter (500,
36 s), table5 converges after 499 it and 568 s to 0.28334 with lambda 1e4 (+3 % above
IPOPT). With the confirmation of a stop at a small binding trust box (scvx docstring,
2026-12-15, Clarabel, N=20): table3 still ends 'infeasible' (911 it, 2 confirmations,
38 s), table4 at max_iter, table5 converges in 428 it to 0.2748787; the table above is
unchanged (no stop there is at a binding box).
Table V at N=50 (Clarabel, defaults, 2026-12-15, load ~1, ``--scenarios table5_flexed_knee
--N 50``): SCP converges in 803 iterations (16,541 QP iterations, 69.0 s of which QP
55.8 s) to 0.272633, 1.3 % below IPOPT from the same guess (84 it, 0.276156) and within
2.2e-5 of collocation ``hard`` trapezoidal N=50 from its own start (52 it, 0.272627);
IPOPT from SCP's answer stops after 12 iterations, -2.3e-5, so it is a KKT point. SCP
from IPOPT's answer runs to max_iter (-1.1 %, IPOPT's largest multiplier 97 is above
lambda = 10; at lambda = 1000 it stays, 2 iterations); from collocation's answer it
runs to max_iter too, ending 0.49 % above it, and from collocation's own start (the
paper formulation's solution) to max_iter at 1.1e-4 above collocation's optimum.

Is each answer a local optimum of the other's problem? Clarabel, defaults, 2026-12-14 on
the loaded 2-core machine (load average ~3; the SCP and IPOPT runs from the neutral guess
reproduced the iterations and costs of the table above). J = cost; "from X" = started at
X's answer; d = relative cost change from the starting answer; it = iterations:

    case         J SCP      J IPOPT    lam max  IPOPT from SCP   SCP from IPOPT
                 (guess)    (guess)             it  d            it  d
    table1 20    0.0819659  0.0819656   11.8    5  -4.1e-6       3  +2.8e-6
    obstacle 20  0.131674   0.124479     6.0    5  -2.2e-6       1  +3.1e-7
    table1 50    0.0724662  0.113744   115.1    6  -2.0e-5      82  -36.3 %
    table2 50    0.121223   0.122035    10.6    6  -1.2e-5       1  +1.7e-6
    obstacle 50  0.121115   0.121114     6.6    8  -8.4e-6       1  -1.2e-7

    case         J colloc   colloc at SCP's answer   IPOPT from colloc  SCP from colloc
                 (bench)    cost diff   inf_pr       it  d              it  d
    table1 20    0.0744244  -1.7e-16    9.2e-9        5  -3.1e-6         1  +3.3e-7
    obstacle 20  0.122252    0          1.1e-8        4  -1.4e-7         1  +2.7e-8
    table1 50    0.0754466  +3.8e-16    3.2e-9        7  -1.4e-5        60  +3.7e-6
    table2 50    0.122016   +3.4e-16    3.5e-9        9  -1.7e-7         1  +2.0e-7
    obstacle 50  0.121114    0          2.5e-9        8  -6.7e-8         1  +2.2e-8

(lam max: IPOPT's largest |multiplier| of a defect or path constraint at its answer from
the guess; IPOPT from the guess needs 44 / 122 / 67 / 48 / 106 iterations.) Every IPOPT
run above reports Solve_Succeeded and every SCP run converged.

- SCP finds KKT points: IPOPT started at SCP's converged trajectory stops after 5-8
  iterations within 2.1e-5 of SCP's cost (SCP stops on a predicted decrease of
  1e-6 (1 + |J|), a little short of the KKT point). With IPOPT's default mu_init 0.1
  instead of ``WARM_START`` it takes 20-50 iterations and on table2 N=50 leaves SCP's
  point for its own 0.122035. With OSQP this held on table2 N=50 (6 it, -2.0e-6) but not
  on obstacle N=50, where SCP reported 'converged' 0.55 % above the KKT point that IPOPT
  then reached in 11 iterations (``SCPOptions.solver``).
- The expected "the better of the two local optima is what both reach from each other" is
  refuted: each stays at the other's answer, the worse one included (obstacle N=20: SCP
  stays at IPOPT's 0.124479, IPOPT at SCP's 0.131674; table2 N=50 both ways too). The
  one exception, table1 N=50, is the penalty: IPOPT's answer has a path multiplier of
  115 (node 31; 47 path rows have multipliers > 1e-6) and SCP's exact-penalty weight is
  10, so the L1 merit is not exact there: SCP's first steps, even from trust radius 1e-3,
  lower the merit while leaving violations of ~3e-5 (after 3 iterations), and it walks in
  82 iterations to its own 0.072466. With penalty_weight 1000 (or 200) SCP stays at
  IPOPT's answer (2 iterations, +2.4e-5). Multipliers just above 10 (table1 N=20: 11.8,
  table2 N=50: 10.6) did not move SCP.
- Collocation ``hard`` trapezoidal is the same NLP in other variables (velocity and
  acceleration as algebraic unknowns): at SCP's answer its objective equals
  ``Mesh.cost`` within 4e-16 relative and its primal infeasibility is 2.5e-9 - 1.1e-8
  (SCP's own, feas_tol 1e-7); its answers, resampled on SCP's mesh, have the same cost
  within 6e-16, defects <= 1.7e-12 and g+ <= 1e-9. From its default start (the paper
  formulation first) it finds yet other local optima, and those too are fixed points of
  SCP (1 iteration; table1 N=50 60 iterations, +3.7e-6) and KKT points for IPOPT.
- So against issue 7 ("within 1 % of the collocation hard optimum"): SCP from
  ``problem.initial_guess`` is within 1 % on table2 N=50 (-0.65 %) and obstacle N=50
  (+8e-6), and not on table1 N=20 (+10.1 %), obstacle N=20 (+7.7 %) and table1 N=50
  (-4.0 %, cheaper). All of these are different local optima of one non-convex NLP,
  each first-order optimal for both solvers; none of the gaps is SCP failing to
  converge to a KKT point.
- From the same start as collocation ``hard`` (the paper formulation's trapezoidal
  solution on the same N, which ``hard`` solves first; the bench's ``scp_same_start_*``
  columns; Clarabel, defaults, load ~1.5, 2026-12-15) SCP needs far fewer iterations and
  lands within 1 % of collocation's optimum on four of six cases:

      case         J colloc   SCP same start  it   s     gap
      table1 20    0.0744244  0.0737806       14   0.25  -0.86 %
      table2 20    0.121409   0.129658         8   0.13  +6.8 %
      obstacle 20  0.122252   0.122252        10   0.19  +5e-7
      table1 50    0.0754466  0.0723460       97   3.4   -4.1 %
      table2 50    0.122016   0.121969        43   1.5   -0.04 %
      obstacle 50  0.121114   0.121115        17   0.56  +8e-6

  table2 N=20 is the one case where SCP ends above collocation from the same start (a
  local optimum 6.8 % higher); on table1 N=50 it ends 4.1 % below (its cheaper optimum
  of the runs above).

With ``--second-order-correction`` (``SCPOptions.second_order_correction``; Clarabel,
2026-12-15, N=20 and N=50, one other job on the machine) every row above keeps its
optimum but one, in fewer SCP iterations (corrections are extra QPs):

    case         SCP it (corr.)  plain  J SCP      IPOPT from SCP   SCP same start
                                                   it  d            it  gap
    table1 20     55 (31)         80    0.0819654   5  +2.1e-6      14  -0.86 %
    table2 20     35 (5)          64    0.123721    6  -1.1e-6       8  +6.8 %
    obstacle 20   83 (52)        292    0.131674    5  -1.6e-6      10  +5e-7
    table1 50     61 (33)         99    0.0724664   6  -2.2e-5      49  -4.1 %
    table2 50     58 (3)          67    0.121223    6  -1.0e-5      17  -0.03 %
    obstacle 50  165 (141)       637    0.121787   11  -0.55 %      17  +7.7e-6

The exception is the obstacle at N=50 from the neutral guess: it stops on the decrease
test 0.55 % above the optimum, and IPOPT from there descends to 0.121114 in 11
iterations (the first-order stop of a flat stretch; the options docstring).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from gaitbench.methods import get, solve
from gaitbench.problems import paper_problem

from .method import starting_point, subproblem
from .options import SCPOptions
from .reference import WARM_START, ipopt_reference, largest_penalised_multiplier
from .scvx import scvx


def _rel(a: float, b: float) -> float:
    return (a - b) / b


def bench_one(name: str, N: int, solver: str, collocation: bool,
              second_order_correction: bool = False) -> dict:
    """SCP, IPOPT on the same mesh, each started from the other's answer, and
    (optionally) collocation ``hard`` trapezoidal on one scenario."""
    problem = paper_problem(name)
    opt = SCPOptions(N=N, solver=solver, second_order_correction=second_order_correction)
    t0 = time.perf_counter()
    res = solve(problem, "scp", opt)
    scp_wall = time.perf_counter() - t0
    st = res.stats
    sub = subproblem(problem, N)
    mesh = sub.mesh
    X0, U0, _ = starting_point(problem, N, None)
    ref = ipopt_reference(mesh, X0, U0)
    row = {
        "scenario": name, "N": N, "solver": solver,
        "scp_status": res.status, "scp_iter": st.get("iterations"),
        "qp_iter": st.get("qp_iterations"), "qp_resolves": st.get("qp_resolves"),
        "scp_total_s": st.get("total_s", scp_wall),
        "scp_corrections": st.get("corrections"), "scp_qp_s": st.get("qp_solver_s"),
        "scp_canon_s": st.get("canonicalisation_s"),
        "scp_lin_s": st.get("linearise_s"), "scp_cost": st.get("objective"),
        "ipopt_status": ref.status, "ipopt_iter": ref.stats["iterations"],
        "ipopt_s": ref.stats["solve_s"], "ipopt_build_s": ref.stats["build_s"],
        "ipopt_cost": ref.cost, "ipopt_max_multiplier": largest_penalised_multiplier(mesh, ref),
    }
    it = max(row["scp_iter"] or 1, 1)
    row["scp_s_per_iter"] = (st.get("solve_s") or scp_wall) / it
    row["ipopt_s_per_iter"] = ref.stats["solve_s"] / max(ref.stats["iterations"], 1)
    row["gap_vs_ipopt"] = _rel(row["scp_cost"], ref.cost) if ref.success else None
    if res.evaluation is not None:
        row["eval_max_violation_mesh"] = res.evaluation.max_violation_mesh
        row["eval_energy_J"] = res.evaluation.energy_J
    # Is SCP's answer a local optimum of IPOPT's problem? IPOPT from it (primal only:
    # SCP's subproblem duals are not mapped to the NLP's), small initial barrier.
    Xs, Us, _ = starting_point(problem, N, res)
    at_scp = ipopt_reference(mesh, Xs, Us, WARM_START)
    row.update(ipopt_at_scp_status=at_scp.status, ipopt_at_scp_iter=at_scp.stats["iterations"],
               ipopt_at_scp_cost=at_scp.cost,
               ipopt_at_scp_change=_rel(at_scp.cost, row["scp_cost"]),
               ipopt_at_scp_max_multiplier=largest_penalised_multiplier(mesh, at_scp))
    # And IPOPT's a fixed point of SCP? SCP from IPOPT's answer, same options.
    back = scvx(sub, ref.X, ref.U, opt)
    row.update(scp_at_ipopt_status=back.status, scp_at_ipopt_iter=back.stats["iterations"],
               scp_at_ipopt_cost=back.stats["objective"],
               scp_at_ipopt_change=_rel(back.stats["objective"], ref.cost))
    if row["ipopt_max_multiplier"] >= opt.penalty_weight:
        # The L1 penalty is not exact at IPOPT's answer: again with a weight above it.
        lam = 10.0 ** np.ceil(np.log10(2.0 * row["ipopt_max_multiplier"]))
        exact = scvx(sub, ref.X, ref.U, replace(opt, penalty_weight=float(lam)))
        row.update(scp_exact_lambda=float(lam), scp_exact_status=exact.status,
                   scp_exact_iter=exact.stats["iterations"],
                   scp_exact_change=_rel(exact.stats["objective"], ref.cost))
    if collocation:
        row.update(_collocation(problem, N, res, sub, opt))
    return row


def _collocation(problem, N, res, sub, opt) -> dict:
    """Collocation ``hard`` trapezoidal through the registry: its NLP at SCP's answer (no
    iteration, bounds not pushed: objective and primal infeasibility there), its own run
    (the bench column), that answer measured on SCP's mesh, and IPOPT on the mesh NLP and
    SCP started from it."""
    CollocationOptions = get("collocation").options  # by name: methods don't import methods

    base = {"formulation": "hard", "scheme": "trapezoidal", "N": N}
    at = solve(problem, "collocation", CollocationOptions(
        **base, start="direct", max_iter=0,
        ipopt={"bound_push": 1e-12, "bound_frac": 1e-12}), guess=res)
    first = at.history[0] if at.history else {}
    col = solve(problem, "collocation", CollocationOptions(**base))
    Xc, Uc, _ = starting_point(problem, N, col)
    mesh = sub.mesh
    ipopt_at = ipopt_reference(mesh, Xc, Uc, WARM_START)
    scp_at = scvx(sub, Xc, Uc, opt)
    J = col.stats["objective"]
    # SCP from collocation's own start: the paper formulation on the same scheme and N,
    # which collocation ``hard`` solves first (``homotopy_direct_first``).
    paper = solve(problem, "collocation", CollocationOptions(**{**base, "formulation": "paper"}))
    same = solve(problem, "scp", opt, guess=paper)
    return {
        "colloc_at_scp_cost_diff": _rel(at.stats["objective"], res.stats["objective"]),
        "colloc_at_scp_inf_pr": first.get("inf_pr"),
        "colloc_status": col.status, "colloc_iter": col.stats.get("iterations"),
        "colloc_cost": col.stats.get("objective"), "colloc_total_s": col.stats.get("total_s"),
        "colloc_on_mesh_cost_diff": _rel(mesh.cost(Uc), col.stats["objective"]),
        "colloc_on_mesh_defect": float(np.abs(mesh.defects(Xc, Uc)).max()),
        "colloc_on_mesh_g_plus": float(np.maximum(mesh.constraints(Xc, Uc), 0.0).max()),
        "ipopt_at_colloc_iter": ipopt_at.stats["iterations"],
        "ipopt_at_colloc_change": _rel(ipopt_at.cost, J),
        "scp_at_colloc_status": scp_at.status, "scp_at_colloc_iter": scp_at.stats["iterations"],
        "scp_at_colloc_change": _rel(scp_at.stats["objective"], J),
        "scp_same_start_status": same.status, "scp_same_start_iter": same.stats["iterations"],
        "scp_same_start_s": same.stats["total_s"],
        "scp_same_start_gap": _rel(same.stats["objective"], J),
    }


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the benchmark and print one line per scenario."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["table1", "table2", "obstacle"])
    ap.add_argument("--N", type=int, default=20)
    ap.add_argument("--solver", default="CLARABEL", choices=["CLARABEL", "OSQP"])
    ap.add_argument("--no-collocation", action="store_true")
    ap.add_argument("--second-order-correction", action="store_true",
                    help="SCPOptions.second_order_correction for every SCP run")
    args = ap.parse_args(argv)
    rows = []
    for name in args.scenarios:
        row = bench_one(name, args.N, args.solver, not args.no_collocation,
                        args.second_order_correction)
        rows.append(row)
        print(" ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in row.items()), flush=True)
    return rows


if __name__ == "__main__":
    main()
