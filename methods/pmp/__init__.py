"""The paper's indirect method: maximum principle (eqs. 36-40) solved by shooting."""

from gaitbench.methods.registry import MethodSpec, register

from . import warm
from .options import PMPOptions
from .solver import run

register(MethodSpec("pmp", PMPOptions, run,
                    "Pontryagin maximum principle, transition-matrix (multiple) shooting",
                    warm_pack=warm.pack, warm_unpack=warm.unpack))

__all__ = ["PMPOptions", "run"]
