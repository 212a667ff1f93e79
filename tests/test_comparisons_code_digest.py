"""The code digest of a results row: what makes a finished run stale on a rerun."""

from __future__ import annotations

from gaitbench.comparisons import code_digest as cd
from gaitbench.comparisons.specs import SPECS


def _digest(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return cd._file_digest(path)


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
