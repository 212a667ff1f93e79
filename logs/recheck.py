"""``gaitbench inspect --recheck FILE...``: the evaluator's headline numbers re-derived from
a log alone and compared with the numbers it reports (which the results table copies).

What is re-derived, and from what:

- The problem, from the ``scenario`` metadata record (every resolved parameter;
  ``scenario_from_record`` inverts ``Scenario.to_dict``). The record is what the evaluator
  used; the attached file is the one the scenario was read from, which a scenario changed
  in Python (``dataclasses.replace``) no longer matches, so it is the fallback for a log
  without a usable record and otherwise a cross-check named in the table's head.
- From the fine-grid samples (/biped/state q, dq; /biped/torque tau), by the evaluator's
  own functions (``problems.evaluator.sample_rates``, ``end_state_error``,
  ``violation_families``, ``merits``): the energy E, the costs J and J_r, the normal
  forces N_A, N_B and F_X (against every logged /biped/contact sample) and their minima,
  the momenta M(q) dq (against the logged p), the peak torque, the largest violation of
  each constraint family and of all, the mean speed and P; then the feasibility verdict
  (``evaluator.infeasibilities``) of the recomputed numbers, which must be the logged
  one's with the same failed checks. A family's violation is the larger of the fine
  grid's and the method's nodes' (the row's note says when the nodes decide it).
- From the method's own nodes (/solver/nodes: the ``Solution`` the evaluator judged, t,
  x = (qa, p) and Q as the method returned them): the fine grid's angles and rates,
  which must be the nodes' interpolant (``evaluator.fine_states``), and each family's
  violation at the nodes, against the logged ``violations_mesh``. A log written before
  2026-12-25 has no nodes: its nodes' violations are the logged ``violations_mesh``, and
  the table's head says so.
- From the nodes and the ``interpolant`` record (the solution's ``torque_rule``,
  ``problems.interpolant``: for collocation the scheme's piecewise Lagrange polynomials,
  for SCP numpy.interp's straight lines, for PMP the control law of eq. (39) along a
  cubic Hermite spline of the costates and their rates, which the record carries): the
  torque at every fine-grid time, which must be the logged /biped/torque sample, and the
  rule's node times (a piecewise Lagrange rule's polynomials, a costate law's nodes),
  which must be the logged node times, and a costate law's costates, which must be the
  /biped/costate messages. So the judged torques are tied to the solver's output too.
  Where the record says the torque is a method's own closure (no rule), or a log has no
  record (written before it was added, 2026-12-25; PMP logs before the
  costate law was added, the same day), the torques between nodes are not rebuilt: the
  logged samples are taken as they are, and the line above the verdict says so.
- By re-simulation (``evaluator.resimulate``: interval by interval, DOP853 at 1e-10) from
  the scenario's initial state: the dynamic consistency (final heel's distance to its
  target), the final heel speed and the final state error (``evaluator.final_errors``).
  Where the torques were rebuilt (above), under those: the evaluator's own integration,
  over the same node intervals, of the same function, so the numbers come back bit for
  bit and the tolerance is ``RESIM_FLOOR`` alone. Otherwise (a method's closure, a log
  from before the ``interpolant`` record) under the logged torque samples joined by straight
  lines, with the measured tolerance below. The run record's copies of energy_J, cost,
  max_violation and dyn_consistency, when they differ from the evaluation record's, get
  rows of their own.

Tolerances, and the measurements behind them (40 logs: table1, table2, obstacle,
table3_heel_up, table4_swing_ankle, table5_flexed_knee x collocation-paper, -hard-trap,
-hard-hs, pmp, scp; pmp-continuation on table1, obstacle, table4; -hard-lgr, -hard-hs:N=30
and -hard-trap:N=30 on table1 and the obstacle; the smoke suite's run; 2026-12-21):

- Computed from the samples: ``ROUNDOFF_REL`` = 1e-9 of the quantity's scale (the logged
  value; a series' largest logged magnitude; forces at least BIP's weight), ``TOLERANCES``.
  The logged q, dq and tau are the evaluator's own fine-grid inputs (JSON floats
  round-trip exactly), and on all 40 logs every such quantity came back bit for bit:
  difference 0. The tolerance is for a log rechecked elsewhere (other libm, CasADi or
  numpy): inputs one rounding apart, the momenta p read back through M_r(q)^-1 instead of
  the rates, moved the forces by up to 3e-8 N (3.5e-11 of BIP's weight, on
  table5_flexed_knee), E by 2.5e-13 relative and the rates by 3.3e-10 rad/s; 1e-9 is 30x
  that and 1e7 times below a 1 % change.
- The rebuilt torques: ``INTERPOLANT_REL`` = 1e-12 of the largest logged torque (plus
  1e-12 N m). The rule is evaluated by the very arithmetic the method's torque used
  (``rule.bind``) on the logged node torques, so where the log was written every sample
  comes back bit for bit (difference 0); the margin is for a recheck on another BLAS,
  whose dot product of the basis with the node torques may round a few units in the last
  place differently. A torque sample changed by 1e-6 N m is 3000 times over it at 300 N m.
  The node times: ``ROUNDOFF_REL`` of the swing's duration (the method computes them as
  its reduced times times T-bar, the rule as (k + c) h).
- Re-simulated under the rebuilt torques: on the HS, trapezoidal, LGR and SCP logs of
  Table I and the obstacle (N = 20-30, 2026-12-25) every end error came back with
  difference 0, including LGR N = 20 on Table I, whose final heel speed the straight
  lines had put 5.5e-6 m/s off against a measured tolerance of 4.6e-6 (a false
  disagreement: LGR's torques jump at mesh points).
- Re-simulated under straight lines: the evaluator integrated under the method's own
  torque interpolant (Hermite-Simpson's quadratics, LGR's polynomials, PMP's costate
  law), the recheck under
  straight lines between the 2001 samples, so the two differ by that interpolation error
  (integrating the method's own interpolant over the same 2000 intervals reproduces the
  logged dyn_consistency to 1.3e-11 m; 10x denser samples shrink the difference 100x).
  Measured |recomputed - logged dyn_consistency|: 5e-14 to 6e-11 m where the method's
  interpolant is linear with nodes on the samples (trapezoidal N = 50, scp), 1e-7 to
  4e-7 m for trapezoidal N = 30 (nodes between samples), 1e-10 to 1.9e-6 m for
  Hermite-Simpson and PMP, 6e-7 and 6.2e-6 m for LGR, and on failed runs 2.9e-3 m
  (table4 Hermite-Simpson, infeasible problem), 1.8e-2 m and 0.13 m (pmp-continuation's
  diverged motions, 1.04 m and 0.38 m from their targets). No fixed tolerance fits both
  ends, so each log measures its own: the recheck re-simulates again under every other
  sample, and for an error of order h^p its own error is 1/(2^p - 1) of the change that
  makes. Measured ratios: 0.07-0.40 for the dynamic consistency with smooth torques
  (p = 2, expected 1/3; up to 0.96 for the heel speed and final state), 1.03-1.21 for LGR
  on the obstacle (torques that jump between samples, p = 1), up to 1.48 on the diverged
  runs. The tolerance is ``RESIM_FLOOR`` (1e-8 m, 1e-7 m/s, 1e-6 rad and rad/s: the two
  integrations' own error, measured up to 6e-11 m, 7e-10 m/s, 1e-8) plus
  ``RESIM_SAFETY`` = 3 times that change: every measured log agrees with margin 2, and
  on the converged runs the dyn_consistency tolerance came to 1e-8 to 1.8e-5 m, at most
  1/50 of the feasibility bound ``DYNAMICS_TOL`` (1 mm).

``gaitbench inspect --recheck`` (``inspect.run_inspect``) exits 0 when every quantity of
every log agrees, 1 when one disagrees (the table's last line names it), 2 when a file
cannot be rechecked (damaged, not a gaitbench log, no motion or no evaluation: nothing to
recheck, or no scenario to rebuild the problem from), each reported as
``gaitbench: error: FILE: ...``.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gaitbench.problems import GaitbenchError, Problem, Scenario, Solution
from gaitbench.problems import evaluator as ev
from gaitbench.problems.biped import BIP, GRAVITY
from gaitbench.problems.interpolant import (
    CostateLaw,
    PiecewiseLagrange,
    TorqueRule,
    rule_from_record,
)
from gaitbench.problems.scenario import parse_scenario

from .errors import LogError
from .reader import RunLog, read


class RecheckError(LogError):
    """A readable log that cannot be rechecked: no motion, no evaluation, or a scenario
    that cannot be rebuilt (the message names the file and says why)."""


@dataclass(frozen=True)
class Tolerance:
    """How far a recomputed number may be from the logged one: ``abs + rel * scale``."""

    rel: float
    """Relative part, of the quantity's scale (``of``)."""
    abs: float
    """Absolute floor, in the quantity's unit."""

    def of(self, scale: float) -> float:
        """The allowed |difference| for a quantity of magnitude ``scale`` (the logged
        value, or the largest logged value of a series)."""
        return self.abs + self.rel * abs(scale) if math.isfinite(scale) else self.abs


