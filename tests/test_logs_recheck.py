"""``gaitbench inspect --recheck``: the evaluator's numbers re-derived from a log alone."""

from __future__ import annotations

import dataclasses
import io
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from logcopy import copy_log
from test_logs import guess_result

from gaitbench.comparisons.cli import main as gaitbench
from gaitbench.logs import read, write_log
from gaitbench.logs.inspect import add_arguments, run_inspect
from gaitbench.logs.recheck import (
    RESIM_FLOOR,
    RecheckError,
    problem_of,
    recheck,
    scenario_from_record,
    table,
)
from gaitbench.problems import PAPER_SCENARIOS, Problem, SolveResult, paper_scenario
from gaitbench.problems.evaluator import evaluate

RESIMULATED = tuple(RESIM_FLOOR)
"""The rows that come from the re-simulation (the others from the samples alone)."""


def names(rc) -> set[str]:
    """The disagreeing quantities of a recheck, without their units."""
    return {q.split(" (")[0] for q in rc.disagreements}


def rows(rc) -> dict:
    return {c.quantity.split(" (")[0]: c for c in rc.checks}


def inspect(*paths, **kw):
    out, err = io.StringIO(), io.StringIO()
    code = run_inspect([str(p) for p in paths], recheck=True, out=out, err=err, **kw)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    """table1 solved by Hermite-Simpson collocation, N = 20 (the smoke suite's run), its
    log, and that log's recheck."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation import CollocationOptions

    problem = Problem(paper_scenario("table1"))
    r = solve(problem, "collocation", CollocationOptions(scheme="hermite-simpson", N=20))
    assert r.success and r.evaluation is not None
    path = write_log(tmp_path_factory.mktemp("recheck") / "solved.mcap", problem, r)
    return problem, r, path, recheck(read(path))


def test_a_solved_log_rechecks_with_every_quantity_agreeing(solved):
    problem, r, path, rc = solved
    assert rc.disagreements == ()
    by = rows(rc)
    for key in ("energy_J", "cost", "cost_penalized", "N_A", "N_B", "F_X", "min_N_A",
                "min_N_B", "peak_torque", "max_violation", "mean_speed_kmh",
                "single_support_pct", "feasible", *RESIMULATED,
                *(f"violation {f}" for f in r.evaluation.violations)):
        assert key in by, key
    # what the log's samples give by the evaluator's own functions is the logged number,
    # bit for bit (the log's JSON floats round-trip exactly)
    # (the interpolant's node times are (k + c) h against the method's tau T-bar: the same
    # times by other arithmetic, so equal to round-off only)
    # and the re-simulation, under the torques rebuilt from the nodes, is the evaluator's
    # own integration of the same function
    for key, c in by.items():
        if key != "interpolant node times" and c.tolerance is not None:
            assert c.difference == 0.0, key
    assert abs(by["interpolant node times"].difference) < 1e-15
    assert by["energy_J"].recomputed == r.evaluation.energy_J
    assert by["feasible"].logged == by["feasible"].recomputed == "feasible"
    dyn = by["dyn_consistency"]
    assert dyn.logged == r.evaluation.dyn_consistency and dyn.tolerance == 1e-8
    assert "rebuilt from the nodes" in dyn.note
    code, out, err = inspect(path)
    assert (code, err) == (0, "")
    header = out.splitlines()[2]
    assert [x.strip() for x in header.split("|")] == [
        "quantity", "logged", "recomputed", "difference", "tolerance", "agrees"]
    assert len(out.splitlines()) == 3 + len(rc.checks) + 2
    assert out.splitlines()[-2].startswith("  torques between nodes: rebuilt from")
    assert out.rstrip().endswith("recheck: every quantity agrees")
    assert "from the 'scenario' record (the attached table1.toml is the same scenario)" in out


def test_the_fine_grid_and_the_nodes_violations_come_back_from_the_logged_nodes(solved):
    """The fine grid's angles and rates are the logged nodes' Hermite interpolant, and each
    family's violation at the nodes is the logged violations_mesh, bit for bit."""
    problem, r, _, rc = solved
    by = rows(rc)
    for key in ("q from the nodes", "dq from the nodes",
                *(f"violations_mesh {f}" for f in r.evaluation.violations_mesh)):
        assert by[key].difference == 0.0 and by[key].agrees, key
    assert f"{len(r.solution.t)} method nodes" in rc.head


