"""The ``gaitbench scenarios`` command: list the bundled paper scenarios, show one resolved."""

from __future__ import annotations

import math
from typing import TextIO

from gaitbench.problems import PAPER_SCENARIOS, Problem, Scenario, get_scenario

_ANGLES = ("q1", "q2", "q6", "alpha", "bounds")
"""Fields held in radians; shown in degrees as the scenario files write them."""


def _fmt(value) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:g}"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_fmt(v)}" for k, v in value.items()) + "}"
    return str(value)


def _deg(value):
    if value is None:
        return None
    if isinstance(value, dict):
        return {k: _deg(v) for k, v in value.items()}
    if isinstance(value, tuple | list):
        return [_deg(v) for v in value]
    return math.degrees(value)


def list_scenarios(out: TextIO) -> int:
    """Print one line per bundled paper scenario with the paper's published values."""
    head = (f"{'name':<20} {'table':<14} {'L m':>5} {'T s':>5} {'dq1 rad/s':>12} "
            f"{'joints':<12} {'obst m':>6} {'E J':>6} {'v km/h':>6} {'P %':>4}")
    print(head, file=out)
    for name in PAPER_SCENARIOS:
        sc = get_scenario(name)
        joints = ",".join(str(j + 1) for j in sc.active)
        dq1 = f"{sc.dq1[0]:g}/{sc.dq1[1]:g}"
        p = sc.paper
        print(
            f"{sc.name:<20} {p.table:<14} {sc.step_length:>5g} {sc.duration:>5g} {dq1:>12} "
            f"{joints:<12} {sc.obstacle_height:>6g} {_fmt(p.energy_J):>6} "
            f"{_fmt(p.mean_speed_kmh):>6} {_fmt(p.single_support_pct):>4}",
            file=out,
        )
    print("\nShow every resolved parameter of one: gaitbench scenarios show NAME|FILE", file=out)
    return 0


def show_scenario(name_or_path: str, out: TextIO) -> int:
    """Print every resolved parameter of a scenario, and its end postures (eqs. 16-21).

    Raises:
        ScenarioError: unknown name, unreadable or malformed file, unreachable end state.
    """
    sc: Scenario = get_scenario(name_or_path)
    d = sc.to_dict()
    print(f"# {sc.name}: {sc.title}", file=out)
    print(f"source = {sc.source}", file=out)
    for key, value in d.items():
        if key in ("name", "title", "source", "penalty", "paper"):
            continue
        if key in _ANGLES and value is not None:
            print(f"{key}_deg = {_fmt(_deg(value))}", file=out)
        else:
            print(f"{key} = {_fmt(value)}", file=out)
    for group in ("penalty", "paper"):
        for key, value in d[group].items():
            print(f"{group}.{key} = {_fmt(value)}", file=out)
    problem = Problem(sc)
    print(f"locked_deg = {_fmt({j + 1: math.degrees(v) for j, v in sc.locked.items()})}",
          file=out)
    for label, st in (("toe_off", problem.start), ("heel_touch", problem.end)):
        print(f"{label}.q_deg = {_fmt([math.degrees(v) for v in st.q])}", file=out)
        print(f"{label}.dq_rad_s = {_fmt([float(v) for v in st.dq])}", file=out)
    print(f"constraints h <= 0 = {', '.join(problem.h_names)}", file=out)
    return 0
