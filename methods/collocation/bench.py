"""Benchmark of the collocation method: energies of the paper scenarios, and Table I timings
(cold and warm, paper and hard, trapezoidal and Hermite-Simpson, N = 25 .. 1000).

Figures in this module's docstrings are dated; those from before commit ``29322c4`` read
O of eqs. (16)-(17) under the stance ankle, and cold starts before ``8ed075b`` began from
the straight-interpolation guess (docs/results.md says what each change moved).

    python -m gaitbench.methods.collocation.bench [--quick] [--energies] [--formulation F]
        [--N 25 50 ...] [--schemes trapezoidal hermite-simpson] [--repeats 3]
    python -m gaitbench.methods.collocation.bench --torque-limits 150 300 400
        [--scenarios table3_heel_up table4_swing_ankle]

Prints one line per (formulation, scheme, N). Times are wall-clock seconds on this machine
(medians over ``--repeats``; cpu = process CPU time of the same solves, less sensitive to
other processes on a shared machine), with the load average printed first:

- cold: the NLP cache cleared, then a fresh ``Problem`` (its end postures and neutral
  guess, ``problems/guess.py``: ~0.05 s) + build + solve in this process (the compiled per-point
  functions come from the disk cache; ``compile`` is the one-off cost of compiling them for
  a new model, measured in a fresh temporary cache directory);
- warm: re-solve of the step length L + ``--warm-step`` (1 mm by default: neighbouring
  steps of a sweep) from the cold solution, same NLP, primal and dual start. Table I's cost
  is steep in L (J = 0.035 at L = 0.51 m, 0.051 at +5 mm, 0.197 at +1 cm, paper HS N = 100),
  so a 1 cm step is not a small perturbation; ``--warm-step 0.01`` shows it.

Measured 2026-12-14 on the shared 2-core machine, load average 2.8-3.5 (other engineers'
solves running: wall times ~1.3-2x an idle machine; cpu is this process only), derivatives
'blocks', compiled point functions (one-off compile 0.7 s paper, 1.6 s hard). Cold = build
+ solve, wall median of 3 (1 for N >= 400); warm = step +1 mm. 'hard' cold includes its
homotopy (paper solve, then 4 hard solves).

    form  scheme     N    cold s  (cpu)   build   it  ms/it        J   warm s (cpu)  it
    paper trap      25    0.280  (0.166)  0.015   38    4.3  0.070772   0.020 (0.012)  3
    paper trap      50    0.282  (0.212)  0.015   29    7.1  0.070075   0.018 (0.018)  3
    paper trap     100    0.409  (0.290)  0.035   27   13.4  0.069722   0.054 (0.034)  4
    paper trap     200    1.221  (0.853)  0.035   33   27.3  0.069643   0.098 (0.074)  4
    paper trap     400    1.320  (0.866)  0.095   18   57.7  0.069619   0.208 (0.148)  4
    paper trap    1000    5.471  (3.368)  0.272   16  300.3  0.069613   1.025 (0.656)  3
    paper HS        25    0.297  (0.183)  0.025   31    8.0  0.069481   0.018 (0.018)  3
    paper HS        50    0.322  (0.262)  0.022   23   12.0  0.069616   0.045 (0.044)  4
    paper HS       100    0.635  (0.466)  0.097   20   23.9  0.034619   0.093 (0.068)  3
    paper HS       200    1.957  (1.417)  0.066   33   46.9  0.069611   0.257 (0.188)  4
    paper HS       400    4.493  (2.837)  0.187   19  219.5  0.069611   0.825 (0.535)  3
    paper HS      1000   21.755 (15.748)  0.548   55  378.8  0.069580   2.033 (2.030)  5
    hard  trap      25    0.368  (0.284)  0.028   51    4.5  0.071692   0.033 (0.021)  3
    hard  trap      50    0.645  (0.457)  0.036   47   11.9  0.075447   0.116 (0.074)  9
    hard  trap     100    0.796  (0.573)  0.035   42   15.9  0.071081   0.094 (0.066)  3
    hard  trap     200    4.211  (3.006)  0.051   95   41.7  0.072932   0.377 (0.221)  7
    hard  trap     400   13.868  (9.882)  0.099  148   91.3  0.073876   0.790 (0.607)  9
    hard  trap    1000   30.517 (30.423)  0.285  163  182.7  0.087061   2.702 (2.732) 13
    hard  HS        25    0.558  (0.432)  0.053   50    8.7  0.070759   0.054 (0.047)  4
    hard  HS        50    1.366  (0.924)  0.068   49   24.6  0.073070   0.224 (0.141)  8
    hard  HS       100    1.275  (0.872)  0.060   26   39.4  0.034619   0.171 (0.146)  3
    hard  HS       200   13.899  (9.837)  0.101  148   95.6  0.096591   0.772 (0.764) 10
    hard  HS       400   19.651 (19.714)  0.200  145  132.4  0.093405   1.441 (1.438) 10
    hard  HS      1000  113.306 (115.06)  0.472  294  381.2  0.070986  21.994 (19.51) 58

Again after the homotopy start began with a direct hard solve from the paper solution
(``homotopy_direct_first``, commit a3f138d), Hermite-Simpson only, same machine, load
average 1.8-2.6 (two other engineers' solves running), wall medians of 3 (1 for N >= 400):

    form  N     cold s (cpu)     build  solve   it  ms/it       J   warm s (cpu)  it
    paper   50  0.173 (0.173)   0.016  0.138   23    6.0  0.069616  0.030 (0.030)  4
    paper  100  0.282 (0.282)   0.030  0.264   20   13.2  0.034619  0.047 (0.047)  3
    paper  200  0.845 (0.832)   0.046  0.769   33   23.3  0.069611  0.171 (0.164)  4
    paper  400  1.892 (2.053)   0.114  1.703   19   89.6  0.069611  0.313 (0.312)  3
    paper 1000 15.111 (11.958)  0.285 14.580   55  265.1  0.069580  2.892 (1.997)  5
    hard    50  0.786 (0.553)   0.044  0.672   44   15.3  0.073070  0.138 (0.105)  8
    hard   100  0.640 (0.476)   0.039  0.601   26   23.1  0.034619  0.163 (0.089)  3
    hard   200  9.652 (6.802)   0.131  9.690  150   64.6  0.074855  0.561 (0.561) 12
    hard   400 17.209 (20.016)  0.134 16.918  152  111.3  0.095429  1.291 (1.288) 11
    hard  1000 26.222 (23.588)  0.366 25.370   99  256.3  0.070986 36.693 (24.08) 53

Table I hard HS N = 100 against the issue's targets: cold 0.44 s wall / cpu median of 5 at
load ~1.9 (0.48 cpu above, 0.76 cpu at load 2.6), warm (+1 mm) 0.085 s median of 5.
Per iteration, hard grows 17x from N = 50 to 1000 (20x the points), about linear; paper
44x, with a jump between 200 and 400 that A/B runs did not pin down (single-threaded BLAS
around IPOPT made no measurable difference: 135 vs 139 ms/it at N = 400, 4 alternating
runs). Totals are not linear in N because IPOPT's iteration count is not constant (hard
N = 200 and 400 cold take ~150 iterations against 26 at N = 100).

Where the paper formulation's jump sits (table1 HS, warm cache, best cpu time of 2 runs,
load 3.4-4.4 from two other engineers' jobs; cpu time because the wall time doubled under
that load). The structure is not the cause: the KKT matrices grow exactly linearly (paper
N = 200 / 400: 6416 / 12816 variables, Jacobian nnz 62436 / 124836, at most 29 per row,
24 per column; Hessian nnz 15639 / 31239). IPOPT's timing statistics at paper N = 400: of 1.69 s
cpu, 1.11 s in the primal-dual system solves (MUMPS), counted partly inside the 0.92 s of
UpdateBarrierParameter (the adaptive mu oracle solves the system too); but the jump is in
the solves themselves, it stays with the monotone mu strategy:

    form   N   mu        it  cpu s   ms/it  |  mu        it  cpu s   ms/it
    paper  100 adaptive  20   0.24   12.1   |  monotone  27   0.32   11.6
    paper  200 adaptive  33   0.76   23.1   |  monotone  25   0.47   18.7
    paper  400 adaptive  19   2.02  106.1   |  monotone  52   4.26   82.0
    paper 1000 adaptive  55  11.40  207.2   |  monotone  40   8.90  222.4
    hard   100 adaptive  26   0.48   18.5   |  monotone 124   3.25   26.2
    hard   200 adaptive 150   6.98   46.5   |  monotone 164   7.99   48.7
    hard   400 adaptive 152  19.46  128.0   |  monotone 294  38.98  132.6
    hard  1000 adaptive  99  29.12  294.2   |  (not run to the end)

So per iteration both formulations grow 16-17x from N = 100 to 1000 (10x the points) at
this load, the paper one with a 4.4-4.6x step from 200 to 400 under either mu strategy and
the hard one more evenly (2.5-2.8x per doubling). Also tried at N = 400, no cure
(differences within the load noise): MUMPS orderings (mumps_pivot_order 0 AMD, 2 AMF,
4 PORD, 5 METIS, 6 QAMD against the automatic 7), and glibc malloc thresholds
(MALLOC_MMAP_THRESHOLD_ / MALLOC_TRIM_THRESHOLD_ 4 GiB: system time 0.27 -> 0.08 s,
total unchanged). Not resolved then: a cache effect of the factor size was the guess.

Resolved 2026-12-15 on an idle machine (load 0.2-1.6, nothing else running; b7274f2 with
``blas_threads`` added, ``--schemes hermite-simpson trapezoidal``): the jump is not in the
problem. casadi's MUMPS calls casadi's own OpenBLAS, which runs one thread per core and
uses the second once the dense fronts are large enough, from N = 400 on here (cpu time
becomes 2x the wall time). On two cores that are shared (the suite's two workers, other
engineers' jobs at load 3-4 when the tables above were taken) the second thread costs
instead of saving. ``CollocationOptions.blas_threads`` (default 1, ``blas.py``) now sets
it. Table I, idle, medians of 3 below N = 400 (1 above), wall s (cpu s); the one-thread
column was run with OPENBLAS_NUM_THREADS=1, which the option matches (paper HS N = 1000:
7.8 s wall, 7.8 s cpu through the option against 8.0 / 14.9 s without):

    form  scheme  N     1 BLAS thread: cold  it  ms/it   warm  |  OpenBLAS default: cold  ms/it
    paper HS      100   0.258 (0.258)  20   11.0   0.042  |   0.281 (0.281)   11.5
    paper HS      200   0.795 (0.795)  33   21.8   0.110  |   0.845 (0.845)   23.2
    paper HS      400   1.191 (1.191)  19   54.6   0.262  |   1.309 (2.409)   60.6
    paper HS     1000   7.727 (7.725)  55  134.1   1.481  |   7.965 (14.77)  138.3
    paper trap   1000   1.531 (1.530)  16   79.4   0.325  |
    hard  HS      100   0.497 (0.497)  26   15.6   0.090  |   0.473 (0.472)   14.9
    hard  HS      200   7.002 (6.997) 150   49.8   0.649  |   6.868 (6.862)   44.7
    hard  HS      400  14.257 (14.25) 152   91.8   1.256  |  17.886 (33.76)  115.6
    hard  HS     1000  19.558 (19.55)  99  190.1  14.105  |  25.095 (44.09)  244.1
    hard  trap   1000   8.541 (8.539)  80  101.6   1.479  |

Per IPOPT iteration the solve now grows about linearly: paper HS 11.0 -> 134 ms from
N = 100 to 1000 (12x for 10x the points; 2.5x from 200 to 400), hard HS 49.8 -> 190 ms
from 200 to 1000 (3.8x for 5x). The totals are not linear because the iteration count
is not constant (hard 26 at N = 100, 150 at 200: other local optima, J 0.0346 / 0.0749).
Two copies side by side (2-core load 2, paper HS N = 1000): 153-155 ms/it with
OpenBLAS's default, 136-140 with one thread. Table I hard HS N = 100 against the issue's
targets here: cold 0.497 s (median of 3), warm +1 mm 0.090 s.

Then (commit 5b18efe, 2026-12-15 05:20, load ~1) the model's point function ``fun`` was
compiled too (it had been interpreted SX, inside nlp_f, nlp_g, grad_f and jac_g: 60 of the
85 ms of function time of a paper HS N = 100 solve). Same iterations and J, one run each
(N = 100: medians of 5, two runs, alternating with the old code: 0.432-0.449 s cold,
0.085-0.091 s warm):

    form  scheme  N     cold  it  ms/it   warm
    paper HS      100   0.205  20    8.1  0.032
    paper HS      200   0.624  33   16.7  0.091
    paper HS      400   0.965  19   44.0  0.215
    paper HS     1000   6.434  55  110.9  1.257
    paper trap   1000   1.153  16   58.8  0.226
    hard  HS      100   0.358  26   10.7  0.062
    hard  HS      200   4.269 150   27.5  0.395
    hard  HS      400   9.441 152   60.3  0.874
    hard  HS     1000  15.105  99  145.5 10.610
    hard  trap   1000   6.241  80   73.5  1.137

Before (derivatives='casadi', expanded SX): table1 paper HS N = 100 build 3.6 s, solve
0.55-0.6 s, same 20 iterations and J, same load. Per iteration, IPOPT's own work (MUMPS,
the adaptive mu oracle) is now most of the time: at N = 100 the NLP functions take ~5 ms
of ~24 ms per iteration, the Lagrangian Hessian 0.25 ms. Per-iteration time grows about
linearly up to N = 200-400 and faster beyond (MUMPS; not resolved). Several local minima:
HS N = 100 finds J = 0.0346, the other meshes 0.0696 (both 'paper' and 'hard').

The part beyond linear was MUMPS's MC64 permutation, run in its analysis once per IPOPT
call (1.76 s of a 4.6 s hard HS N = 1000 solve, 2026-12-15 21:20 UTC); since ``049a6b1``
MUMPS orders by AMD without it (``CollocationOptions.mumps_analysis``), and that solve takes
2.7 s (docs/results.md, "MUMPS's ordering changed").
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from dataclasses import replace

from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem

from . import pointfuns
from .biped import point_model
from .method import clear_cache, run
from .options import CollocationOptions


def _energy(problem, res) -> float:
    try:
        from gaitbench.problems.evaluator import evaluate

        return evaluate(problem, res.solution).energy_J
    except Exception:  # the evaluator is optional here: report what we can
        return float("nan")


def energies(formulation: str) -> None:
    """E (J) of every paper scenario, Hermite-Simpson, N = 100."""
    print(f"# energies, {formulation}, hermite-simpson, N = 100")
    for name in PAPER_SCENARIOS:
        p = paper_problem(name)
        res = run(p, CollocationOptions(formulation=formulation))
        E = _energy(p, res) if res.solution is not None else float("nan")
        print(f"{name:20s} {res.status:32s} it {res.stats['iterations']:4d} "
              f"J {res.stats['objective']:.5f} E {E:7.2f} J  paper {p.scenario.paper.energy_J} J")


def torque_limit_line(name: str, limit: float) -> str:
    """Hard HS N = 100 on scenario ``name`` with every torque limit Q_i^max set to ``limit``
    (N m): does a contact-feasible motion exist, which torques bind, and its energy.

    A diagnostic of the unstated torque box, not a scenario choice: the scenario files keep
    their limits (docs/choices.md).
    """
    base = paper_problem(name)
    p = Problem(replace(base.scenario, torque_max=(float(limit),) * len(base.scenario.torque_max)))
    res = run(p, CollocationOptions(N=100))
    peak = " ".join(f"{abs(v):5.0f}" for v in
                    (abs(res.solution.Q).max(axis=0) if res.solution is not None else []))
    E = _energy(p, res) if res.success else float("nan")
    return (f"{name:20s} Qmax {limit:6.0f} | {'ok' if res.success else res.status:28s} "
            f"s reached {res.stats.get('homotopy_s_reached', float('nan')):.3g} "
            f"it {res.stats['iterations']:5d} | max |Q| per active joint {peak} | E {E:7.1f} J")


def compile_time(formulation: str) -> tuple[float, bool]:
    """Seconds to derive and compile the point functions of Table I in an empty cache."""
    fun = point_model(paper_problem("table1"), formulation).fun
    saved, old = dict(pointfuns._CACHE), os.environ.get("GAITBENCH_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["GAITBENCH_CACHE"] = tmp
        pointfuns._CACHE.clear()
        t0 = time.perf_counter()
        pf = pointfuns.point_functions(fun)
        dt = time.perf_counter() - t0
    pointfuns._CACHE.clear()
    pointfuns._CACHE.update(saved)
    if old is None:
        os.environ.pop("GAITBENCH_CACHE", None)
    else:
        os.environ["GAITBENCH_CACHE"] = old
    return dt, pf.compiled


def _timed(f):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - t0, time.process_time() - c0


def timing_line(formulation: str, scheme: str, N: int, repeats: int, warm_step: float) -> str:
    """One benchmark line (see the module docstring)."""
    p = paper_problem("table1")
    opts = CollocationOptions(formulation=formulation, scheme=scheme, N=N)
    cold = []
    for _ in range(repeats):
        clear_cache()
        cold.append(_timed(lambda: run(Problem(p.scenario), opts)))
    res = cold[-1][0]
    near = Problem(replace(p.scenario, step_length=p.scenario.step_length + warm_step))
    warm = [_timed(lambda: run(near, opts, res)) for _ in range(repeats)]
    w = warm[-1][0]

    def med(rows, i):
        return statistics.median(r[i] for r in rows)

    st = res.stats
    its = max(st["iterations"], 1)
    return (f"{formulation:5s} {scheme:15s} {N:5d} | cold {med(cold, 1):7.3f} s cpu "
            f"{med(cold, 2):7.3f} (build {st['build_s']:.3f}, solve {st['solve_s']:.3f}, "
            f"{its:3d} it, {st['solve_s'] / its * 1e3:6.1f} ms/it) J {st['objective']:.6f} "
            f"{'ok' if res.success else res.status} | warm {med(warm, 1):6.3f} s cpu "
            f"{med(warm, 2):6.3f} {w.stats['iterations']:3d} it "
            f"{'ok' if w.success else w.status}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--formulation", nargs="+", default=["paper", "hard"],
                    choices=["hard", "paper"])
    ap.add_argument("--schemes", nargs="+", default=["trapezoidal", "hermite-simpson"],
                    choices=["trapezoidal", "hermite-simpson", "lgr"])
    ap.add_argument("--N", nargs="+", type=int, default=[25, 50, 100, 200, 400, 1000])
    ap.add_argument("--repeats", type=int, default=3,
                    help="repeats for N <= 200 (one above)")
    ap.add_argument("--warm-step", type=float, default=0.001, help="step length change (m)")
    ap.add_argument("--quick", action="store_true", help="HS N = 100 only, 3 repeats")
    ap.add_argument("--energies", action="store_true", help="also the paper scenarios' E")
    ap.add_argument("--torque-limits", nargs="+", type=float, metavar="NM",
                    help="only the torque-box diagnostic: hard HS N = 100 of --scenarios with "
                    "every Q_i^max set to each value")
    ap.add_argument("--scenarios", nargs="+", default=["table3_heel_up", "table4_swing_ankle"],
                    choices=list(PAPER_SCENARIOS), help="scenarios of --torque-limits")
    a = ap.parse_args(argv)
    if a.torque_limits:
        for name in a.scenarios:
            for limit in a.torque_limits:
                print(torque_limit_line(name, limit), flush=True)
        return
    if a.quick:
        a.schemes, a.N = ["hermite-simpson"], [100]
    load = os.getloadavg()
    print(f"# load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cpus")
    for form in a.formulation:
        dt, ok = compile_time(form)
        print(f"# {form}: point functions derived + compiled in {dt:.2f} s (compiled: {ok})")
    for form in a.formulation:
        for scheme in a.schemes:
            for N in a.N:
                line = timing_line(form, scheme, N, a.repeats if N <= 200 else 1, a.warm_step)
                print(line, flush=True)
    if a.energies:
        for form in a.formulation:
            energies(form)


if __name__ == "__main__":
    main()
