"""Sequential convex programming (SCvx) with cvxpy (Clarabel by default, or OSQP): see
``scvx`` for the iteration, ``subproblem`` for the convex subproblem and ``ocp`` for the
transcription."""

from gaitbench.methods.registry import MethodSpec, register

from .method import run
from .options import SCPOptions

register(MethodSpec(
    "scp", SCPOptions, run,
    "SCvx successive convexification, trapezoidal mesh, cvxpy subproblems (Clarabel or OSQP)",
))

__all__ = ["SCPOptions", "run"]