ROUNDOFF_REL = 1e-9
"""Relative tolerance of a quantity computed from the same samples by the same formula."""

_WEIGHT_N = BIP.total_mass * GRAVITY
TOLERANCES: dict[str, Tolerance] = {
    "energy_J": Tolerance(ROUNDOFF_REL, 1e-12),
    "cost": Tolerance(ROUNDOFF_REL, 1e-15),
    "force": Tolerance(ROUNDOFF_REL, ROUNDOFF_REL * _WEIGHT_N),
    "momentum": Tolerance(ROUNDOFF_REL, 1e-12),
    "torque": Tolerance(ROUNDOFF_REL, 1e-12),
    "violation": Tolerance(ROUNDOFF_REL, 1e-12),
    "speed": Tolerance(ROUNDOFF_REL, 1e-12),
    "angle": Tolerance(ROUNDOFF_REL, 1e-12),
    "rate": Tolerance(ROUNDOFF_REL, 1e-12),
    "time": Tolerance(ROUNDOFF_REL, 1e-15),
    "interpolant": Tolerance(1e-12, 1e-12),
}
"""Tolerance per kind of quantity computed from the samples (module docstring: what was
measured). The contact families' violations (N) take "force"'s; "interpolant" is the
rebuilt torques' (``INTERPOLANT_REL``), "time" the interpolant's node times'."""

