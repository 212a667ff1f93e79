"""The code digest of a results row: what makes a finished run stale on a rerun."""

from __future__ import annotations

from gaitbench.comparisons import code_digest as cd
from gaitbench.comparisons.specs import SPECS


def _digest(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return cd.file_digest(path)


def test_docstrings_comments_and_layout_do_not_change_a_file_digest_but_code_does(tmp_path):
    base = 'def f(x):\n    return 2 * x\n'
    same = ('"""Module text."""\n# a comment\n\ndef f(x):\n    """Twice x."""\n\n'
            '    return 2 * (x)  # doubled\n')
    other = 'def f(x):\n    return 3 * x\n'
    assert _digest(tmp_path, "a.py", base) == _digest(tmp_path, "b.py", same)
    assert _digest(tmp_path, "c.py", other) != _digest(tmp_path, "d.py", base)


def test_a_run_depends_on_the_code_of_its_guess_chain():
    assert cd.methods_of("pmp", SPECS) == ["pmp", "collocation"]  # guess: collocation-paper
    assert cd.methods_of("pmp-continuation", SPECS) == ["pmp"]
    assert cd.methods_of("scp", SPECS) == ["scp"]
    pmp, alone, colloc = (cd.code_digest(m) for m in (["pmp", "collocation"], ["pmp"],
                                                        ["collocation"]))
    assert len({pmp, alone, colloc}) == 3
    # the same code, other options: two digests
    assert cd.label_digest("collocation-hard-hs", SPECS) != cd.label_digest(
        "collocation-paper", SPECS)


def test_the_digest_covers_every_source_file_of_the_problem_and_the_method():
    files = {**cd._module_files("gaitbench.problems", package=True),
             **cd._method_files("collocation")}
    assert "gaitbench.problems/evaluator.py" in files  # its tolerances decide `feasible`
    assert "gaitbench.methods.collocation/method.py" in files
    assert "gaitbench.methods.registry.py" in files
    assert not any(key.startswith("gaitbench.methods.scp") for key in files)


def test_a_script_the_method_never_imports_is_not_in_its_digest():
    """Benchmarks and diagnoses of a method package (run with ``python -m``) are left out;
    every module they need from the package is still in, found through the imports."""
    colloc = cd._method_files("collocation")
    assert "gaitbench.methods.collocation/bench.py" not in colloc
    assert "gaitbench.methods.collocation/contact_diagnosis.py" not in colloc
    assert "gaitbench.methods.collocation/pointfuns.py" in colloc  # via biped.py
    scp = cd._method_files("scp")
    assert "gaitbench.methods.scp/reference.py" not in scp  # the IPOPT reference of bench.py
    assert "gaitbench.methods.scp/subproblem.py" in scp
    assert "gaitbench.methods.pmp/bench.py" not in cd._method_files("pmp")


def test_every_method_module_a_solve_loads_is_in_the_digest():
    """The static import closure misses nothing that runs: a fresh process solves with
    collocation and SCP and lists the gaitbench.methods modules it loaded."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from gaitbench.methods import solve\n"
        "from gaitbench.methods.collocation import CollocationOptions\n"
        "from gaitbench.methods.scp.options import SCPOptions\n"
        "from gaitbench.problems import paper_problem\n"
        "p = paper_problem('table1')\n"
        "solve(p, 'collocation', CollocationOptions(N=10, scheme='trapezoidal'))\n"
        "solve(p, 'scp', SCPOptions(N=10, max_iter=2))\n"
        "import gaitbench.methods.pmp\n"
        "print(' '.join(m for m in sys.modules if m.startswith('gaitbench.methods.')))\n"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    files = {**cd._method_files("collocation"), **cd._method_files("scp"),
             **cd._method_files("pmp")}
    assert any(m.startswith("gaitbench.methods.collocation.") for m in loaded)
    for module in loaded:
        assert cd._key(module) in files, module


def test_a_label_table_entry_counts_for_its_own_rows_only():
    """Adding a label leaves every other label's digest as it was; changing a label's
    options, or those of the label its guess comes from, changes its digest."""
    import dataclasses

    from gaitbench.comparisons.specs import MethodLabel

    before = {lab: cd.label_digest(lab, SPECS) for lab in ("scp", "pmp", "collocation-paper")}
    more = {**SPECS, "scp-new": MethodLabel("scp-new", "scp", {"N": 20})}
    assert {lab: cd.label_digest(lab, more) for lab in before} == before
    assert cd.label_digest("scp-new", more) != before["scp"]
    renamed = {**SPECS, "scp": dataclasses.replace(SPECS["scp"], description="other")}
    assert cd.label_digest("scp", renamed) == before["scp"]
    paper = SPECS["collocation-paper"]
    changed = {**SPECS, "collocation-paper": dataclasses.replace(
        paper, options={**paper.options, "N": 40})}
    assert cd.label_digest("collocation-paper", changed) != before["collocation-paper"]
    assert cd.label_digest("pmp", changed) != before["pmp"]  # its guess changed
