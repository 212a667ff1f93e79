"""The 'paper' and 'hard' formulations are one problem where no hard constraint is active.

'paper' minimises J (31) + J_penalty (32) under the torque box only; 'hard' minimises J (31)
under the torque box, N_A, N_B >= 0 (29) and h(q) <= 0 (23, 25). Both have the torque box. If
at the 'paper' optimum the penalty is zero and both normal forces are positive, that point
is a KKT point of 'hard' too, so both must return it.
"""

from dataclasses import replace

import numpy as np
import pytest

from gaitbench.methods.collocation import CollocationOptions, run
from gaitbench.problems import Problem, paper_problem


def _gentle_problem() -> Problem:
    """Table I without joint bounds and clearance points (so h and the penalty vanish) and
    with a heavy weight on the stance-ankle torque (xi_1), which keeps the stance foot
    loaded at heel and toe (the contact forces of eqs. 27-28)."""
    sc = paper_problem("table1").scenario
    return Problem(replace(sc, name="table1_free", xi=(100.0, *sc.xi[1:]), bounds={},
                           clearance_points=()))


def test_paper_and_hard_agree_when_no_hard_constraint_is_active():
    problem = _gentle_problem()
    paper = run(problem, CollocationOptions(formulation="paper", N=30))
    assert paper.success, paper.status
    sol, model, n = paper.solution, problem.model, problem.n
    qa = sol.x[:, :n]
    penalty = np.array([float(problem.penalty(q)) for q in qa])
    contact = np.array([np.array(model.contact_state(x, Q)).ravel()[:2]
                        for x, Q in zip(sol.x, sol.Q, strict=True)])
    # the premise: nothing the hard formulation adds is active at the paper optimum
    assert np.max(penalty) == 0.0
    assert np.min(contact) > 0.0

    hard = run(problem, CollocationOptions(formulation="hard", N=30, start="direct"), paper)
    assert hard.success, hard.status
    assert hard.stats["objective"] == pytest.approx(paper.stats["objective"], rel=1e-6)
    assert np.allclose(hard.solution.x, sol.x, atol=1e-4)
    assert np.allclose(hard.solution.Q, sol.Q, atol=1e-2)
