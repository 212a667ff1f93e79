"""The step as Foxglove messages: ``foxglove.SceneUpdate`` and ``foxglove.FrameTransforms``.

Axes: the paper's sagittal plane (X0 forward, Y0 up, eq. 1) is drawn in Foxglove's z-up
world as x = X0, z = Y0, y = 0; the paper's Z0 (out of the plane) is Foxglove's -y, so a link
at absolute angle theta is the rotation by theta about -y. Frame ``world`` has its origin on
the ground under the stance ankle (the model frame's origin). One scene is drawn per sample (at
most ``MAX_SCENE_FRAMES``, evenly thinned): ground, obstacle curve phi (eq. 24), stance foot,
legs, trunk, swing foot, and the normal forces N_A, N_B as arrows at the heel and toe.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gaitbench.problems import Problem

from .encoding import stamp

MAX_SCENE_FRAMES = 400
"""Most scene and transform messages per file: enough to play the step smoothly."""
WORLD = "world"
ARROW_SHARE = 0.5
"""Arrow length (m) of a normal force equal to the biped's weight."""

_ZERO_T = {"sec": 0, "nsec": 0}
_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ORIGIN = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _IDENTITY}
COLORS = {
    "ground": (0.45, 0.45, 0.45, 1.0),
    "obstacle": (0.85, 0.35, 0.1, 1.0),
    "stance": (0.1, 0.4, 0.85, 1.0),
    "swing": (0.1, 0.7, 0.3, 1.0),
    "trunk": (0.2, 0.2, 0.2, 1.0),
    "force": (0.85, 0.1, 0.1, 0.9),
}


def frame_indices(count: int, most: int = MAX_SCENE_FRAMES) -> np.ndarray:
    """Indices of the samples that get a scene: all of them, or ``most`` evenly spread
    including the first and the last."""
    if count <= most:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, most)).astype(int))


def _p(x: float, y: float) -> dict[str, float]:
    return {"x": float(x), "y": 0.0, "z": float(y)}


def _color(name: str) -> dict[str, float]:
    r, g, b, a = COLORS[name]
    return {"r": r, "g": g, "b": b, "a": a}


def _about_minus_y(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": -math.sin(0.5 * theta), "z": 0.0, "w": math.cos(0.5 * theta)}


def _line(points, color: str, loop: bool = False, thickness: float = 0.02) -> dict[str, Any]:
    return {
        "type": 1 if loop else 0,
        "pose": _ORIGIN,
        "thickness": thickness,
        "scale_invariant": False,
        "points": [_p(x, y) for x, y in points],
        "color": _color(color),
        "colors": [],
        "indices": [],
    }


def _arrow(at, force: float, unit: float) -> dict[str, Any]:
    length = abs(force) * unit
    theta = math.pi / 2 if force >= 0 else -math.pi / 2
    return {
        "pose": {"position": _p(*at), "orientation": _about_minus_y(theta)},
        "shaft_length": 0.8 * length,
        "shaft_diameter": 0.015,
        "head_length": 0.2 * length,
        "head_diameter": 0.04,
        "color": _color("force"),
    }


def _entity(t: float, ident: str, lines=(), arrows=()) -> dict[str, Any]:
    return {
        "timestamp": stamp(t),
        "frame_id": WORLD,
        "id": ident,
        "lifetime": _ZERO_T,
        "frame_locked": False,
        "metadata": [],
        "arrows": list(arrows),
        "cubes": [],
        "spheres": [],
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": [],
        "models": [],
    }


class SceneBuilder:
    """Builds the scene and transforms of one problem, sample by sample."""

    def __init__(self, problem: Problem):
        self.problem = problem
        self.full = full = problem.model.full
        foot = full.params.foot
        self.heel = (full.heel_x, 0.0)
        self.toe = (full.toe_x, 0.0)
        self.ankle = (0.0, full.ankle_height)
        self.unit = ARROW_SHARE / (full.params.total_mass * full.params.gravity)
        x0 = problem.start_data.x - 0.3
        x1 = problem.end_data.x + foot.length + 0.3
        self.ground = [(x0, 0.0), (x1, 0.0)]
        self.obstacle = None
        if problem.scenario.obstacle_height > 0.0:
            xs = problem.obstacle_start + np.linspace(0.0, problem.obstacle_span, 81)
            self.obstacle = [(x, float(problem.phi(x))) for x in xs]

    def _points(self, q: np.ndarray):
        O, G, C, D, _ = (np.array(v) for v in self.full.points(q))
        return O, G, C.ravel(), D.ravel()

    def scene(self, t: float, q: np.ndarray, N_A: float, N_B: float) -> dict[str, Any] | None:
        """The ``foxglove.SceneUpdate`` at time t (None if q is not finite)."""
        if not np.all(np.isfinite(q)):
            return None
        O, G, C, D = self._points(q)
        chain = [tuple(O[:, i]) for i in range(6)]
        trunk_end = O[:, 2] + 2.0 * (G[:, 2] - O[:, 2])
        ground = [_line(self.ground, "ground", thickness=0.01)]
        if self.obstacle is not None:
            ground.append(_line(self.obstacle, "obstacle", thickness=0.01))
        body = [
            _line([self.heel, self.toe, self.ankle], "stance", loop=True),
            _line(chain[:3], "stance"),
            _line(chain[2:], "swing"),
            _line([tuple(O[:, 2]), tuple(trunk_end)], "trunk", thickness=0.04),
            _line([chain[5], tuple(C), tuple(D)], "swing", loop=True),
        ]
        arrows = [_arrow(at, N, self.unit) for at, N in ((self.heel, N_A), (self.toe, N_B))
                  if math.isfinite(N)]
        return {
            "deletions": [],
            "entities": [
                _entity(t, "ground", ground),
                _entity(t, "biped", body),
                _entity(t, "contact_forces", arrows=arrows),
            ],
        }

    def transforms(self, t: float, q: np.ndarray) -> dict[str, Any] | None:
        """The ``foxglove.FrameTransforms`` at time t: frame link<i> at joint O_i turned by
        the absolute angle theta_i (None if q is not finite)."""
        if not np.all(np.isfinite(q)):
            return None
        O = np.array(self.full.points(q)[0])
        theta = np.cumsum(q)
        return {
            "transforms": [
                {
                    "timestamp": stamp(t),
                    "parent_frame_id": WORLD,
                    "child_frame_id": f"link{i + 1}",
                    "translation": _p(O[0, i], O[1, i]),
                    "rotation": _about_minus_y(float(theta[i])),
                }
                for i in range(6)
            ]
        }
