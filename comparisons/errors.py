"""Errors of the comparison layer."""

from gaitbench.problems.errors import GaitbenchError


class UsageError(GaitbenchError, ValueError):
    """Bad command-line input (unknown suite, bad grid, empty results directory...)."""


class ResultsFileError(GaitbenchError, ValueError):
    """A results table that cannot be trusted: empty, not text, a row cut short or a value
    that is not of its column's type (the message names the file, row and column)."""
