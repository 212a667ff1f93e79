"""gaitbench scenarios: the list, one scenario resolved, and clean errors for bad input."""

import math
from pathlib import Path

import pytest

from gaitbench.comparisons.cli import EXIT_USAGE, main
from gaitbench.problems import PAPER_SCENARIOS, get_scenario, paper_problem


def test_list_names_every_paper_scenario_with_its_published_energy(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for name in PAPER_SCENARIOS:
        row = next(line for line in lines if line.split()[:1] == [name])
        assert f"{get_scenario(name).paper.energy_J:g}" in row.split()


def test_show_prints_resolved_values_and_end_postures(capsys):
    assert main(["scenarios", "show", "table3_heel_up"]) == 0
    out = dict(
        line.split(" = ", 1) for line in capsys.readouterr().out.splitlines() if " = " in line
    )
    sc = get_scenario("table3_heel_up")
    assert float(out["step_length"]) == sc.step_length
    assert float(out["paper.energy_J"]) == sc.paper.energy_J
    q0 = [float(v) for v in out["toe_off.q_deg"].strip("[]").split(",")]
    start = paper_problem("table3_heel_up").start.q
    assert q0 == pytest.approx([math.degrees(v) for v in start], abs=1e-3)


def test_show_of_a_scenario_file(tmp_path, capsys):
    text = get_scenario("table1").source
    path = tmp_path / "mine.toml"
    path.write_text(Path(text).read_text().replace('name = "table1"', 'name = "mine"'))
    assert main(["scenarios", "show", str(path)]) == 0
    assert capsys.readouterr().out.startswith("# mine:")


@pytest.mark.parametrize(
    "content, expected",
    [
        (None, "cannot read scenario file"),
        ("schema = 1\nname = 'x'\n[step\n", "not valid TOML"),
        ("schema = 1\nname = 'x'\n[step]\nlength_m = -1\nduration_s = 0.3\n"
         "dq1_initial = 0\ndq1_final = 0\n", "step.length_m"),
    ],
)
def test_bad_scenario_is_one_line_and_exit_2(tmp_path, capsys, content, expected):
    path = tmp_path / "bad.toml"
    if content is not None:
        path.write_text(content)
    assert main(["scenarios", "show", str(path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err and "Traceback" not in err


def test_a_mistyped_paper_name_is_named_as_such_with_the_nearest_one(capsys):
    """'tabel1' said 'cannot read scenario file (No such file or directory)'."""
    assert main(["scenarios", "show", "tabel1"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "neither a paper scenario" in err and "did you mean 'table1'?" in err
    assert err.count("\n") == 1


def test_every_subcommand_has_help_with_examples(capsys):
    for cmd in ("scenarios", "run", "report", "plot", "bench", "sweep", "inspect"):
        with pytest.raises(SystemExit) as exc:
            main([cmd, "--help"])
        assert exc.value.code == 0
        assert "examples:" in capsys.readouterr().out


def test_the_readmes_scenario_example_is_accepted(tmp_path, capsys):
    """The README's 'Add a scenario' file, copied out of the README as it stands."""
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    block = readme.split("### Add a scenario", 1)[1].split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "my_step.toml"
    path.write_text(block)
    assert main(["scenarios", "show", str(path)]) == 0
    assert "step_length = 0.45" in capsys.readouterr().out