INTERPOLANT_REL = TOLERANCES["interpolant"].rel
"""Relative tolerance of the torques rebuilt from the nodes and the ``interpolant`` record
(module docstring)."""

UNITS = {"end_state": "rad, rad/s", "joint_bounds": "rad", "clearance": "m",
         "torque_box": "of Q_max", "contact_A": "N", "contact_B": "N"}
"""Unit of each constraint family's violation (``evaluator.VIOLATION_FAMILIES``)."""

RESIM_FLOOR: dict[str, float] = {
    "dyn_consistency": 1e-8,
    "resim_heel_velocity": 1e-7,
    "resim_final_state_error": 1e-6,
}
"""Part of a re-simulated number's tolerance that does not depend on the motion: the two
integrations' own error (DOP853 at ``evaluator.RESIM_TOL``), in m, m/s and rad, rad/s."""

RESIM_SAFETY = 3.0
"""A re-simulated number may differ from the logged one by ``RESIM_FLOOR`` plus this many
times the change that re-simulating under every other sample makes (module docstring)."""

COARSE_FRACTION = 0.1
"""A dyn_consistency re-check whose tolerance exceeds this fraction of its feasibility bound
(``DYNAMICS_TOL``, 1 mm) is coarse: the logged samples do not resolve this motion's torques
well enough to re-check the number against its bound (failed runs with torques that jump,
e.g. table4 hard Hermite-Simpson, 2.4 cm). It still counts as agreeing, and says so."""


@dataclass(frozen=True)
class Check:
    """One row of a recheck table."""

    quantity: str
    """What is compared, with its unit (the ``Evaluation`` field name first)."""
    logged: float | str
    """The value the log reports (nan when it reports none)."""
    recomputed: float | str
    """The value re-derived from the log's samples."""
    tolerance: float | None
    """Largest |difference| that agrees (None: the two must be equal, for a verdict)."""
    note: str = ""
    """Where the compared value was decided (a sample time, the nodes), or empty."""
    coarse: bool = False
    """True when the tolerance is too wide to re-check the number against its own
    feasibility bound (``COARSE_FRACTION``): agreement then says little."""

    @property
    def difference(self) -> float | None:
        """recomputed - logged (None for a verdict; nan when either is not finite)."""
        if self.tolerance is None:
            return None
        a, b = float(self.logged), float(self.recomputed)
        return b - a if math.isfinite(a) and math.isfinite(b) else math.nan

    @property
    def agrees(self) -> bool:
        """Within tolerance (equal for a verdict; both non-finite counts as equal)."""
        if self.tolerance is None:
            return self.logged == self.recomputed
        a, b = float(self.logged), float(self.recomputed)
        if not (math.isfinite(a) and math.isfinite(b)):
            return math.isfinite(a) == math.isfinite(b)
        return abs(b - a) <= self.tolerance


@dataclass(frozen=True)
class Recheck:
    """The recheck of one log."""

    path: Path
    """The log."""
    head: str
    """Scenario, method, status, where the problem came from, the samples."""
    checks: tuple[Check, ...]
    """One per quantity, in the table's order."""
    torques: str = ""
    """How the torques between the nodes were checked: rebuilt from the ``interpolant``
    record, or why they were not (the method's closure, no record, no nodes)."""
    torques_rebuilt: bool = False
    """True when the fine grid's torques were rebuilt from the nodes and compared."""

    @property
    def disagreements(self) -> tuple[str, ...]:
        """The quantities that do not agree."""
        return tuple(c.quantity for c in self.checks if not c.agrees)


def scenario_from_record(record: dict[str, Any], where: str) -> Scenario:
    """The ``Scenario`` of a log's ``scenario`` record (``Scenario.from_dict``).

    Raises:
        RecheckError: a field is missing, unknown or invalid (named with ``where``).
    """
    try:
        return Scenario.from_dict(record, f"{where}: record 'scenario'")
    except GaitbenchError as exc:
        raise RecheckError(str(exc)) from None


