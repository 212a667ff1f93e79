"""The shared BIP biped problem: model, scenarios, constraints, cost and the evaluator.

Nothing here knows about any solution method.
"""

from .errors import BoundaryError, GaitbenchError, InterpolantError, ModelError, ScenarioError
from .interpolant import PiecewiseLagrange, PiecewiseLinear, TorqueRule
from .problem import Problem, paper_problem
from .result import Costate, Evaluation, Solution, SolveResult, linear_solution
from .scenario import PAPER_SCENARIOS, Scenario, get_scenario, load_scenario, paper_scenario

__all__ = [
    "BoundaryError", "Costate", "Evaluation", "GaitbenchError", "InterpolantError",
    "ModelError", "PAPER_SCENARIOS", "PiecewiseLagrange", "PiecewiseLinear", "Problem",
    "Scenario", "ScenarioError", "Solution", "SolveResult", "TorqueRule", "get_scenario",
    "linear_solution", "load_scenario", "paper_problem", "paper_scenario",
]
