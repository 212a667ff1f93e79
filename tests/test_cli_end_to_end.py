"""The whole chain through the command line on the smoke suite (table1 x collocation-hard-hs,
N=20): run, results row, MCAP log, report and figures. Needs the collocation method."""

from __future__ import annotations

import pytest

from gaitbench.comparisons.cli import main
from gaitbench.comparisons.results import read_results
from gaitbench.methods import available

pytestmark = pytest.mark.skipif("collocation" not in available(),
                                reason="collocation method not registered")


def test_smoke_suite_end_to_end(tmp_path, capsys):
    from gaitbench.logs import read

    out = tmp_path / "smoke"
    code = main(["run", "smoke", "--out", str(out)])
    df = read_results(out)
    assert len(df) == 1
    row = df.iloc[0]
    assert code == (0 if row["success"] else 1)
    assert row["scenario"] == "table1" and row["scheme"] == "hermite-simpson" and row["N"] == 20
    # every number of the row can be recomputed from the log it points to
    log = read(out / row["log"])
    for key in ("energy_J", "max_violation", "dyn_consistency", "min_N_A"):
        assert row[key] == pytest.approx(log.metadata["evaluation"][key])
    assert "[1/1] table1" in capsys.readouterr().out
    assert main(["run", "smoke", "--out", str(out)]) == code  # resumed: nothing to run
    assert "0 to run, 1 already finished" in capsys.readouterr().out
    assert main(["report", str(out)]) == 0
    assert "## Reproduction: table1" in capsys.readouterr().out
    assert main(["plot", str(out)]) == 0
    for name in ("table1_stick", "table1_torques", "table1_contact", "cost_vs_runtime"):
        assert (out / "figures" / f"{name}.png").exists()
        assert (out / "figures" / f"{name}.pdf").exists()