def test_nodes_that_are_not_the_judged_solution_disagree(solved, tmp_path):
    """A log whose nodes were moved after the evaluation (one interior node's hip angle
    by 1e-4 rad): the fine grid no longer follows from them."""
    problem, r, _, _ = solved
    x = r.solution.x.copy()
    k = len(x) // 2
    x[k, 0] += 1e-4
    moved = replace(r, solution=replace(r.solution, x=x))
    rc = recheck(read(write_log(tmp_path / "moved.mcap", problem, moved)))
    assert "q from the nodes" in names(rc)
    worst = rows(rc)["q from the nodes"]
    assert abs(worst.difference) == pytest.approx(1e-4, rel=1e-6)
    assert f"t = {r.solution.t[k]:.6g} s, column 1" in worst.note
    # the samples themselves are untouched, so the evaluator's numbers still agree
    assert "energy_J" not in names(rc) and "feasible" not in names(rc)


def test_a_log_without_nodes_takes_the_nodes_violations_from_the_log(solved, tmp_path,
                                                                     monkeypatch):
    """Logs written before /solver/nodes existed: recheck as before, and say so."""
    from gaitbench.logs import writer

    problem, r, _, _ = solved
    monkeypatch.setattr(writer, "_node_messages", lambda problem, sol: iter(()))
    rc = recheck(read(write_log(tmp_path / "old.mcap", problem, r)))
    assert rc.disagreements == ()
    assert "no /solver/nodes" in rc.head
    assert "q from the nodes" not in rows(rc) and "violation end_state" in rows(rc)


def test_nodes_with_a_missing_active_value_cannot_be_rechecked(solved, tmp_path):
    problem, r, _, _ = solved
    Q = r.solution.Q.copy()
    Q[3, 1] = math.nan
    bad = write_log(tmp_path / "nan.mcap", problem, replace(r, solution=replace(
        r.solution, Q=Q)))
    code, out, err = inspect(bad)
    assert (code, out) == (2, "")
    assert err == (f"gaitbench: error: {bad}: topic /solver/nodes has a value of an active "
                   "joint that is not finite\n")


def test_an_altered_evaluation_record_is_named(solved, tmp_path):
    """energy_J 1 % up in the evaluation record (and so in the run record's copy), and the
    run record's copy of the cost, which the results table also shows, doubled."""
    problem, r, _, _ = solved
    ev = r.evaluation
    path = write_log(tmp_path / "energy.mcap", problem,
                     replace(r, evaluation=replace(ev, energy_J=1.01 * ev.energy_J)),
                     extra_metadata={"cost": 2 * ev.cost})
    code, out, err = inspect(path)
    assert (code, err) == (1, "")
    assert out.rstrip().endswith("recheck: 2 disagree: energy_J, run.cost")
    lines = {line.split("|")[0].strip(): line for line in out.splitlines() if "|" in line}
    assert lines["energy_J (J)"].rstrip().endswith("| NO")
    assert f"| {1.01 * ev.energy_J:.12g} " in lines["energy_J (J)"]
    assert "the run record's copy differs" in lines["run.cost (J of eq. 31)"]
    assert lines["cost (J of eq. 31)"].rstrip().endswith("| yes")


def test_a_motion_with_scaled_torques_disagrees_in_energy_and_contact(solved, tmp_path):
    problem, r, _, _ = solved
    ev = r.evaluation
    fine = dict(ev.fine, tau=1.01 * ev.fine["tau"])  # the logged contact stays as it was
    path = write_log(tmp_path / "torque.mcap", problem,
                     replace(r, evaluation=replace(ev, fine=fine)))
    rc = recheck(read(path))
    # the nodes' torques are not scaled, so the samples are no longer their interpolant
    # (and the re-simulation, under the rebuilt torques, is not what disagrees)
    assert {"energy_J", "cost", "N_A", "N_B", "F_X", "peak_torque",
            "tau from the nodes"} <= names(rc)
    assert "dyn_consistency" not in names(rc)
    by = rows(rc)
    # E and the peak torque are linear in the torques; J is quadratic
    assert by["energy_J"].recomputed == pytest.approx(1.01 * ev.energy_J, rel=1e-12)
    assert by["cost"].recomputed == pytest.approx(1.01**2 * ev.cost, rel=1e-12)
    assert by["peak_torque"].recomputed == pytest.approx(1.01 * by["peak_torque"].logged,
                                                         rel=1e-12)
    assert abs(by["N_A"].difference) > 1e3 * by["N_A"].tolerance
    assert table(rc).splitlines()[-1].startswith("  recheck: ")
    assert "energy_J" in table(rc).splitlines()[-1]