def _attached(log: RunLog) -> tuple[str, Scenario] | None:
    """(name, scenario) of the attached scenario: the TOML file it was read from, or the
    JSON of its record when it was built in Python; None without a readable one."""
    for name, data in log.attachments.items():
        where = f"{log.path}: attachment {name}"
        try:
            if name.endswith(".toml"):
                return name, parse_scenario(tomllib.loads(data.decode("utf-8")), where)
            if name.endswith(".json"):
                return name, scenario_from_record(json.loads(data), where)
        except (ValueError, GaitbenchError):  # UnicodeDecodeError, TOMLDecodeError, JSON's
            return None
    return None


def problem_of(log: RunLog) -> tuple[Problem, str]:
    """The log's problem and a phrase saying where it was rebuilt from.

    Raises:
        RecheckError: neither the ``scenario`` record nor an attached scenario file
            rebuilds a problem.
    """
    attached = _attached(log)
    record = log.metadata.get("scenario")
    why = ""
    if record:
        try:
            sc = scenario_from_record(record, str(log.path))
        except RecheckError as exc:
            sc, why = None, str(exc)
        if sc is not None:
            origin = "the 'scenario' record"
            if attached is not None:
                same = attached[1].digest() == sc.digest()
                origin += (f" (the attached {attached[0]} is the same scenario)" if same else
                           f" (the attached {attached[0]} differs: a scenario changed "
                           "after it was read)")
            return _problem(log, sc), origin
    if attached is None:
        raise RecheckError(why or f"{log.path}: cannot rebuild the problem: the log has no "
                           "'scenario' record and no attached scenario file")
    return _problem(log, attached[1]), f"the attached {attached[0]} (no usable record)"


def _problem(log: RunLog, sc: Scenario) -> Problem:
    try:
        return Problem(sc)
    except GaitbenchError as exc:
        raise RecheckError(f"{log.path}: the logged scenario gives no problem: {exc}") from None


@dataclass(frozen=True)
class _Samples:
    """The logged fine grid of one log, active joints only where the state is built."""

    t: np.ndarray
    """(K,) sample times (s)."""
    qa: np.ndarray
    """(K, n) angles of the active joints (rad)."""
    dqa: np.ndarray
    """(K, n) their rates (rad/s)."""
    p: np.ndarray
    """(K, 6) the logged momenta M(q) dq of all six joints."""
    Q: np.ndarray
    """(K, n) torques of the active joints (N m)."""
    contact: dict[str, np.ndarray]
    """N_A, N_B, F_X (K,) as logged (N)."""


def _require_motion(log: RunLog) -> None:
    """Refuse a log with nothing to recheck: no motion, or no evaluator's verdict on it.

    Raises:
        RecheckError: saying which.
    """
    run = log.run
    state = log.topics.get("/biped/state")
    if state is None or state.empty:
        why = str(run.get("message") or "").strip().splitlines()
        raise RecheckError(f"{log.path}: nothing to recheck: the log records no motion (run "
                           f"status {run.get('status')!r}" + (f": {why[0]}" if why else "")
                           + ")")
    if not log.metadata.get("evaluation") or run.get("motion_source") != "evaluator":
        raise RecheckError(
            f"{log.path}: nothing to recheck: the log has no evaluation (its motion is "
            f"from {run.get('motion_source')!r}, not the evaluator's fine grid)")


def _samples(log: RunLog, problem: Problem) -> _Samples:
    """The fine-grid samples of a log with motion (``_require_motion``) as arrays.

    Raises:
        RecheckError: the motion topics do not line up or lack a column.
    """
    state = log.topics["/biped/state"]
    torque = log.topics.get("/biped/torque")
    contact = log.topics.get("/biped/contact")
    t = state["t"].to_numpy(dtype=float)
    for topic, df in (("/biped/torque", torque), ("/biped/contact", contact)):
        if df is None or len(df) != len(t) or not np.array_equal(df["t"].to_numpy(float), t):
            raise RecheckError(f"{log.path}: topic {topic} does not have one message per "
                               "/biped/state sample at the same times")
    if len(t) < 2 or np.any(np.diff(t) <= 0):
        raise RecheckError(f"{log.path}: /biped/state times are not strictly increasing")
    act = [j + 1 for j in problem.model.active]

    def cols(df, prefix, joints):
        try:
            return df[[f"{prefix}{j}" for j in joints]].to_numpy(dtype=float)
        except KeyError as exc:
            raise RecheckError(f"{log.path}: a motion topic lacks column {exc}") from None

    forces = cols(contact, "", ("N_A", "N_B", "F_X"))
    return _Samples(
        t=t, qa=cols(state, "q_", act), dqa=cols(state, "dq_", act),
        p=cols(state, "p_", range(1, 7)), Q=cols(torque, "tau_", act),
        contact={k: forces[:, i] for i, k in enumerate(("N_A", "N_B", "F_X"))},
    )


@dataclass(frozen=True)
class _Nodes:
    """The method's own nodes as the log records them (/solver/nodes)."""

    t: np.ndarray
    """(K,) node times (s)."""
    x: np.ndarray
    """(K, 2n) the states (qa, p) of the active joints."""
    Q: np.ndarray
    """(K, n) their torques (N m)."""


