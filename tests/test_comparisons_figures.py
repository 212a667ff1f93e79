"""The overlay figures on hand-made logs: torque bounds drawn, failed runs marked."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd

from gaitbench.comparisons.figures import Run, _overlay, torque_limits, torque_panels


def _log(values: float | np.ndarray, qmax: float = 150.0):
    t = np.linspace(0.0, 0.3, 31)
    frame = pd.DataFrame({"t": t, **{f"tau_{j}": np.broadcast_to(values, t.shape) * j
                                     for j in range(1, 7)}})
    return SimpleNamespace(topics={"/biped/torque": frame},
                           run={"active_joints": [1, 3, 4, 5]},
                           metadata={"scenario": {"torque_max": [qmax] * 6}})


def test_torque_panels_show_the_box_and_say_when_a_failed_run_leaves_them():
    logs = {"good": Run(_log(np.linspace(-10, 10, 31)), True, "converged"),
            "diverged": Run(_log(1e4), False, "max_iter")}
    assert torque_limits(logs) == {"tau_1": 150.0, "tau_3": 150.0, "tau_4": 150.0,
                                   "tau_5": 150.0}
    fig = _overlay(logs, "/biped/torque", torque_panels(logs), "torque (N m)", "t",
                   limits=torque_limits(logs))
    ax = fig.axes[0]  # Q1: the good run spans +-10 N m, the box +-150 N m
    lo, hi = ax.get_ylim()
    assert lo < -150.0 and hi > 150.0
    bounds = sorted(line.get_ydata()[0] for line in ax.lines if line.get_linestyle() == "--"
                    and line.get_color() == "0.5")
    assert bounds == [-150.0, 150.0]
    assert any("failed run leaves the axes" in text.get_text() for text in ax.texts)
    locked = fig.axes[1]  # joint 2 is locked: no box drawn
    assert not [line for line in locked.lines if line.get_color() == "0.5"]


def test_an_infeasible_run_is_named_in_the_legend_and_dotted():
    """Converged runs whose motion breaks a constraint looked like feasible ones in the
    overlays (only failed runs were marked)."""
    from gaitbench.comparisons.figures import Run, _legend

    bad = Run(None, True, "converged", "contact_A 430 > 8.55; contact_B 400 > 8.55")
    assert _legend("pmp", bad) == "pmp (infeasible: contact_A 430 > 8.55)"
    assert bad.style["ls"] == ":"
    good, failed = Run(None, True, "converged"), Run(None, False, "max_iter")
    assert (_legend("pmp", good), good.style["ls"]) == ("pmp", "-")
    assert (_legend("pmp", failed), failed.style["ls"]) == ("pmp (failed: max_iter)", "--")