def test_an_infeasible_motion_rechecks_with_the_same_failed_checks(tmp_path):
    """The cold-start guess of the obstacle, judged by the evaluator (test_logs'
    ``evaluated`` log): nodes on the fine grid, several families violated."""
    problem = Problem(paper_scenario("obstacle"))
    r = guess_result(problem)
    r = replace(r, evaluation=evaluate(problem, r.solution))
    rc = recheck(read(write_log(tmp_path / "guess.mcap", problem, r)))
    assert rc.disagreements == ()
    verdict = rows(rc)["feasible"]
    assert verdict.logged == verdict.recomputed and verdict.logged.startswith("infeasible: ")
    assert "contact_A" in verdict.logged


def test_a_corrupt_file_exits_2_naming_it(solved, tmp_path):
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    _, _, path, _ = solved
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with open(path, "rb") as stream:  # the largest chunk: the motion's messages
        chunk = max((r for r in StreamReader(stream, emit_chunks=True).records
                     if isinstance(r, Chunk)), key=lambda c: len(c.data))
    where = data.find(chunk.data) + len(chunk.data) // 2
    garbled = tmp_path / "garbled.mcap"
    garbled.write_bytes(data[:where] + b"JUNKJUNKJUNKJUNK" + data[where + 16:])
    for bad, what in ((cut, "truncated"), (garbled, "corrupt")):
        code, out, err = inspect(bad)
        assert code == 2 and out == ""
        assert err.startswith(f"gaitbench: error: {bad}: ") and what in err
        assert err.count("\n") == 1
    code, out, err = inspect(cut, garbled)  # each file is reported
    assert code == 2 and str(cut) in err and str(garbled) in err


def test_a_log_without_motion_has_nothing_to_recheck(table1, tmp_path):
    path = write_log(tmp_path / "failed.mcap", table1, SolveResult(
        "table1", "guess", False, "error", "ValueError: bad mesh"))
    code, out, err = inspect(path)
    assert (code, out) == (2, "")
    assert err == (f"gaitbench: error: {path}: nothing to recheck: the log records no motion "
                   "(run status 'error': ValueError: bad mesh)\n")
    # a motion from the method's nodes, without the evaluator's verdict, neither
    nodes = write_log(tmp_path / "nodes.mcap", table1, guess_result(table1))
    code, _, err = inspect(nodes)
    assert code == 2 and "nothing to recheck: the log has no evaluation" in err


def test_the_gaitbench_command_passes_recheck_on(table1, tmp_path, capsys):
    path = write_log(tmp_path / "failed.mcap", table1, SolveResult(
        "table1", "guess", False, "error", "no motion"))
    assert gaitbench(["inspect", str(path)]) == 0
    assert gaitbench(["inspect", "--recheck", str(path)]) == 2
    assert "nothing to recheck" in capsys.readouterr().err


def test_add_arguments_has_recheck():
    import argparse

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert parser.parse_args(["a.mcap", "--recheck"]).recheck is True
    assert parser.parse_args(["a.mcap"]).recheck is False


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_the_scenario_record_gives_back_the_scenario(name):
    sc = paper_scenario(name)
    record = json.loads(json.dumps(_plain(sc.to_dict())))  # as the log holds it
    back = scenario_from_record(record, "x")
    assert back.digest() == sc.digest()
    assert _plain(back.to_dict()) == record and back.source == sc.source
    assert all(type(getattr(back, f.name)) is type(getattr(sc, f.name))
               for f in dataclasses.fields(sc))


