"""The whole chain through the command line on the smoke suite (table1 x collocation-hard-hs,
N=20): run, results row, MCAP log, report and figures. The row's figures of merit (energy,
contact forces, violations, dynamic consistency, peak torque, the feasibility verdict and the
checks it failed) are recomputed from the motion in the log it points to; its solver
numbers (status, success, cost, iterations, times) are read back from the log's records; the
report's row shows them. Needs the collocation method."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gaitbench.comparisons.cli import main
from gaitbench.comparisons.results import failed_checks, fill_from_logs, read_results
from gaitbench.methods import available
from gaitbench.problems import Problem, load_scenario

pytestmark = pytest.mark.skipif("collocation" not in available(),
                                reason="collocation method not registered")


def recomputed_from_log(log, tmp_path) -> dict[str, float]:
    """The row's figures of merit recomputed from the logged topics and the scenario file
    attached to the log, by the evaluator's definitions:

    E = int sum_i |q_i' Q_i| dt (section 5.1; locked joints have q_i' = 0), min N_A, min N_B
    (eq. 27), the largest violation over the families joint bounds (eq. 23) and clearance
    (eq. 25) as max h(q) on the samples, torque box (26) as max |Q_i| / Q_max,i - 1, contact
    (29) as max -N; each family at least its value on the method's own nodes (the nodes
    are not logged: that part comes from the evaluation record, as does the end-state
    error, which only the nodes have), and the dynamic consistency |heel(q(T)) - target| of
    the logged re-simulation.
    """
    (name, data), = log.attachments.items()
    scenario_file = tmp_path / name
    scenario_file.write_bytes(data)
    problem = Problem(load_scenario(scenario_file))
    active = list(problem.model.active)
    state, torque = log.topics["/biped/state"], log.topics["/biped/torque"]
    contact, resim = log.topics["/biped/contact"], log.topics["/evaluator/resim"]
    t = state["t"].to_numpy()
    q = state[[f"q_{j}" for j in range(1, 7)]].to_numpy()
    dq = state[[f"dq_{j}" for j in range(1, 7)]].to_numpy()
    tau = torque[[f"tau_{j}" for j in range(1, 7)]].to_numpy()
    NA, NB = contact["N_A"].to_numpy(), contact["N_B"].to_numpy()
    h = np.array([np.array(problem.state_constraints(qk[active])).ravel() for qk in q])
    names = problem.h_names
    family = {
        "joint_bounds": h[:, [i for i, nm in enumerate(names) if nm.startswith("q")]],
        "clearance": h[:, [i for i, nm in enumerate(names) if nm.startswith("clearance")]],
        "torque_box": np.abs(tau[:, active]) / problem.torque_max - 1.0,
        "contact_A": -NA, "contact_B": -NB,
    }
    on_nodes = log.metadata["evaluation"]["violations_mesh"]
    violations = {"end_state": on_nodes["end_state"]}
    for key, values in family.items():
        fine = max(0.0, float(np.max(values))) if values.size else 0.0
        violations[key] = max(fine, on_nodes[key])
    assert violations == pytest.approx(log.metadata["evaluation"]["violations"])
    q_end = resim[[f"q_{j + 1}" for j in active]].to_numpy()[-1]
    heel = np.array(problem.model.points(q_end)[2]).ravel()
    return {
        "violations": violations,
        "peak_torque": float(np.max(np.abs(tau[:, active]))),
        "energy_J": float(np.trapezoid(np.sum(np.abs(dq * tau), axis=1), t)),
        "min_N_A": float(NA.min()),
        "min_N_B": float(NB.min()),
        "max_violation": max(violations.values()),
        "dyn_consistency": float(np.hypot(*(heel - [problem.end_data.x, 0.0]))),
    }


def test_smoke_suite_end_to_end(tmp_path, capsys):
    from gaitbench.logs import read

    out = tmp_path / "smoke"
    code = main(["run", "smoke", "--out", str(out)])
    df = read_results(out)
    assert len(df) == 1
    row = df.iloc[0]
    assert code == (0 if row["success"] else 1)
    assert row["scenario"] == "table1" and row["scheme"] == "hermite-simpson" and row["N"] == 20
    log = read(out / row["log"])
    again = recomputed_from_log(log, tmp_path)
    violations = again.pop("violations")
    for key, value in again.items():
        assert row[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
    checks = failed_checks(violations, again["dyn_consistency"])
    assert (row["failed_checks"] if isinstance(row["failed_checks"], str) else "") == checks
    assert bool(row["feasible"]) == (checks == "")
    run, stats = log.run, log.metadata["stats"]
    assert (row["status"], bool(row["success"])) == (run["status"], run["success"])
    assert row["cost"] == pytest.approx(run["cost"], rel=1e-12)
    assert row["iterations"] == stats["iterations"] == run["iterations"]
    for key in ("setup_s", "solve_s", "total_s", "evaluate_s"):
        assert row[key] == stats[key], key
    families = log.metadata["evaluation"]["violations"]
    worst = max(families, key=families.get)
    named = row["worst_constraint"] if isinstance(row["worst_constraint"], str) else ""
    assert named == (worst if families[worst] > 0 else "")  # '' is read back as missing
    # a table written before worst_constraint existed gets it from the logs
    blank = df.assign(worst_constraint=pd.NA)
    assert fill_from_logs(blank, out)["worst_constraint"].tolist() == [named]
    assert "[1/1] table1" in capsys.readouterr().out
    assert main(["run", "smoke", "--out", str(out)]) == code  # resumed: nothing to run
    assert "0 to run, 1 already finished" in capsys.readouterr().out
    assert main(["report", str(out)]) == 0
    report = capsys.readouterr().out
    assert "## Reproduction: table1" in report
    shown = next(line for line in report.splitlines()
                 if line.startswith(f"| {row['method']} |") and f"{row['energy_J']:.1f}" in line)
    assert f"{row['max_violation']:.1e}" in shown and f"{row['total_s']:.1f}" in shown
    assert main(["plot", str(out)]) == 0
    for name in ("table1_stick", "table1_torques", "table1_contact", "cost_vs_runtime"):
        assert (out / "figures" / f"{name}.png").exists()
        assert (out / "figures" / f"{name}.pdf").exists()
