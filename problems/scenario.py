"""Scenarios: the data of one swing step, as TOML files validated on load.

A scenario file states the paper's data (step length, swing time, stance-ankle rates, locked
joints) and every value the paper leaves unstated, each with the reason in a comment; the
table in docs/choices.md collects them. Defaults below apply to user files that omit a field
and are the same values the paper scenarios state. Angles are in degrees in files, radians
in memory.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ScenarioError

SCHEMA = 1

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,79}")
"""What a scenario file's ``name`` may be: it becomes part of its runs' log file names. At
most 80 characters, so that a sweep's cell names (the name + '_L0.510_T0.340', 94) fit in
CELL_NAME_PATTERN's 100."""

CELL_NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
"""What a Scenario built in Python may be named (a file's name plus a sweep cell's suffix)."""
JOINTS = 6

DEFAULT_TORQUE_MAX = 150.0
"""N m at every joint: see docs/choices.md (one limit for all joints keeps nu_i = 1)."""
DEFAULT_ALPHA_DEG = 90.0
"""Upright trunk at both ends (eq. 19: 'alpha equal or close to pi/2')."""
DEFAULT_BETA_DEG = 0.0
"""Locked swing ankle: neutral, the sole perpendicular to the shin (docs/choices.md)."""
DEFAULT_BOUNDS_DEG = {5: (-120.0, 20.0)}
"""Joint bounds of eq. (22), 1-based joint -> (min, max) deg; the swing knee only."""
ORIGINS = ("stance_toe", "stance_ankle")
"""Readings of the origin O of eqs. (16)-(17) (``Scenario.origin``)."""
DEFAULT_ORIGIN = "stance_toe"
"""O at the stance toe B: the only reading in which (16)-(17) reposition the swing foot
symmetrically about the stance foot, L behind it at toe-off and L ahead at heel-touch
(docs/choices.md)."""


@dataclass(frozen=True)
class PaperReference:
    """The paper's published values for a scenario (for reports only, never for solving)."""

    table: str = ""
    """Paper table ('I'..'V') or section."""
    figures: str = ""
    """Paper figure numbers of the motion, torques and reactions."""
    energy_J: float = math.nan
    """Published energy expenditure E (J)."""
    mean_speed_kmh: float = math.nan
    """Published mean speed v-bar (km/h)."""
    single_support_pct: float = math.nan
    """Published single-support percentage P."""


@dataclass(frozen=True)
class Penalty:
    """Exact penalty of eq. (32): J_r = J + r/2 int h+' D_h h+ dt, h+ = max(0, h + b)."""

    r: float = 1.0e5
    """Penalty multiplier r."""
    b_clearance_m: float = 0.0
    """Margin b_i of the clearance/obstacle constraints (m)."""
    b_joint_deg: float = 0.0
    """Margin b_i of the joint bounds (deg in files, rad in ``b_joint``)."""
    zeta_clearance: float = 1.0
    """Weight zeta_i of a clearance constraint (per m^2)."""
    zeta_joint: float = 1.0
    """Weight zeta_i of a joint bound (per rad^2)."""

    @property
    def b_joint(self) -> float:
        """Joint-bound margin in rad."""
        return math.radians(self.b_joint_deg)