def _nodes(log: RunLog, problem: Problem) -> _Nodes | None:
    """The logged nodes, None for a log without them (written before they were logged).

    Raises:
        RecheckError: the topic is there but its nodes cannot be the solution of this
            problem (a column missing, a value not finite, times not increasing from 0 to
            the swing's duration).
    """
    df = log.topics.get("/solver/nodes")
    if df is None or df.empty:
        return None
    act = [j + 1 for j in problem.model.active]
    where = f"{log.path}: topic /solver/nodes"
    try:
        t = df["t"].to_numpy(dtype=float)
        q = df[[f"q_{j}" for j in act]].to_numpy(dtype=float)
        p = df[[f"p_{j}" for j in act]].to_numpy(dtype=float)
        Q = df[[f"Q_{j}" for j in act]].to_numpy(dtype=float)
    except KeyError as exc:
        raise RecheckError(f"{where} lacks column {exc}") from None
    except (TypeError, ValueError):
        raise RecheckError(f"{where} has a value that is not a number") from None
    if not (np.isfinite(q).all() and np.isfinite(p).all() and np.isfinite(Q).all()):
        raise RecheckError(f"{where} has a value of an active joint that is not finite")
    T = problem.duration
    if (len(t) < 2 or np.any(np.diff(t) <= 0) or t[0] != 0.0
            or not np.isclose(t[-1], T, rtol=1e-9, atol=1e-12)):
        raise RecheckError(f"{where}: the node times are not increasing from 0 to the "
                           f"swing's duration {T:g} s")
    return _Nodes(t, np.hstack([q, p]), Q)


def linear_torque(t: np.ndarray, Q: np.ndarray):
    """t -> (n,) torques, straight lines between the samples ``Q`` (K, n) at times ``t``."""
    slope = np.diff(Q, axis=0) / np.diff(t)[:, None]
    last = len(t) - 2

    def torque(s: float) -> np.ndarray:
        k = min(max(int(np.searchsorted(t, s, side="right")) - 1, 0), last)
        return Q[k] + (s - t[k]) * slope[k]

    return torque


def _resimulated(problem: Problem, s: _Samples):
    """The end errors (``evaluator.final_errors``) of the re-simulation under the torque
    samples and under every other sample (the first and last always kept).

    Returns:
        (errors under all samples, errors under every other sample, ok, message).
    """
    out = []
    K = len(s.t)
    for keep in (np.arange(K), np.unique(np.r_[np.arange(0, K, 2), K - 1])):
        t, Q = s.t[keep], s.Q[keep]
        x = np.hstack([s.qa[keep], s.p[keep][:, list(problem.model.active)]])
        sol = Solution(t, x, Q, linear_torque(t, Q), "linear")
        _, x_end, ok, msg = ev.resimulate(problem, sol, t[-1:])
        out.append(ev.final_errors(problem, x_end, ok))
        if not ok:
            return out[0], out[0], False, msg
    return out[0], out[1], True, ""


def _resimulated_rebuilt(problem: Problem, nodes: _Nodes, rule: TorqueRule, torque):
    """The end errors of the re-simulation under ``torque``, the torques ``rule`` rebuilds
    from the nodes: the evaluator's own integration (``evaluator.resimulate``, interval by
    interval over the nodes) of the function it integrated.

    Returns:
        (errors, ok, message).
    """
    sol = Solution(nodes.t, nodes.x, nodes.Q, torque, rule.kind, rule)
    _, x_end, ok, msg = ev.resimulate(problem, sol, nodes.t[-1:])
    return ev.final_errors(problem, x_end, ok), ok, msg


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _series(name: str, unit: str, logged: np.ndarray, recomputed: np.ndarray, t: np.ndarray,
            tol: Tolerance) -> Check:
    """The sample of a recomputed series furthest from the logged one: the row shows both
    values there; the tolerance scales with the series' largest logged magnitude (the
    round-off of a force near zero is that of the forces summed into it)."""
    diff = np.abs(recomputed - logged)
    diff = np.where(np.isnan(diff), np.inf, diff)
    k = np.unravel_index(int(np.argmax(diff)), diff.shape)
    if diff[k] == 0:
        where = f"all {logged.size} samples equal"
    else:
        where = f"worst of {logged.size} samples: t = {t[k[0]]:.6g} s" + (
            f", column {k[1] + 1}" if logged.ndim == 2 else "")
    finite = logged[np.isfinite(logged)]
    scale = float(np.max(np.abs(finite))) if finite.size else math.nan
    return Check(f"{name} ({unit})", float(logged[k]), float(recomputed[k]), tol.of(scale),
                 where)


