"""A first problem that needs no guess: the end-state embedding of the passive motion.

With the costate w(0) = 0 and no state constraint active, eq. (37) keeps w = 0 and eq. (39)
gives u = 0: the passive motion from xs_0 with the costate it carries (w stays 0 unless the
penalty of eq. 32 acts, in which case eq. 37 makes it what it must be) is an *exact*
extremal of the problem whose final state is that motion's own end state xs_pass. The
embedding walks the final target of (35)

    xs_f(lambda) = (1 - lambda) xs_pass + lambda xs_f,          lambda: 0 -> 1,

i.e. it solves H(y, lambda) = r(y) - (1 - lambda) r(y_pass) = 0, where y_pass are the
multiple-shooting unknowns of the passive motion (zero node defects, so r(y_pass) is
nonzero in its final block only: xs_pass - xs_f).

The path is followed by pseudo-arclength continuation (Keller): Euler predictor along the
tangent of the solution curve in (y, lambda), Newton corrector on H = 0 plus the
arclength condition, the step halved on a failed corrector and grown by 1.5 after a quick
one. Unlike a walk in lambda alone it passes turning points (the curve may fold back in
lambda and turn again). Once lambda passes 1 the point at lambda = 1 is interpolated on the
last chord and finished by Levenberg-Marquardt at lambda = 1 exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shooting import NewtonOutcome, ShootingProblem, levenberg_marquardt


@dataclass(frozen=True)
class EmbeddingOutcome:
    """Result of the end-state embedding."""

    outcome: NewtonOutcome
    """The final Levenberg-Marquardt solve at lambda = 1 (or the last point reached)."""
    steps: int
    """Pseudo-arclength steps tried (accepted and rejected)."""
    corrector_iterations: int
    """Newton iterations of the correctors (each one residual and Jacobian)."""
    lam: float
    """Largest lambda reached."""


def passive_unknowns(sp: ShootingProblem, par) -> np.ndarray:
    """Multiple-shooting unknowns y of the motion from (xs_0, w = 0), defect-free."""
    n2 = 2 * sp.n
    z = np.concatenate([sp.xs0, np.zeros(n2)])
    nodes = []
    for _ in range(sp.K - 1):
        z = np.array(sp.system.trajectory(z, par, sp.h))[: 2 * n2, -1]
        nodes.append(z)
    return np.concatenate([np.zeros(n2), *nodes])


def end_state_embedding(sp: ShootingProblem, par, tol: float, max_iter: int,
                        history: list[dict], label: str = "embedding", ds: float = 0.05,
                        max_steps: int = 120, corrector_tol: float = 1e-7,
                        corrector_iter: int = 6, min_ds: float = 1e-5,
                        start: np.ndarray | None = None) -> EmbeddingOutcome:
    """Solve the shooting equations of ``sp`` at ``par`` from the passive motion (or from
    ``start``: the same homotopy H(y, lambda) = r(y) - (1 - lambda) r(y_start), a Newton
    homotopy, then moves the node defects of y_start to 0 as well as the end target).

    Args:
        sp: the shooting problem (its xs_f is the final target, lambda = 1).
        par: (eps, r, c) of the system (``system.parameters``).
        tol: residual tolerance of the final solve at lambda = 1.
        max_iter: Levenberg-Marquardt iterations of that solve.
        history: one row per accepted arclength step is appended (stage, lambda, ...).
        ds: first arclength step (in the Euclidean norm of (y, lambda)).
        max_steps: arclength steps (accepted or rejected) before giving up.
        corrector_tol: max-norm of H accepted by a corrector.
        corrector_iter: Newton iterations per corrector before the step is halved.
        min_ds: give up when the step falls below this.
        start: unknowns y of lambda = 0 (None: ``passive_unknowns``).

    Returns:
        The outcome; ``outcome.converged`` says whether lambda = 1 was solved to ``tol``.
    """
    par = np.asarray(par, dtype=float)
    y0 = passive_unknowns(sp, par) if start is None else np.asarray(start, dtype=float)
    N = y0.size
    r0, _ = sp.residual(y0, par)

    def H(v):
        r, J = sp.residual(v[:N], par)
        return r - (1.0 - v[N]) * r0, np.hstack([J, r0[:, None]])

    path = follow_path(H, np.concatenate([y0, [0.0]]), history, label, float(par[0]), ds,
                       max_steps, corrector_tol, corrector_iter, min_ds)
    if path.reason:
        out = NewtonOutcome(path.v[:N], float("inf"), path.iterations, False,
                            f"embedding_{path.reason}")
        return EmbeddingOutcome(out, path.steps, path.iterations, path.lam)
    out = levenberg_marquardt(sp, path.at_one(), par, tol, max_iter, history,
                              f"{label} lambda=1")
    return EmbeddingOutcome(out, path.steps, path.iterations + out.iterations, path.lam)


@dataclass(frozen=True)
class PathOutcome:
    """Where ``follow_path`` stopped."""

    v_prev: np.ndarray
    """The last accepted point but one, (y, lambda)."""
    v: np.ndarray
    """The last accepted point (lambda >= 1 when ``reason`` is empty)."""
    steps: int
    """Arclength steps tried (accepted and rejected)."""
    iterations: int
    """Corrector iterations (one H and Jacobian each)."""
    lam: float
    """Largest lambda reached."""
    reason: str
    """'' (lambda = 1 passed), 'steps' (``max_steps`` used up) or 'step_size'."""

    def at_one(self) -> np.ndarray:
        """The unknowns y at lambda = 1, interpolated on the last chord."""
        a = (1.0 - self.v_prev[-1]) / (self.v[-1] - self.v_prev[-1])
        return self.v_prev[:-1] + a * (self.v[:-1] - self.v_prev[:-1])


def follow_path(H, v: np.ndarray, history: list[dict], label: str, eps: float,
                ds: float = 0.05, max_steps: int = 120, corrector_tol: float = 1e-7,
                corrector_iter: int = 6, min_ds: float = 1e-5) -> PathOutcome:
    """Pseudo-arclength continuation (Keller) of H(y, lambda) = 0 from v = (y, lambda)
    until lambda passes 1.

    H(v) returns (H, [dH/dy, dH/dlambda]). Euler predictor along the unit tangent (its
    orientation kept by the previous tangent, so turning points in lambda are passed),
    Newton corrector on H = 0 plus the arclength condition; a failed corrector halves the
    step, one that needed at most 2 iterations grows it by 1.5. One history row per
    accepted step (stage ``label``, 'alpha' = lambda, 'step' = arclength step).
    """
    N = v.size - 1

    def tangent(A, t_prev):
        rhs = np.zeros(N + 1)
        rhs[N] = 1.0
        t = np.linalg.solve(np.vstack([A, t_prev]), rhs)
        return t / np.linalg.norm(t)

    t = np.zeros(N + 1)
    t[N] = 1.0
    t = tangent(H(v)[1], t)
    steps = its = 0
    lam_max = float(v[N])
    v_prev = v
    while v[N] < 1.0:
        if steps >= max_steps or ds < min_ds:
            reason = "steps" if steps >= max_steps else "step_size"
            return PathOutcome(v_prev, v, steps, its, lam_max, reason)
        steps += 1
        vp = v + ds * t
        w, ok, res = vp.copy(), False, float("inf")
        A = None
        for k in range(corrector_iter + 1):
            h, A = H(w)
            its += 1
            res = float(np.max(np.abs(h)))
            if res <= corrector_tol:
                ok = True
                break
            if not np.isfinite(res) or k == corrector_iter:
                break
            try:
                w = w - np.linalg.solve(np.vstack([A, t]),
                                        np.concatenate([h, [t @ (w - vp)]]))
            except np.linalg.LinAlgError:
                break
        if not ok:
            ds *= 0.5
            continue
        try:
            t_new = tangent(A, t)
        except np.linalg.LinAlgError:
            ds *= 0.5
            continue
        history.append({"stage": label, "eps": eps, "iter": steps,
                        "residual": res, "step": ds, "alpha": float(w[N])})
        v_prev, v, t = v, w, t_new
        lam_max = max(lam_max, float(v[N]))
        if k <= 2:
            ds *= 1.5
    return PathOutcome(v_prev, v, steps, its, lam_max, "")
