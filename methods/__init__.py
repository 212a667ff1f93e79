"""Solution methods of the BIP swing problem, chosen by name (see ``registry``).

The method packages (collocation, pmp, scp) never import each other; what they share lives
in ``gaitbench.problems``.
"""

from .registry import MethodError, MethodSpec, available, get, register, solve

__all__ = ["MethodError", "MethodSpec", "available", "get", "register", "solve"]