def _node_checks(problem: Problem, nodes: _Nodes, s: _Samples, logged_mesh: dict[str, Any]
                 ) -> tuple[list[Check], dict[str, float]]:
    """(rows, violations at the nodes per family): the rows that need the method's nodes.
    The fine grid's angles and rates are the nodes' interpolant (``evaluator.fine_states``;
    the torques between nodes are the method's own interpolant, which the log does not
    carry), and each constraint family's violation at the nodes is the logged
    ``violations_mesh``."""
    n = problem.n
    active = list(problem.model.active)
    X = ev.fine_states(problem, nodes.t, nodes.x, nodes.Q, s.t)
    at = ev.sample(problem, X, s.Q)
    out = [
        _series("q from the nodes", "rad, active joints", s.qa, at["q"][:, active], s.t,
                TOLERANCES["angle"]),
        _series("dq from the nodes", "rad/s, active joints", s.dqa, at["dqa"], s.t,
                TOLERANCES["rate"]),
    ]
    mesh_at = ev.sample(problem, nodes.x, nodes.Q)
    end_err = ev.end_state_error(problem, nodes.x[:, :n], mesh_at["dqa"])
    mesh = ev.violation_families(problem, mesh_at, nodes.Q, end_err)
    for fam in ev.VIOLATION_FAMILIES:
        lv = _num(logged_mesh.get(fam))
        kind = "force" if fam.startswith("contact") else "violation"
        out.append(Check(f"violations_mesh {fam} ({UNITS[fam]})", lv, mesh[fam],
                         TOLERANCES[kind].of(lv), f"at the {len(nodes.t)} nodes"))
    return out, mesh


def _torque_rule(log: RunLog) -> tuple[TorqueRule | None, str]:
    """(the solution's torque rule, '') from the ``interpolant`` record, or (None, why it
    cannot be rebuilt).

    Raises:
        RecheckError: the record is there but describes no rule (``InterpolantError``).
    """
    record = log.metadata.get("interpolant")
    if not record:
        return None, ("not rebuilt: the log has no 'interpolant' record (logs written "
                      "before it was added, 2026-12-25); the logged torque samples are taken "
                      "as they are")
    try:
        rule = rule_from_record(record, f"{log.path}: record 'interpolant'")
    except GaitbenchError as exc:
        raise RecheckError(str(exc)) from None
    if rule is None:
        name = record.get("interpolation") or log.run.get("interpolation")
        return None, (f"the method's closure, not rebuilt ({name!r}: the log holds its "
                      "nodes, not the function); the logged torque samples are taken as "
                      "they are")
    return rule, ""


def _torque_checks(log: RunLog, rule: TorqueRule, problem: Problem, nodes: _Nodes,
                   s: _Samples) -> tuple[list[Check], Any]:
    """The rows of the torques rebuilt by ``rule`` from the nodes: its node times against
    the logged ones (a piecewise Lagrange rule's own mesh; a costate law's nodes) and the
    torque at every fine-grid sample. Returns (rows, the rebuilt torque function).

    Raises:
        RecheckError: the rule does not fit the nodes (it reads a node they lack).
    """
    try:
        torque = rule.bind(nodes.t, nodes.Q)
    except GaitbenchError as exc:
        raise RecheckError(f"{log.path}: record 'interpolant' does not fit /solver/nodes: "
                           f"{exc}") from None
    out = []
    if isinstance(rule, PiecewiseLagrange):
        at = nodes.t[np.array(rule.index)]
        want = rule.node_times()
        k, j = np.unravel_index(int(np.argmax(np.abs(at - want))), at.shape)
        out.append(Check("interpolant node times (s)", float(at[k, j]), float(want[k, j]),
                         TOLERANCES["time"].of(problem.duration),
                         f"worst of {at.size} interval nodes: interval {k}, local node "
                         f"{rule.local_nodes[j]:g}"))
    elif isinstance(rule, CostateLaw):
        diff = np.abs(np.asarray(rule.t) - nodes.t)
        k = int(np.argmax(diff))
        out.append(Check("interpolant node times (s)", float(nodes.t[k]), float(rule.t[k]),
                         TOLERANCES["time"].of(problem.duration),
                         f"worst of {len(rule.t)} costate nodes: node {k}"))
        out.append(_costate_check(log, rule))
    rebuilt = np.array([np.asarray(torque(t), dtype=float).ravel() for t in s.t])
    out.append(_series("tau from the nodes", f"N m, active joints, {rule.kind}", s.Q,
                       rebuilt, s.t, TOLERANCES["interpolant"]))
    return out, torque


def _costate_check(log: RunLog, rule: CostateLaw) -> Check:
    """The law's costates against the /biped/costate topic (both copies of the method's
    ``Costate.w``: equal, bit for bit, where the log was written)."""
    name = "costates of the law = /biped/costate"
    df = log.topics.get("/biped/costate")
    law_w = np.asarray(rule.w, dtype=float)
    cols = [f"w_{j + 1}" for j in range(law_w.shape[1])]
    if df is None or len(df) != law_w.shape[0] or not set(cols) <= set(df.columns):
        have = 0 if df is None else len(df)
        return Check(f"{name} (messages)", float(have), float(law_w.shape[0]), 0.0,
                     "the topic does not hold the law's nodes")
    return _series(name, "scaled", df[cols].to_numpy(dtype=float), law_w,
                   df["t"].to_numpy(dtype=float), TOLERANCES["interpolant"])


