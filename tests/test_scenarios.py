"""Scenario files: the six paper cases load, bad files are rejected with a clear message."""

from __future__ import annotations

import dataclasses
import math

import pytest

from gaitbench.problems import (
    PAPER_SCENARIOS,
    ScenarioError,
    get_scenario,
    load_scenario,
    paper_scenario,
)
from gaitbench.problems.scenario import Scenario, scenario_path

PAPER = {  # section 5: L, T, q1' at both ends, energy (J)
    "table1": (0.51, 0.34, -1.5, -1.5, 70.6),
    "table2": (0.62, 0.34, -1.95, -1.95, 121.5),
    "obstacle": (0.62, 0.34, -1.95, -1.95, 140.0),
    "table3_heel_up": (0.41, 0.34, -1.2, -1.13, 249.0),
    "table4_swing_ankle": (0.5, 0.33, -1.58, -1.62, 75.0),
    "table5_flexed_knee": (0.5, 0.32, -1.6, -1.6, 74.0),
}


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_paper_scenarios_carry_the_papers_data(name):
    sc = paper_scenario(name)
    L, T, r0, r1, E = PAPER[name]
    assert (sc.step_length, sc.duration, sc.dq1) == (L, T, (r0, r1))
    assert sc.paper.energy_J == E


def test_locked_joints_of_the_paper_cases():
    assert paper_scenario("table1").locked == {1: 0.0, 5: 0.0}
    assert 5 in paper_scenario("table4_swing_ankle").active
    t5 = paper_scenario("table5_flexed_knee")
    assert 1 in t5.active and t5.q2 == (math.radians(10.0), math.radians(1.0))
    assert paper_scenario("obstacle").obstacle_height == 0.1


