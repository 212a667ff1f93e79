"""Suites: named sets of scenarios x method labels, and how a command line picks one."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gaitbench.problems import PAPER_SCENARIOS, get_scenario
from gaitbench.problems.scenario import Scenario

from .errors import UsageError


@dataclass(frozen=True)
class Suite:
    """A comparison suite."""

    name: str
    """Name on the command line and default output directory runs/<name>/."""
    description: str
    """One line for ``gaitbench run --help``."""
    scenarios: tuple[str, ...]
    """Paper scenario names or scenario files."""
    methods: tuple[str, ...]
    """Method labels (see specs.SPECS), optionally with overrides."""
    reference: str | None = None
    """The label whose cost the others are compared with (``gaitbench report
    --reference``), for a suite that poses one problem to several methods."""


PAPER_METHODS = ("collocation-paper", "pmp", "pmp-continuation", "collocation-hard-trap",
                 "collocation-hard-hs", "scp")
"""The paper suite's methods; collocation-paper first, it is PMP's hybrid guess."""

SCP_SCENARIOS = ("table1", "table2", "obstacle")
"""The 4-dof paper scenarios on which issue 7 asks SCP to converge."""

SCP_METHODS = ("collocation-hard-trap:N=50", "scp", "scp-soc", "scp-osqp-soc")
"""The scp suite's methods: the same trapezoidal N=50 hard NLP (SCP's default mesh) solved
by IPOPT and by SCP, on Clarabel with and without the second-order correction and on
OSQP with it (plain OSQP takes 20-30 min on the obstacle and stops 0.55 % early there,
docs/scp_osqp.md)."""

SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite("paper", "the six paper scenarios x PMP (hybrid, continuation), collocation "
              "(paper, hard trap/HS), SCP",
              PAPER_SCENARIOS, PAPER_METHODS),
        Suite("scp", "Tables I, II and the obstacle as one hard trapezoidal N=50 NLP: IPOPT "
              "(collocation-hard-trap:N=50, the reference of report --reference) against "
              "SCP on Clarabel and on OSQP", SCP_SCENARIOS, SCP_METHODS,
              reference=SCP_METHODS[0]),
        Suite("smoke", "table1 x collocation-hard-hs with N=20: a fast check of the chain",
              ("table1",), ("collocation-hard-hs:N=20",)),
    )
}


@dataclass(frozen=True)
class Selection:
    """What ``gaitbench run`` was asked to do."""

    name: str
    """Suite name, or 'custom' for scenarios given one by one."""
    scenarios: tuple[tuple[str, Scenario], ...]
    """(reference passed to the workers: paper name or file path, parsed scenario)."""
    methods: tuple[str, ...]
    """Default method labels."""
    reference: str | None = None
    """The suite's ``Suite.reference`` (None for scenarios given one by one)."""


def select(targets: list[str]) -> Selection:
    """Resolve ``gaitbench run`` targets: one suite name, or scenario names / files.

    Every scenario file is parsed here, so a malformed file stops before any run starts.

    Raises:
        UsageError: a target is neither a suite, a paper scenario nor an existing file, or two
            scenarios share a name.
        ScenarioError: a scenario file is malformed, or takes a paper scenario's name with
            other data (``get_scenario``).
    """
    if not targets:
        targets = ["paper"]
    if len(targets) == 1 and targets[0] in SUITES:
        suite = SUITES[targets[0]]
        refs = suite.scenarios
        name, methods, reference = suite.name, suite.methods, suite.reference
    else:
        for t in targets:
            if t in SUITES:
                raise UsageError(f"suite {t!r} cannot be mixed with other targets")
            if t not in PAPER_SCENARIOS and not Path(t).is_file():
                raise UsageError(
                    f"{t!r} is not a suite {sorted(SUITES)}, a paper scenario "
                    f"{list(PAPER_SCENARIOS)} or an existing scenario file"
                )
        refs, name, methods, reference = tuple(targets), "custom", PAPER_METHODS, None
    scenarios = []
    seen = set()
    for ref in refs:
        sc = get_scenario(ref)
        if sc.name in seen:
            raise UsageError(f"two scenarios are named {sc.name!r}; names must be unique")
        seen.add(sc.name)
        ref = ref if ref in PAPER_SCENARIOS else str(Path(ref).resolve())
        scenarios.append((ref, sc))
    return Selection(name, tuple(scenarios), tuple(methods), reference)