def _verdict(violations: dict[str, Any], dyn: Any) -> str:
    failed = ev.infeasibilities(violations, _num(dyn))
    return "feasible" if not failed else "infeasible: " + ", ".join(n for n, _, _ in failed)


def recheck(log: RunLog) -> Recheck:
    """Re-derive the evaluator's numbers from ``log``'s samples (module docstring).

    Raises:
        RecheckError: the log cannot be rechecked: no motion or evaluation, no scenario
            to rebuild the problem from, motion topics that do not line up, or an
            ``interpolant`` record that describes no rule or does not fit the nodes.
    """
    _require_motion(log)
    problem, origin = problem_of(log)
    s = _samples(log, problem)
    logged = log.metadata["evaluation"]
    run = log.run
    # the logged q, dq, tau are the evaluator's own fine-grid inputs, bit for bit
    fine = ev.sample_rates(problem, s.qa, s.dqa, s.Q)
    end_err = ev.end_state_error(problem, s.qa, s.dqa)
    fams = ev.violation_families(problem, fine, s.Q, end_err)
    logged_mesh = logged.get("violations_mesh") or {}
    nodes = _nodes(log, problem)
    fom = ev.merits(problem, fine, s.Q, s.t)

    checks: list[Check] = []
    rebuilt, rule, torque = False, None, None
    if nodes is not None:
        node_checks, mesh = _node_checks(problem, nodes, s, logged_mesh)
        checks.extend(node_checks)
        mesh_origin = "recomputed from /solver/nodes"
        rule, torques = _torque_rule(log)
        if rule is not None:
            torque_checks, torque = _torque_checks(log, rule, problem, nodes, s)
            checks.extend(torque_checks)
            rebuilt = True
            torques = (f"rebuilt from /solver/nodes by the 'interpolant' record "
                       f"({_rule_words(rule)}) at all {len(s.t)} samples")
    else:
        mesh, mesh_origin = logged_mesh, "logged"
        torques = ("not rebuilt: the log has no /solver/nodes; the logged torque samples "
                   "are taken as they are")

    def scalar(key: str, unit: str, value: float, kind: str, note: str = ""):
        lv = _num(logged.get(key))
        checks.append(Check(f"{key} ({unit})", lv, float(value), TOLERANCES[kind].of(lv), note))

    scalar("energy_J", "J", fom["energy_J"], "energy_J")
    scalar("cost", "J of eq. 31", fom["cost"], "cost")
    scalar("cost_penalized", "J_r of eq. 32", fom["cost_penalized"], "cost")
    for key in ("N_A", "N_B", "F_X"):
        checks.append(_series(key, "N", s.contact[key], fine[key], s.t, TOLERANCES["force"]))
    scalar("min_N_A", "N", fom["min_N_A"], "force")
    scalar("min_N_B", "N", fom["min_N_B"], "force")
    checks.append(_series("p = M(q) dq", "kg m^2/s", s.p, fine["p"], s.t,
                          TOLERANCES["momentum"]))
    peaks = np.array([_num(v) for v in logged.get("peak_torque") or []], dtype=float)
    if peaks.shape == (problem.n,):
        k = int(np.argmax(np.abs(np.asarray(fom["peak_torque"]) - peaks)))
        checks.append(Check("peak_torque (N m)", float(peaks[k]), fom["peak_torque"][k],
                            TOLERANCES["torque"].of(float(peaks[k])),
                            f"worst of {problem.n} active joints: joint "
                            f"{problem.model.active[k] + 1}"))
    else:
        checks.append(Check("peak_torque (N m)", math.nan, max(fom["peak_torque"]), 0.0,
                            f"the log gives {len(peaks)} values for {problem.n} joints"))
    families = {}
    logged_fams = logged.get("violations") or {}
    for fam in ev.VIOLATION_FAMILIES:
        node = _num(mesh.get(fam))
        value = max(fams[fam], node) if math.isfinite(node) else fams[fam]
        families[fam] = value
        note = "" if value == fams[fam] else \
            f"the nodes' ({mesh_origin}), fine grid {fams[fam]:.3g}"
        lv = _num(logged_fams.get(fam))
        kind = "force" if fam.startswith("contact") else "violation"
        checks.append(Check(f"violation {fam} ({UNITS[fam]})", lv, value,
                            TOLERANCES[kind].of(lv), note))
    worst = ev.worst_family(logged_fams) or ev.worst_family(families)
    scalar("max_violation", "family's unit", max(families.values()),
           "force" if worst.startswith("contact") else "violation",
           f"the logged largest: {worst}" if worst else "")
    scalar("mean_speed_kmh", "km/h", fom["mean_speed_kmh"], "speed")
    scalar("single_support_pct", "%, P", fom["single_support_pct"], "speed")

    if rebuilt:
        full, ok, msg = _resimulated_rebuilt(problem, nodes, rule, torque)
        for key, unit, value in zip(RESIM_FLOOR, ("m", "m/s", "rad, rad/s"), full,
                                    strict=True):
            note = ("under the torques rebuilt from the nodes, the evaluator's own "
                    "integration" if ok else f"re-simulation failed: {msg}")
            checks.append(Check(f"{key} ({unit})", _num(logged.get(key)), value,
                                RESIM_FLOOR[key], note))
    else:
        full, half, ok, msg = _resimulated(problem, s)
        for key, unit, value, coarse in zip(RESIM_FLOOR, ("m", "m/s", "rad, rad/s"), full,
                                            half, strict=True):
            lv = _num(logged.get(key))
            spread = abs(coarse - value)
            tol = RESIM_FLOOR[key] + (RESIM_SAFETY * spread if math.isfinite(spread) else 0.0)
            note = (f"{RESIM_FLOOR[key]:.0e} + {RESIM_SAFETY:g} x {spread:.2g}, the change "
                    "under every 2nd sample" if ok else f"re-simulation failed: {msg}")
            coarse = key == "dyn_consistency" and tol > COARSE_FRACTION * ev.DYNAMICS_TOL
            checks.append(Check(f"{key} ({unit})", lv, value, tol, note, coarse))
    dyn = full[0]
    checks.append(Check("feasible (evaluator verdict)",
                        _verdict(logged_fams, logged.get("dyn_consistency")),
                        _verdict(families, dyn), None))
    for key in ("energy_J", "cost", "max_violation", "dyn_consistency"):
        a, b = _num(run.get(key)), _num(logged.get(key))
        if not (a == b or (math.isnan(a) and math.isnan(b))):
            row = next(c for c in checks if c.quantity.startswith(key + " "))
            checks.append(Check(f"run.{row.quantity}", a, row.recomputed, row.tolerance,
                                "the run record's copy differs from the evaluation record's"))
    details = ", ".join(f"{k}={run[k]}" for k in ("formulation", "scheme", "N")
                        if run.get(k) is not None)
    head = (f"{run.get('scenario')} / {run.get('method')}" + (f" ({details})" if details else "")
            + f", {run.get('status')}; problem "
            f"from {origin}; {len(s.t)} samples, t = {s.t[0]:.6g} .. {s.t[-1]:.6g} s; "
            + (f"{len(nodes.t)} method nodes" if nodes is not None else
               "no /solver/nodes (logged before they were): the nodes' violations are "
               "the logged ones"))
    return Recheck(log.path, head, tuple(checks), torques, rebuilt)


