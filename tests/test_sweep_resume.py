"""An interrupted sweep, resumed, gives the table of the uninterrupted sweep: the kept
cells' warm data (``comparisons/sweep_warm.py``) start their neighbours as if they had been
solved in the resumed session. Solved for real: collocation (trapezoidal, N = 20, a few
IPOPT iterations a cell) on six cells around Table I, where a cold start and a warm start
end in other iterations, and may end on other optima."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
import pytest

from gaitbench.comparisons.cli import main
from gaitbench.methods import registry

GRID = ["--lengths", "0.45:0.47:3", "--durations", "0.32:0.34:2",
        "--method", "collocation-hard-trap:N=20"]
"""Six cells, every one converges; the serpentine turns after the third."""
TIMING = ["solve_s", "date"]
"""Columns that may differ between two sessions of the same sweep (the session's clock)."""


def _sweep(out, *extra) -> int:
    return main(["sweep", *GRID, "--out", str(out), *extra])


def _table(out) -> pd.DataFrame:
    """sweep.csv as text, the timing columns left out: equal tables are equal cell for cell,
    to the last digit."""
    return pd.read_csv(out / "sweep.csv", dtype=str, keep_default_na=False).drop(
        columns=TIMING)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> pd.DataFrame:
    out = tmp_path_factory.mktemp("whole")
    assert _sweep(out) == 0
    assert not (out / "sweep.warm").exists()  # removed with the partial file at the end
    return _table(out)


@pytest.mark.parametrize("after", [1, 3])
def test_a_resumed_sweep_gives_the_uninterrupted_sweeps_table(uninterrupted, monkeypatch,
                                                               tmp_path, capsys, after):
    """Ctrl-C during cell ``after + 1``, then --resume: every cell has the status, energy,
    iterations and warm_from of the uninterrupted sweep. After 3 cells the next cell is as
    near to the first cell as to the third: the tie goes to the first, solved earlier, in
    both sweeps."""
    spec = registry.get("collocation")
    calls = []

    def interrupting(problem, options, guess):
        calls.append(problem.name)
        if len(calls) > after:
            raise KeyboardInterrupt
        return spec.run(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation", replace(spec, run=interrupting))
    out = tmp_path / "s"
    assert _sweep(out) == 130
    assert len(list((out / "sweep.warm").glob("*.npz"))) == after
    monkeypatch.undo()
    capsys.readouterr()
    assert _sweep(out, "--resume") == 0
    text = capsys.readouterr().out
    assert f"warm starts from {after} of the {after} kept converged cell(s)" in text
    assert "cannot be a warm start" not in text
    resumed = _table(out)
    pd.testing.assert_frame_equal(resumed, uninterrupted)
    assert (resumed["warm_from"] == "").sum() == 1  # the first cell only, as uninterrupted
    assert not (out / "sweep.warm").exists() and not (out / "sweep.partial.csv").exists()