def test_a_scenario_given_by_q1_and_no_hip_speed_comes_back_too():
    sc = replace(paper_scenario("table1"), q1=(1.7, 1.3), hip_speed=math.nan)
    back = scenario_from_record(json.loads(json.dumps(_plain(sc.to_dict()))), "x")
    assert back.q1 == (1.7, 1.3) and math.isnan(back.hip_speed)
    assert back.digest() == sc.digest()
    with pytest.raises(RecheckError, match="x: record 'scenario': unknown field"):
        scenario_from_record({**sc.to_dict(), "colour": "red"}, "x")


def _plain(d):
    from gaitbench.logs.encoding import plain

    return plain(d)


def test_the_problem_comes_from_the_attachment_without_a_record_and_else_is_refused(
        solved, tmp_path):
    problem, _, path, _ = solved
    log = read(copy_log(path, tmp_path / "norecord.mcap", drop_records=("scenario",)))
    rebuilt, origin = problem_of(log)
    assert origin == "the attached table1.toml (no usable record)"
    assert rebuilt.scenario.digest() == problem.scenario.digest()
    bare = copy_log(path, tmp_path / "bare.mcap", drop_records=("scenario",), drop_attachments=True)
    code, _, err = inspect(bare)
    assert code == 2
    assert err == (f"gaitbench: error: {bare}: cannot rebuild the problem: the log has no "
                   "'scenario' record and no attached scenario file\n")


def test_a_scenario_changed_after_it_was_read_is_rebuilt_from_the_record(tmp_path):
    sc = replace(paper_scenario("table1"), name="table1_long", step_length=0.5)
    problem = Problem(sc)
    log = read(write_log(tmp_path / "long.mcap", problem, SolveResult(
        sc.name, "guess", False, "error", "")))
    rebuilt, origin = problem_of(log)
    assert rebuilt.scenario.step_length == 0.5 and rebuilt.scenario.digest() == sc.digest()
    assert "the attached table1.toml differs" in origin
    np.testing.assert_array_equal(rebuilt.x0, problem.x0)


def test_a_dyn_consistency_tolerance_wider_than_a_tenth_of_its_bound_is_called_coarse(
        solved):
    """A smooth converged motion is re-checked well inside the 1 mm bound; a row whose
    tolerance is not (table4's failed hard run: 2.4 cm) agrees but is marked coarse."""
    from gaitbench.logs.recheck import COARSE_FRACTION, Check, Recheck
    from gaitbench.problems.evaluator import DYNAMICS_TOL

    *_, rc = solved
    assert not any(c.coarse for c in rc.checks)
    assert rows(rc)["dyn_consistency"].tolerance < COARSE_FRACTION * DYNAMICS_TOL
    wide = Recheck(rc.path, rc.head, (
        Check("dyn_consistency (m)", 1.7e-3, 4.6e-3, 2.4e-2, "", coarse=True),))
    text = table(wide)
    assert "| yes, coarse" in text and wide.disagreements == ()
    assert text.rstrip().endswith("recheck: dyn_consistency is re-checked only to 0.024, over "
                                  "0.1 of its 0.001 m bound: the logged samples do not "
                                  "resolve this motion's torques")


# -- the torques between nodes, rebuilt from /solver/nodes and the 'interpolant' record


