"""Errors of the comparison layer."""

from gaitbench.problems.errors import GaitbenchError


class UsageError(GaitbenchError, ValueError):
    """Bad command-line input (unknown suite, bad grid, empty results directory...)."""
