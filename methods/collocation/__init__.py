"""Direct collocation (trapezoidal, Hermite-Simpson, LGR) solved by IPOPT through CasADi.

Registered as method "collocation". Formulations: 'hard' (torque box, contact and state
constraints as hard constraints) and 'paper' (the PMP method's penalised problem).
"""

from gaitbench.methods.registry import MethodSpec, register

from . import warm
from .continuation import continuation, mesh_walk, obstacle_height_walk, step_length_walk
from .method import clear_cache, run, transcription
from .options import CollocationOptions, CollocationOptionsError

register(
    MethodSpec(
        "collocation",
        CollocationOptions,
        run,
        "direct collocation (trapezoidal / Hermite-Simpson / LGR) with IPOPT",
        warm_pack=warm.pack,
        warm_unpack=warm.unpack,
    )
)

__all__ = [
    "CollocationOptions", "CollocationOptionsError", "clear_cache", "continuation", "mesh_walk",
    "obstacle_height_walk", "run", "step_length_walk", "transcription",
]