def _rule_words(rule: TorqueRule) -> str:
    if isinstance(rule, PiecewiseLagrange):
        return (f"{rule.kind}, {rule.intervals} intervals, degree "
                f"{len(rule.local_nodes) - 1}")
    if isinstance(rule, CostateLaw):
        return f"{rule.kind}, eq. 39 along a spline of {len(rule.t)} costates, eps {rule.eps:g}"
    return rule.kind


def _fmt(v: float | str | None, digits: int = 12) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}g}" if math.isfinite(v) else ("-" if math.isnan(v) else str(v))


def table(rc: Recheck) -> str:
    """The recheck as text: a head line, the table, the verdict line."""
    header = ("quantity", "logged", "recomputed", "difference", "tolerance", "agrees")
    rows = [header]
    for c in rc.checks:
        rows.append((c.quantity, _fmt(c.logged), _fmt(c.recomputed), _fmt(c.difference, 3),
                     "equal" if c.tolerance is None else _fmt(c.tolerance, 3),
                     ("yes" if c.agrees else "NO") + (", coarse" if c.coarse else "")
                     + (f"  ({c.note})" if c.note else "")))
    widths = [max(len(r[i]) for r in rows) for i in range(len(header) - 1)]
    lines = [str(rc.path), f"  {rc.head}"]
    for r in rows:
        lines.append("  " + " | ".join(f"{x:<{w}}" for x, w in zip(r, widths, strict=False))
                     + " | " + r[-1])
    if rc.torques:
        lines.append(f"  torques between nodes: {rc.torques}")
    bad = rc.disagreements
    lines.append("  recheck: every quantity agrees" if not bad else
                 f"  recheck: {len(bad)} disagree: " + ", ".join(q.split(" (")[0] for q in bad))
    for c in rc.checks:
        if c.coarse:
            lines.append(f"  recheck: {c.quantity.split(' (')[0]} is re-checked only to "
                         f"{c.tolerance:.2g}, over {COARSE_FRACTION:g} of its {ev.DYNAMICS_TOL:g}"
                         " m bound: the logged samples do not resolve this motion's torques")
    return "\n".join(lines)


def load(path: str | Path) -> RunLog:
    """``read``, which makes every check of ``check`` (CRCs, indexes, statistics) before
    it decodes a message.

    Raises:
        LogError: the file is damaged or not a gaitbench log (its message names it).
    """
    return read(path)
