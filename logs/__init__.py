"""Every solve as one MCAP file: written by ``write_log``, read back by ``read``, summarised
by ``gaitbench inspect`` (``gaitbench.logs.inspect``) and re-derived from its own samples by
``gaitbench inspect --recheck`` (``gaitbench.logs.recheck``). The file layout is in
``layout``."""

from .encoding import SCHEMA_VERSION
from .errors import LogError
from .layout import FOXGLOVE_TOPICS, RECORDS, TOPICS
from .reader import RunLog, check, read
from .writer import log_name, write_log

__all__ = [
    "FOXGLOVE_TOPICS", "RECORDS", "SCHEMA_VERSION", "TOPICS", "LogError", "RunLog", "check",
    "log_name", "read", "write_log",
]