@pytest.fixture(scope="module")
def trapezoidal(tmp_path_factory):
    """table1 by trapezoidal collocation, N = 20, its log and that log's recheck."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation import CollocationOptions

    problem = Problem(paper_scenario("table1"))
    r = solve(problem, "collocation", CollocationOptions(scheme="trapezoidal", N=20))
    assert r.success and r.evaluation is not None
    path = write_log(tmp_path_factory.mktemp("recheck") / "trap.mcap", problem, r)
    return problem, r, path, recheck(read(path))


@pytest.mark.parametrize("which, degree", [("solved", 2), ("trapezoidal", 1)])
def test_the_fine_grid_torques_are_rebuilt_from_the_nodes_bit_for_bit(which, degree,
                                                                      request):
    """Hermite-Simpson's quadratics and trapezoidal's straight lines, rebuilt from the
    logged nodes by the logged rule alone, give every logged torque sample exactly."""
    problem, r, path, rc = request.getfixturevalue(which)
    record = read(path).metadata["interpolant"]
    assert record == r.solution.torque_rule.record()
    assert record["kind"] == "piecewise-lagrange" and record["intervals"] == 20
    assert len(record["local_nodes"]) == degree + 1
    by = rows(rc)
    tau = by["tau from the nodes"]
    assert tau.difference == 0.0 and tau.agrees
    assert tau.note == f"all {2001 * problem.n} samples equal"
    assert 0 < tau.tolerance < 1e-9
    times = by["interpolant node times"]
    assert times.agrees and abs(times.difference) < 1e-15
    assert rc.torques_rebuilt and rc.disagreements == ()
    assert f"piecewise-lagrange, 20 intervals, degree {degree}" in rc.torques
    code, out, _ = inspect(path)
    assert code == 0 and "  torques between nodes: rebuilt from /solver/nodes" in out


@pytest.mark.parametrize("which", ["solved", "trapezoidal"])
def test_a_torque_sample_changed_by_a_micro_newton_metre_is_named(which, request,
                                                                  tmp_path):
    """One fine-grid torque sample, between two nodes, changed by 1e-6 N m in a copy of
    the log: the rebuilt torque names that sample and joint."""
    problem, r, path, _ = request.getfixturevalue(which)
    k = 1001  # t = T/2 + T/2000: inside a mesh interval, not on a node, for N = 20
    t_k = problem.duration * k / 2000
    assert np.min(np.abs(r.solution.t - t_k)) > 1e-6
    joint = problem.model.active[1]

    def nudge(topic, data):
        msg = json.loads(data)
        if topic == "/biped/torque" and msg["t"] == r.evaluation.fine["t"][k]:
            msg["tau"][joint] += 1e-6
            return json.dumps(msg).encode()
        return data

    bad = copy_log(path, tmp_path / "nudged.mcap", data_crcs=True, transform=nudge)
    rc = recheck(read(bad))
    assert "tau from the nodes" in names(rc)
    tau = rows(rc)["tau from the nodes"]
    assert tau.difference == pytest.approx(-1e-6, rel=1e-6)
    assert tau.note == f"worst of {2001 * problem.n} samples: t = {t_k:.6g} s, column 2"
    code, out, _ = inspect(bad)
    assert code == 1 and "tau from the nodes" in out.splitlines()[-1]


def test_straight_line_torques_are_rebuilt_as_numpy_interp(solved, tmp_path):
    """A solution joined by straight lines (SCP's, ``linear_solution``'s) logs the
    'linear' rule, and its torques come back exactly as numpy.interp gives them."""
    from gaitbench.problems import linear_solution

    problem, r, _, _ = solved
    sol = linear_solution(r.solution.t, r.solution.x, r.solution.Q)
    lin = replace(r, solution=sol, evaluation=evaluate(problem, sol))
    path = write_log(tmp_path / "linear.mcap", problem, lin)
    assert read(path).metadata["interpolant"]["kind"] == "linear"
    rc = recheck(read(path))
    tau = rows(rc)["tau from the nodes"]
    assert tau.difference == 0.0 and "interpolant node times" not in rows(rc)
    assert rc.torques_rebuilt and "(linear)" in rc.torques


def test_a_methods_closure_is_said_not_to_be_rebuilt(solved, tmp_path):
    """PMP's torque is its costate law through a spline of the costates (eqs. 37, 39),
    which the log does not hold: the record says so, and recheck says it did not
    rebuild the torques rather than pretend."""
    problem, r, _, _ = solved
    closure = replace(r, solution=replace(r.solution, torque_rule=None, interpolation="pmp"))
    path = write_log(tmp_path / "closure.mcap", problem, closure)
    assert read(path).metadata["interpolant"]["kind"] == "method"
    rc = recheck(read(path))
    assert rc.disagreements == () and not rc.torques_rebuilt
    assert "tau from the nodes" not in rows(rc) and "q from the nodes" in rows(rc)
    assert rc.torques.startswith("the method's closure, not rebuilt ('pmp'")
    assert "every 2nd sample" in rows(rc)["dyn_consistency"].note
    code, out, _ = inspect(path)
    assert code == 0
    assert "  torques between nodes: the method's closure, not rebuilt" in out


def test_a_log_without_the_interpolant_record_rechecks_as_before(solved, tmp_path):
    """Logs written before the record: every other quantity as before, and the output
    says the torques between nodes were not rebuilt."""
    _, _, path, _ = solved
    old = copy_log(path, tmp_path / "old.mcap", data_crcs=True,
                   drop_records=("interpolant",))
    rc = recheck(read(old))
    assert rc.disagreements == () and not rc.torques_rebuilt
    assert "tau from the nodes" not in rows(rc) and "q from the nodes" in rows(rc)
    assert "no 'interpolant' record" in rc.torques
    # re-simulated under straight lines between the samples, which are not the method's
    # quadratics: close, within a tolerance the log measures by every other sample
    dyn = rows(rc)["dyn_consistency"]
    assert 0 < abs(dyn.difference) <= dyn.tolerance < 1e-6 and "every 2nd sample" in dyn.note
    code, out, _ = inspect(old)
    assert code == 0 and "  torques between nodes: not rebuilt" in out


def test_a_malformed_interpolant_record_cannot_be_rechecked(solved):
    _, _, path, _ = solved
    log = read(path)
    log.metadata["interpolant"] = dict(log.metadata["interpolant"], kind="spline")
    with pytest.raises(RecheckError, match="record 'interpolant': unknown kind 'spline'"):
        recheck(log)
    log.metadata["interpolant"] = dict(log.metadata["interpolant"], kind="piecewise-lagrange",
                                       index=[[0, 1, 999]] * 20)
    with pytest.raises(RecheckError, match="does not fit /solver/nodes: .*reads node 999"):
        recheck(log)


def test_lgr_torques_that_jump_at_mesh_points_re_simulate_exactly_when_rebuilt(tmp_path):
    """LGR's polynomials do not meet at mesh points. Straight lines between the samples
    re-simulated Table I's N = 20 motion with a final heel speed 5.5e-6 m/s off, over the
    tolerance its own every-other-sample test measured (a false disagreement); the torques
    rebuilt from the nodes re-simulate it as the evaluator did, bit for bit."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation.options import CollocationOptions

    problem = Problem(paper_scenario("table1"))
    r = solve(problem, "collocation", CollocationOptions(scheme="lgr", N=20))
    assert r.success
    path = write_log(tmp_path / "lgr.mcap", problem, r)
    rc = recheck(read(path))
    assert rc.disagreements == () and rc.torques_rebuilt
    for key in RESIMULATED:
        assert rows(rc)[key].difference == 0.0, key


