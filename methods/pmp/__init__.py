"""The paper's indirect method: maximum principle (eqs. 36-40) solved by shooting."""

from gaitbench.methods.registry import MethodSpec, register

from .options import PMPOptions
from .solver import run

register(MethodSpec("pmp", PMPOptions, run,
                    "Pontryagin maximum principle, transition-matrix (multiple) shooting"))

__all__ = ["PMPOptions", "run"]
