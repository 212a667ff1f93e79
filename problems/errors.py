"""Exceptions of the problem definition. Messages name the file, the field and what is allowed."""


class GaitbenchError(Exception):
    """Base class of every error gaitbench raises on purpose."""


class ScenarioError(GaitbenchError, ValueError):
    """A scenario file or value is malformed, incomplete or out of range."""


class BoundaryError(ScenarioError):
    """The end conditions (eqs. 16-21) have no solution: unreachable step, singular posture."""


class ModelError(GaitbenchError, ValueError):
    """The model was asked for something it does not have (unknown joint, bad dimensions)."""


class InterpolantError(GaitbenchError, ValueError):
    """A torque interpolant's description (``interpolant.TorqueRule``, a log's
    ``interpolant`` record) is malformed or does not fit the solution's nodes."""