@dataclass(frozen=True)
class Scenario:
    """One swing step: the paper's data plus our stated choices. Immutable, validated."""

    name: str
    """Short identifier (file stem of the paper scenarios)."""
    title: str
    """One-line description."""
    step_length: float
    """L (m), eqs. (16)-(17)."""
    duration: float
    """T = t_f - t_i (s)."""
    dq1: tuple[float, float]
    """Stance-ankle rate at toe-off and heel-touch (rad/s), eq. (20)."""
    active: tuple[int, ...]
    """Active joints, 0-based (joint i of the paper is i - 1)."""
    origin: str = DEFAULT_ORIGIN
    """Where the origin O of eqs. (16)-(17) is, the point from which the swing toe's L
    (toe-off) and the swing heel's L - l (heel-touch) are measured: 'stance_toe' (the
    stance toe B) or 'stance_ankle' (the ground point under the stance ankle, the reading
    of the commits before 29322c4); docs/choices.md."""
    hip_speed: float = math.nan
    """Mean horizontal hip speed over the swing, v-bar (m/s): fixes the hip travel v-bar T
    from which q1 at both ends follows (docs/choices.md). Required unless q1 is given."""
    q1: tuple[float, float] | None = None
    """Stance-ankle angle at both ends (rad); None: the hip-travel rule of docs/choices.md."""
    q2: tuple[float, float] = (0.0, 0.0)
    """Stance-knee angle at both ends (rad)."""
    dq2: tuple[float, float] = (0.0, 0.0)
    """Stance-knee rate at both ends (rad/s)."""
    q6: tuple[float, float] = (math.radians(DEFAULT_BETA_DEG),) * 2
    """Swing-ankle angle at both ends (rad); the constant beta when it is locked."""
    dq6: tuple[float, float] = (0.0, 0.0)
    """Swing-ankle rate at both ends (rad/s)."""
    alpha: float = math.radians(DEFAULT_ALPHA_DEG)
    """Absolute trunk angle at both ends (rad), eq. (19)."""
    knee: tuple[str, str] = ("counter", "flexed")
    """Swing-knee branch at toe-off and heel-touch (see boundary.KNEE_BRANCHES)."""
    torque_max: tuple[float, ...] = (DEFAULT_TORQUE_MAX,) * JOINTS
    """Q_i^max (N m) per joint, eq. (26); entries of locked joints are ignored."""
    xi: tuple[float, ...] = (1.0,) * JOINTS
    """Weights xi_i of eq. (31) per joint."""
    bounds: dict[int, tuple[float, float]] = field(
        default_factory=lambda: {
            j - 1: (math.radians(lo), math.radians(hi))
            for j, (lo, hi) in DEFAULT_BOUNDS_DEG.items()
        }
    )
    """Joint bounds of eq. (22): 0-based joint -> (min, max) rad."""
    clearance_points: tuple[str, ...] = ("C", "D", "M")
    """Sole points kept above the ground/obstacle curve, eq. (25)."""
    obstacle_height: float = 0.0
    """h of eq. (24) (m); 0 for flat ground."""
    obstacle_peak: float = 0.5
    """Position of the peak as a fraction c/l of the span D^i..C^f (0.5 in section 5.1.2)."""
    penalty: Penalty = field(default_factory=Penalty)
    """Exact-penalty data of eq. (32)."""
    paper: PaperReference = field(default_factory=PaperReference)
    """The paper's published values."""
    source: str = ""
    """File the scenario was read from."""
    notes: str = ""
    """Free text carried into reports."""

    def __post_init__(self):
        """The checks that a ``Scenario`` built in Python (or changed with
        ``dataclasses.replace``) needs to be solvable, with messages naming the field; a
        file's fields are checked first, with their file and key, by ``parse_scenario``."""
        where = f"Scenario {self.name!r}" + (f" ({self.source})" if self.source else "")

        def bad(field_: str, need: str):
            raise ScenarioError(f"{where}: {field_} = {getattr(self, field_)!r}; need {need}")

        def finite(v) -> bool:
            return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

        if not isinstance(self.name, str) or not CELL_NAME_PATTERN.fullmatch(self.name):
            bad("name", "a plain file-name word (letters, digits, '_', '-', '.')")
        for f in ("step_length", "duration"):
            if not (finite(getattr(self, f)) and getattr(self, f) > 0):
                bad(f, "a finite number > 0")
        if not (len(self.dq1) == 2 and all(finite(v) for v in self.dq1)):
            bad("dq1", "two finite rates (rad/s)")
        act = self.active
        if (not all(isinstance(j, int) and not isinstance(j, bool) for j in act)
                or len(set(act)) != len(act) or not set(act) <= set(range(JOINTS))
                or not {0, 2, 3, 4} <= set(act)):
            bad("active", "distinct 0-based joints 0..5 including 0, 2, 3, 4")
        if self.origin not in ORIGINS:
            bad("origin", f"one of {list(ORIGINS)}")
        if self.q1 is None and not (finite(self.hip_speed) and self.hip_speed > 0):
            bad("hip_speed", "a finite speed > 0 (m/s) when q1 is not given")
        if self.q1 is not None and not (len(self.q1) == 2 and all(finite(v) for v in self.q1)):
            bad("q1", "None or two finite angles (rad)")
        for f in ("q2", "dq2", "q6", "dq6"):
            if not (len(getattr(self, f)) == 2 and all(finite(v) for v in getattr(self, f))):
                bad(f, "two finite numbers")
        if not (len(self.torque_max) == JOINTS
                and all(finite(v) and v > 0 for v in self.torque_max)):
            bad("torque_max", f"{JOINTS} finite limits > 0 (N m)")
        if not (len(self.xi) == JOINTS and all(finite(v) and v > 0 for v in self.xi)):
            bad("xi", f"{JOINTS} finite weights > 0")
        if not (finite(self.obstacle_height) and self.obstacle_height >= 0):
            bad("obstacle_height", "a finite height >= 0 (m)")
        if not (finite(self.obstacle_peak) and 0 < self.obstacle_peak < 1):
            bad("obstacle_peak", "a number in (0, 1)")

    def digest(self) -> str:
        """A 16-hex-digit hash of every value that defines the problem and the paper data
        (not ``title``, ``source`` nor ``notes``): equal digests, same problem. Results
        directories use it to tell a finished run from one of an edited scenario file."""
        items = []
        for f in fields(self):
            if f.name in ("title", "source", "notes"):
                continue
            v = getattr(self, f.name)
            items.append((f.name, sorted(v.items()) if isinstance(v, dict) else v))
        return hashlib.sha256(repr(items).encode()).hexdigest()[:16]

    @property
    def locked(self) -> dict[int, float]:
        """Locked joints (0-based) -> constant angle (rad)."""
        ends = {1: self.q2, 5: self.q6}
        return {j: ends[j][0] for j in range(JOINTS) if j not in self.active}

    @property
    def dof(self) -> int:
        """Number of active joints n."""
        return len(self.active)

    def to_dict(self) -> dict[str, Any]:
        """Every resolved parameter as plain values (for logs and reports)."""
        from dataclasses import asdict

        d = asdict(self)
        d["bounds"] = {str(k + 1): list(v) for k, v in self.bounds.items()}
        d["active"] = [j + 1 for j in self.active]
        return d

    @classmethod
    def from_dict(cls, record: dict[str, Any], where: str) -> Scenario:
        """The scenario of ``to_dict``'s output, also after a JSON round trip (lists for
        tuples, null for nan): ``Scenario.from_dict(sc.to_dict(), ...) == sc``.

        Raises:
            ScenarioError: a field is unknown, missing or invalid (named with ``where``).
        """
        unknown = sorted(set(record) - {f.name for f in fields(cls)})
        if unknown:
            raise ScenarioError(f"{where}: unknown field(s) {unknown}")
        d = {k: _tupled(v) for k, v in record.items()}
        try:
            if "active" in d:
                d["active"] = tuple(int(j) - 1 for j in d["active"])
            if "bounds" in d:
                d["bounds"] = {int(k) - 1: tuple(v) for k, v in record["bounds"].items()}
            if "hip_speed" in d:
                d["hip_speed"] = _nan(d["hip_speed"])
            if "penalty" in d:
                d["penalty"] = Penalty(**record["penalty"])
            if "paper" in d:
                d["paper"] = PaperReference(**{k: _nan(v) for k, v in record["paper"].items()})
            return cls(**d)
        except (TypeError, ValueError, AttributeError) as exc:
            raise ScenarioError(f"{where}: does not rebuild a scenario "
                                f"({type(exc).__name__}: {exc})") from None


