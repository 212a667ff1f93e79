"""The one exception of the log package."""

from gaitbench.problems.errors import GaitbenchError


class LogError(GaitbenchError):
    """A log file cannot be read: not MCAP, truncated, or from an unknown schema version.

    The message names the file and says what is wrong with it.
    """
