"""Output directories of the commands, checked before anything is written into them."""

from __future__ import annotations

from pathlib import Path

from .errors import UsageError


def output_dir(path: str | Path, what: str) -> Path:
    """``path`` as a directory, created if missing.

    Raises:
        UsageError: ``path`` exists and is not a directory, or cannot be created (the message
            names the option ``what`` and the path).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{what} {path}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{what} {path}: cannot create the directory ({exc.strerror})"
                         ) from None
    return path