def _tupled(v: Any) -> Any:
    """JSON's lists back to the tuples of a frozen dataclass."""
    return tuple(_tupled(x) for x in v) if isinstance(v, list) else v


def _nan(v: Any) -> Any:
    """JSON's null back to nan."""
    return math.nan if v is None else v


def _where(source: str, key: str) -> str:
    return f"{source}: field '{key}'"


class _Reader:
    """Typed access to a parsed TOML table with messages naming file and field."""

    def __init__(self, data: dict[str, Any], source: str, prefix: str = ""):
        self.data = data
        self.source = source
        self.prefix = prefix
        self.used: set[str] = set()

    def key(self, k: str) -> str:
        return f"{self.prefix}{k}"

    def table(self, k: str, required: bool = False) -> _Reader:
        v = self.data.get(k)
        self.used.add(k)
        if v is None:
            if required:
                raise ScenarioError(f"{self.source}: missing table [{self.key(k)}]"
                                    f"{self._unknown_hint(k, table=True)}")
            v = {}
        if not isinstance(v, dict):
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be a table")
        return _Reader(v, self.source, f"{self.key(k)}.")

    def number(self, k: str, default: float | None = None, *, positive=False, nonneg=False,
               required=False) -> float:
        self.used.add(k)
        if k not in self.data:
            if required or default is None:
                raise ScenarioError(f"{self.source}: missing required field "
                                    f"'{self.key(k)}'{self._unknown_hint(k)}")
            return float(default)
        v = self.data[k]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be a number, got {v!r}")
        try:
            v = float(v)
        except OverflowError:
            raise ScenarioError(f"{_where(self.source, self.key(k))} is too large for a "
                                "number (a float)") from None
        if not math.isfinite(v):
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be finite, got {v}")
        if positive and v <= 0:
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be > 0, got {v}")
        if nonneg and v < 0:
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be >= 0, got {v}")
        return v

    def optional_number(self, k: str) -> float | None:
        return self.number(k) if k in self.data else None

    def string(self, k: str, default: str | None = None, choices: tuple[str, ...] = ()) -> str:
        self.used.add(k)
        if k not in self.data:
            if default is None:
                raise ScenarioError(f"{self.source}: missing required field "
                                    f"'{self.key(k)}'{self._unknown_hint(k)}")
            return default
        v = self.data[k]
        if not isinstance(v, str):
            raise ScenarioError(f"{_where(self.source, self.key(k))} must be a string, got {v!r}")
        if choices and v not in choices:
            raise ScenarioError(
                f"{_where(self.source, self.key(k))} must be one of {list(choices)}, got {v!r}"
            )
        return v

    def numbers(self, k: str, default: tuple[float, ...], length: int, **kw) -> tuple[float, ...]:
        self.used.add(k)
        if k not in self.data:
            return tuple(default)
        v = self.data[k]
        if not isinstance(v, list) or len(v) != length:
            raise ScenarioError(
                f"{_where(self.source, self.key(k))} must be a list of {length} numbers, got {v!r}"
            )
        sub = _Reader({f"{i}]": x for i, x in enumerate(v)}, self.source, f"{self.key(k)}[")
        return tuple(sub.number(f"{i}]", **kw) for i in range(length))

    def _unknown_hint(self, k: str, table: bool = False) -> str:
        """' (the file has ...: misspelt?)' when a key of this table is close to the
        missing required key (or sub-table, ``table``) ``k``."""
        near = difflib.get_close_matches(k, [str(x) for x in self.data], n=1, cutoff=0.7)
        if not near:
            return ""
        shown = f"[{self.key(near[0])}]" if table else f"'{self.key(near[0])}'"
        return f" (the file has {shown}: misspelt?)"

    def check_unknown(self, allowed: set[str] | None = None):
        extra = set(self.data) - (allowed if allowed is not None else self.used)
        if extra:
            raise ScenarioError(
                f"{self.source}: unknown field(s) {sorted(self.key(e) for e in extra)}"
            )


