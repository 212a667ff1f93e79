"""The implicit point dynamics of the collocation NLP are the model's eq. (10) (scaled)."""

import numpy as np

from gaitbench.methods.collocation.biped import algebraic_guess, point_model
from gaitbench.problems import paper_problem


def test_implicit_velocity_dynamics_equal_rhs_scaled():
    problem = paper_problem("table1")
    m, n = problem.model, problem.n
    rng = np.random.default_rng(0)
    for x in (problem.x0, problem.xf):
        xs = m.scale_state(x)
        u = rng.uniform(-1, 1, n)
        Z = algebraic_guess(problem, "hard", xs[None, :], u[None, :])[0]
        f, alg, _, _ = point_model(problem, "hard").fun(xs, u, Z)
        assert np.max(np.abs(np.array(alg))) < 1e-10
        assert np.allclose(np.array(f).ravel(), np.array(m.rhs_scaled(xs, u)).ravel(),
                           atol=1e-10)