def write(tmp_path, text, name="user.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


BASE = """
schema = 1
name = "user"
[step]
length_m = 0.5
duration_s = 0.34
dq1_initial = -1.5
dq1_final = -1.5
mean_speed_kmh = 3.5
"""


def test_a_minimal_user_scenario_gets_the_documented_defaults(tmp_path):
    sc = load_scenario(write(tmp_path, BASE))
    assert sc.active == (0, 2, 3, 4) and sc.torque_max == (150.0,) * 6
    assert sc.origin == "stance_toe"


def test_a_step_no_longer_than_half_the_foot_names_the_field(tmp_path):
    """Eqs. (16)-(17) put the heel-touch heel 2 L - l ahead of the toe-off toe."""
    from gaitbench.problems import BoundaryError, Problem

    path = write(tmp_path, BASE.replace("length_m = 0.5", "length_m = 0.1"))
    with pytest.raises(BoundaryError, match=str(path) + r".*'step\.length_m'.*half the foot"):
        Problem(load_scenario(path))


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (BASE.replace("duration_s = 0.34", "duration_s = -0.34"), r"step\.duration_s.*> 0"),
        (BASE.replace("length_m = 0.5", "length_m = nan"), r"step\.length_m.*finite"),
        (BASE.replace("dq1_final = -1.5", ""), r"missing required field 'step\.dq1_final'"),
        (BASE.replace("mean_speed_kmh = 3.5", ""), r"missing required field 'step\.mean_speed"),
        (BASE.replace("mean_speed_kmh = 3.5", "mean_speed_kmh = 0"), r"mean_speed_kmh.*> 0"),
        (BASE.replace("mean_speed_kmh = 3.5", "mean_speed_kmh = 3.5\norigin = 'hip'"),
         r"step\.origin.*one of \['stance_toe', 'stance_ankle'\]"),
        (BASE.replace("[step]", "[stepp]"),
         r"missing table \[step\] \(the file has \[stepp\]: misspelt"),
        (BASE.replace('name = "user"', 'name = "../../elsewhere"'),
         r"'name' must be a plain file-name word"),
        (BASE.replace('name = "user"', 'name = "my step"'), r"'name' must be a plain"),
        (BASE.replace('name = "user"', f'name = "{"s" * 81}"'), r"'name' must be a plain"),
        (BASE.replace("length_m = 0.5", "length_m = 1" + "0" * 400),
         r"'step\.length_m' is too large"),
        (BASE + "\n[clearance]\npoints = [['C']]\n", r"clearance\.points.*non-empty list"),
        (BASE.replace("length_m = 0.5", 'length_m = "long"'), r"step\.length_m.*number"),
        (BASE + "\n[joints]\nactive = [1, 3, 4]\n", r"joints\.active"),
        (BASE + "\n[joints]\ntoe_off_knee = 'up'\n", r"joints\.toe_off_knee.*one of"),
        (BASE + "\n[cost]\nxi = [1, 1]\n", r"cost\.xi.*list of 6"),
        (BASE + "\n[limits]\ntorque_max_Nm = [1, 1, 1, 1, 1, -1]\n",
         r"'limits\.torque_max_Nm\[5\]'"),
        (BASE.replace("length_m", "lenght_m"),
         r"missing required field 'step\.length_m' \(the file has 'step\.lenght_m': misspelt"),
        (BASE + "\ncolour = 'red'\n", r"unknown field.*colour"),
        (BASE + "\n[joints]\nq2_initial_deg = 5.0\n", r"joint 2 is locked"),
        ("schema = 1\nname = [", r"not valid TOML"),
        (BASE + "\n[clearance]\npoints = ['C', 'C']\n", r"clearance\.points.*distinct"),
        (BASE + "\n[limits.bounds_deg]\nq5 = [-120, 20, 3]\n",
         r"'limits\.bounds_deg\.q5' must be a list \[min, max\] of two numbers"),
        (BASE + "\n[limits.bounds_deg]\nq5 = -120\n",
         r"'limits\.bounds_deg\.q5' must be a list \[min, max\]"),
        (BASE + "\n[joints]\nalpha_deg = -90\n", r"joints\.alpha_deg.*between 0 and 180"),
        (BASE + "\n[joints]\nalpha_deg = 400\n", r"joints\.alpha_deg.*between 0 and 180"),
    ],
)
def test_bad_files_are_rejected_naming_file_and_field(tmp_path, text, pattern):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError, match=pattern) as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_a_binary_file_is_a_scenario_error(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\x00\xff\xfe garbage")
    with pytest.raises(ScenarioError, match=r"binary\.toml: not a text \(UTF-8\) file"):
        load_scenario(path)


def test_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.toml")


def test_unreachable_user_step_names_the_file(tmp_path):
    from gaitbench.problems import BoundaryError, Problem

    path = write(tmp_path, BASE.replace("length_m = 0.5", "length_m = 1.2"))
    with pytest.raises(BoundaryError, match=str(path) + ".*unreachable"):
        Problem(load_scenario(path))


def test_bundled_files_are_the_paper_scenarios():
    for name in PAPER_SCENARIOS:
        assert scenario_path(name).is_file()


@pytest.mark.parametrize(("change", "pattern"), [
    ({"duration": math.nan}, r"duration = nan; need a finite number > 0"),
    ({"step_length": -0.5}, r"step_length = -0.5; need a finite number > 0"),
    ({"active": (0, 1)}, r"active = \(0, 1\); need distinct 0-based joints"),
    ({"torque_max": (150.0,) * 5}, r"torque_max = .*; need 6 finite limits"),
    ({"name": "a/b"}, r"name = 'a/b'; need a plain file-name word"),
    ({"hip_speed": math.inf}, r"hip_speed = inf; need a finite speed"),
])
def test_a_scenario_changed_in_python_is_checked_naming_the_field(change, pattern):
    """dataclasses.replace on a loaded scenario went unchecked: a NaN duration surfaced as a
    BoundaryError blaming table1.toml for 'a hip travelling nan m', a short active tuple as
    a KeyError."""
    sc = get_scenario("table1")
    with pytest.raises(ScenarioError, match=pattern):
        dataclasses.replace(sc, **change)


def test_problem_of_a_name_says_to_load_the_scenario():
    from gaitbench.problems import Problem

    with pytest.raises(TypeError, match=r"get_scenario\('table1'\) loads one"):
        Problem("table1")


def test_a_field_a_user_file_omits_takes_the_value_all_paper_scenarios_state(tmp_path):
    """The module's promise: defaults are the paper files' values. Penalty.r defaulted to
    1e4 against the files' 1e5 (README walkthrough audit, 2026-12-21), so a user's copy
    without [penalty] was solved with a tenth of the paper scenarios' penalty."""
    path = tmp_path / "mine.toml"
    path.write_text('schema = 1\nname = "mine"\n[step]\nlength_m = 0.45\nduration_s = 0.36\n'
                    "dq1_initial = -1.4\ndq1_final = -1.4\nmean_speed_kmh = 3.5\n")
    mine = load_scenario(path)
    papers = [get_scenario(n) for n in PAPER_SCENARIOS]

    def leaves(x, prefix=""):
        if dataclasses.is_dataclass(x):
            for f in dataclasses.fields(x):
                yield from leaves(getattr(x, f.name), f"{prefix}.{f.name}")
        else:
            yield prefix, x

    shared = [dict(leaves(s)) for s in papers]
    checked = []
    for key, value in leaves(mine):
        if key.startswith(".paper.") or key in (".name", ".title", ".source"):
            continue
        theirs = {repr(s[key]) for s in shared}
        if len(theirs) == 1:  # every paper scenario states the same value
            assert repr(value) == theirs.pop(), key
            checked.append(key)
    assert ".penalty.r" in checked and ".torque_max" in checked and len(checked) >= 10


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_a_scenario_comes_back_from_its_dict_after_a_json_round_trip(name):
    """What a log records of its scenario (``to_dict``, as JSON) rebuilds that scenario:
    the problem a log's numbers can be re-checked on."""
    import json

    sc = get_scenario(name)
    back = Scenario.from_dict(json.loads(json.dumps(sc.to_dict())), "a log")
    assert back.digest() == sc.digest() and back.to_dict() == sc.to_dict()
    with pytest.raises(ScenarioError, match="a log: unknown field"):
        Scenario.from_dict({**sc.to_dict(), "speed": 1.0}, "a log")