def parse_scenario(data: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a parsed scenario document and build the ``Scenario``.

    Raises:
        ScenarioError: naming ``source`` and the offending field.
    """
    top = _Reader(data, source)
    schema = top.number("schema", SCHEMA)
    if schema != SCHEMA:
        raise ScenarioError(f"{_where(source, 'schema')}: unsupported version {schema:g}")
    name = top.string("name")
    if not NAME_PATTERN.fullmatch(name):
        raise ScenarioError(
            f"{_where(source, 'name')} must be a plain file-name word (letters, digits, '_', "
            f"'-', '.'; starting with a letter or digit), got {name!r}: it names the run's "
            "log file")
    title = top.string("title", name)
    notes = top.string("notes", "")

    step = top.table("step", required=True)
    L = step.number("length_m", required=True, positive=True)
    T = step.number("duration_s", required=True, positive=True)
    dq1 = (step.number("dq1_initial", required=True), step.number("dq1_final", required=True))
    speed = step.optional_number("mean_speed_kmh")
    if speed is not None and speed <= 0:
        raise ScenarioError(f"{_where(source, 'step.mean_speed_kmh')} must be > 0, got {speed}")
    origin = step.string("origin", DEFAULT_ORIGIN, ORIGINS)
    step.check_unknown()

    jt = top.table("joints")
    active_raw = jt.data.get("active", [1, 3, 4, 5])
    jt.used.add("active")
    if (
        not isinstance(active_raw, list)
        or not all(isinstance(j, int) and not isinstance(j, bool) for j in active_raw)
        or sorted(set(active_raw)) != sorted(active_raw)
        or not set(active_raw) <= {1, 2, 3, 4, 5, 6}
        or not {1, 3, 4, 5} <= set(active_raw)
    ):
        raise ScenarioError(
            f"{_where(source, 'joints.active')} must list distinct joints from 1..6 including "
            "1, 3, 4, 5 (only the stance knee 2 and swing ankle 6 can be locked), "
            f"got {active_raw!r}"
        )
    active = tuple(sorted(j - 1 for j in active_raw))
    alpha_deg = jt.number("alpha_deg", DEFAULT_ALPHA_DEG)
    if not 0.0 < alpha_deg < 180.0:  # eq. (19): the trunk's angle to the ground, near 90
        raise ScenarioError(f"{_where(source, 'joints.alpha_deg')} = {alpha_deg:g}: the "
                            "trunk's angle to the ground (eq. 19) must lie strictly between "
                            "0 and 180 deg, the trunk above the hip")
    alpha = math.radians(alpha_deg)
    beta = jt.number("beta_deg", DEFAULT_BETA_DEG)

    def pair(prefix: str, default: float, deg: bool) -> tuple[float, float]:
        unit = "_deg" if deg else ""
        a = jt.number(f"{prefix}_initial{unit}", default)
        b = jt.number(f"{prefix}_final{unit}", default)
        return (math.radians(a), math.radians(b)) if deg else (a, b)

    q2 = pair("q2", 0.0, True)
    dq2 = pair("dq2", 0.0, False)
    q6 = pair("q6", beta, True)
    dq6 = pair("dq6", 0.0, False)
    for j, (qq, dd) in {1: (q2, dq2), 5: (q6, dq6)}.items():
        if j not in active and (qq[0] != qq[1] or dd != (0.0, 0.0)):
            raise ScenarioError(
                f"{source}: joint {j + 1} is locked, so q{j + 1} must be equal at both ends and "
                f"its rates zero (fields joints.q{j + 1}_*/dq{j + 1}_*)"
            )
    q1i, q1f = jt.optional_number("q1_initial_deg"), jt.optional_number("q1_final_deg")
    if (q1i is None) != (q1f is None):
        raise ScenarioError(
            f"{source}: give both joints.q1_initial_deg and joints.q1_final_deg, or neither "
            "(then the constant-rate rule of docs/choices.md applies)"
        )
    q1 = None if q1i is None else (math.radians(q1i), math.radians(q1f))
    if q1 is None and speed is None:
        raise ScenarioError(
            f"{source}: missing required field 'step.mean_speed_kmh' (the mean hip speed that "
            "fixes q1 at both ends), or give joints.q1_initial_deg and joints.q1_final_deg"
        )
    knee = (
        jt.string("toe_off_knee", "counter", ("flexed", "counter")),
        jt.string("heel_touch_knee", "flexed", ("flexed", "counter")),
    )
    jt.check_unknown()

    lim = top.table("limits")
    tmax = lim.numbers("torque_max_Nm", (DEFAULT_TORQUE_MAX,) * JOINTS, JOINTS, positive=True)
    bt = lim.table("bounds_deg")
    bounds: dict[int, tuple[float, float]] = {}
    raw_bounds = bt.data if bt.data else {f"q{j}": list(v) for j, v in DEFAULT_BOUNDS_DEG.items()}
    for k, v in raw_bounds.items():
        if k not in {f"q{j}" for j in range(1, 7)}:
            raise ScenarioError(f"{_where(source, 'limits.bounds_deg.' + k)}: unknown joint")
        if not (isinstance(v, list) and len(v) == 2):
            raise ScenarioError(f"{_where(source, 'limits.bounds_deg.' + k)} must be a list "
                                f"[min, max] of two numbers (deg), got {v!r}")
        sub = _Reader({"min": v[0], "max": v[1]}, source, f"limits.bounds_deg.{k}.")
        lo, hi = sub.number("min"), sub.number("max")
        if lo >= hi:
            raise ScenarioError(f"{_where(source, 'limits.bounds_deg.' + k)}: min must be < max")
        bounds[int(k[1:]) - 1] = (math.radians(lo), math.radians(hi))
        bt.used.add(k)
    lim.check_unknown()

    cost = top.table("cost")
    xi = cost.numbers("xi", (1.0,) * JOINTS, JOINTS, positive=True)
    cost.check_unknown()

    cl = top.table("clearance")
    pts_raw = cl.data.get("points", ["C", "D", "M"])
    cl.used.add("points")
    if (not isinstance(pts_raw, list) or not pts_raw
            or not all(isinstance(x, str) for x in pts_raw) or not set(pts_raw) <= {"C", "D", "M"}
            or len(set(pts_raw)) != len(pts_raw)):
        raise ScenarioError(
            f"{_where(source, 'clearance.points')} must be a non-empty list of distinct points "
            f"from ['C','D','M'], got {pts_raw!r}"
        )
    obstacle_height = cl.number("obstacle_height_m", 0.0, nonneg=True)
    obstacle_peak = cl.number("obstacle_peak", 0.5, positive=True)
    if obstacle_peak >= 1.0:
        raise ScenarioError(f"{_where(source, 'clearance.obstacle_peak')} must be in (0, 1)")
    cl.check_unknown()

    pen = top.table("penalty")
    penalty = Penalty(
        r=pen.number("r", Penalty.r, positive=True),
        b_clearance_m=pen.number("b_clearance_m", Penalty.b_clearance_m, nonneg=True),
        b_joint_deg=pen.number("b_joint_deg", Penalty.b_joint_deg, nonneg=True),
        zeta_clearance=pen.number("zeta_clearance", Penalty.zeta_clearance, positive=True),
        zeta_joint=pen.number("zeta_joint", Penalty.zeta_joint, positive=True),
    )
    pen.check_unknown()

    pp = top.table("paper")
    paper = PaperReference(
        table=pp.string("table", ""),
        figures=pp.string("figures", ""),
        energy_J=pp.number("energy_J", math.nan) if "energy_J" in pp.data else math.nan,
        mean_speed_kmh=pp.number("mean_speed_kmh", math.nan) if "mean_speed_kmh" in pp.data
        else math.nan,
        single_support_pct=pp.number("single_support_pct", math.nan)
        if "single_support_pct" in pp.data else math.nan,
    )
    pp.check_unknown()
    top.check_unknown()

    return Scenario(
        name=name, title=title, step_length=L, duration=T, dq1=dq1, active=active,
        origin=origin, hip_speed=math.nan if speed is None else speed / 3.6, q1=q1,
        q2=q2, dq2=dq2, q6=q6, dq6=dq6, alpha=alpha, knee=knee, torque_max=tmax, xi=xi,
        bounds=bounds, clearance_points=tuple(pts_raw), obstacle_height=obstacle_height,
        obstacle_peak=obstacle_peak, penalty=penalty, paper=paper, source=source, notes=notes,
    )


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Raises:
        ScenarioError: unreadable file, bad TOML, or a bad field (the message names both).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"{path}: not a text (UTF-8) file: byte {exc.start} is 0x{exc.object[exc.start]:02x}"
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return parse_scenario(data, str(path))


PAPER_SCENARIOS = ("table1", "table2", "obstacle", "table3_heel_up", "table4_swing_ankle",
                   "table5_flexed_knee")
"""The six cases of the paper's section 5, in the paper's order."""


def scenario_path(name: str) -> Path:
    """Path of a bundled paper scenario file."""
    return Path(str(resources.files("gaitbench.problems") / "scenarios" / f"{name}.toml"))


def paper_scenario(name: str) -> Scenario:
    """Load one of the bundled paper scenarios by name.

    Raises:
        ScenarioError: unknown name (the message lists the valid ones).
    """
    if name not in PAPER_SCENARIOS:
        raise ScenarioError(f"unknown paper scenario {name!r}; valid: {list(PAPER_SCENARIOS)}")
    return load_scenario(scenario_path(name))


def get_scenario(name_or_path: str | Path) -> Scenario:
    """A bundled scenario by name, or a scenario file by path.

    Raises:
        ScenarioError: as ``load_scenario``; a bare word that is neither a paper scenario
            nor a file (with the nearest paper name); or the file takes a paper scenario's name with
            other data (reports would put the paper's table beside it, and its runs would
            replace the paper scenario's).
    """
    word = str(name_or_path)
    if word in PAPER_SCENARIOS:
        return paper_scenario(word)
    if not Path(word).exists() and Path(word).suffix != ".toml" and "/" not in word:
        near = difflib.get_close_matches(word, PAPER_SCENARIOS, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ScenarioError(f"{word}: neither a paper scenario ({', '.join(PAPER_SCENARIOS)})"
                            f" nor a scenario file{hint}")
    sc = load_scenario(name_or_path)
    if sc.name in PAPER_SCENARIOS and sc.digest() != paper_scenario(sc.name).digest():
        raise ScenarioError(
            f"{name_or_path}: name = {sc.name!r} is a paper scenario's, but the file's data "
            "differ from it; give the file another name (the report would put the paper's "
            "table beside it, and its runs would replace the paper scenario's)")
    return sc