def test_pmp_torques_are_rebuilt_from_the_logged_costate_law_exactly(tmp_path):
    """PMP's torque is eq. (39) along a cubic Hermite spline of its costates: the log's
    'interpolant' record carries the costates, their rates and the law's data, and recheck
    rebuilds all 2001 torque samples and the re-simulation bit for bit."""
    from gaitbench.comparisons.specs import SPECS, build_options
    from gaitbench.methods import solve

    problem = Problem(paper_scenario("table1"))
    start = solve(problem, "collocation", build_options(SPECS["collocation-paper"]),
                  evaluate=False)
    r = solve(problem, "pmp", build_options(SPECS["pmp"]), guess=start)
    assert r.success
    path = write_log(tmp_path / "pmp.mcap", problem, r)
    assert read(path).metadata["interpolant"]["kind"] == "costate-law"
    rc = recheck(read(path))
    assert rc.disagreements == () and rc.torques_rebuilt
    assert "costate-law" in rc.torques
    for key in ("tau from the nodes", "interpolant node times",
                "costates of the law = /biped/costate", *RESIMULATED):
        assert rows(rc)[key].difference == 0.0, key
    # a costate changed on the topic alone is named
    def nudge(topic, data):
        if topic != "/biped/costate":
            return data
        msg = json.loads(data)
        if msg["t"] > 0.1 and not nudge.done:
            msg["w"][5] += 1e-6
            nudge.done = True
        return json.dumps(msg).encode()

    nudge.done = False
    bad = copy_log(path, tmp_path / "nudged.mcap", data_crcs=True, transform=nudge)
    assert recheck(read(bad)).disagreements == ("costates of the law = /biped/costate "
                                                "(scaled)",)
