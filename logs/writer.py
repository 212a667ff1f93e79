"""Write one solve as one MCAP file (see ``layout`` for what goes where).

A file only appears under its final name once it is complete: it is written to a temporary
name in the same folder, unique per process and call, and renamed with ``os.replace``. A
process killed while writing leaves only a ``.*.part`` file, never a truncated ``.mcap``.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import os
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType, Writer

from gaitbench.problems import Problem, Solution, SolveResult
from gaitbench.problems.interpolant import rule_record

from .encoding import SCHEMA_VERSION, dumps, encode, schema_text, to_ns
from .layout import MESSAGE_ENCODING, PROFILE, SCHEMA_ENCODING, TOPICS
from .motion import Motion, motion_of
from .provenance import provenance
from .scene import SceneBuilder, frame_indices


def log_name(result: SolveResult) -> str:
    """Default file name of a result: scenario, method and a hash of the options."""
    tag = hashlib.sha1(dumps(result.options).encode()).hexdigest()[:10]
    return f"{result.scenario}__{result.method}__{tag}.mcap"


def _evaluation_record(result: SolveResult) -> dict[str, Any]:
    ev = result.evaluation
    if ev is None:
        return {}
    return {f.name: getattr(ev, f.name) for f in dataclasses.fields(ev)
            if f.name not in ("fine", "resim")}


def run_record(problem: Problem, result: SolveResult, motion: Motion | None,
               extra: dict[str, Any] | None) -> dict[str, Any]:
    """The ``run`` metadata record (layout.RUN_FIELDS, then ``extra`` on top)."""
    ev, opts, stats = result.evaluation, result.options, result.stats
    sol = result.solution
    run: dict[str, Any] = {
        "schema_version": SCHEMA_VERSION,
        "scenario": result.scenario,
        "method": result.method,
        "formulation": opts.get("formulation"),
        "scheme": opts.get("scheme"),
        "N": opts.get("N"),
        "status": result.status,
        "success": bool(result.success),
        "message": result.message,
        "energy_J": ev.energy_J if ev else None,
        "cost": ev.cost if ev else None,
        "max_violation": ev.max_violation if ev else None,
        "dyn_consistency": ev.dyn_consistency if ev else None,
        "setup_s": stats.get("setup_s"),
        "solve_s": stats.get("solve_s"),
        "iterations": stats.get("iterations"),
        "motion_source": motion.source if motion else None,
        "interpolation": sol.interpolation if sol is not None else None,
        "active_joints": [j + 1 for j in problem.model.active],
        "locked_joints": {str(j + 1): v for j, v in problem.model.locked.items()},
        **provenance(),
        "written_at": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "log_note": "",
    }
    run.update(extra or {})
    return run


def interpolant_record(solution: Solution) -> dict[str, Any]:
    """The ``interpolant`` record: how the solution's torques between its nodes
    (/solver/nodes) follow from them (``problems.interpolant.rule_record`` of its
    ``torque_rule``; kind 'method' when the torque is the method's own closure)."""
    return rule_record(solution.torque_rule, solution.interpolation)


def _records(problem: Problem, result: SolveResult, motion: Motion | None,
             extra: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    records = {
        "run": run_record(problem, result, motion, extra),
        "scenario": problem.scenario.to_dict(),
        "options": dict(result.options),
        "stats": dict(result.stats),
        "evaluation": _evaluation_record(result),
    }
    if result.solution is not None:
        records["interpolant"] = interpolant_record(result.solution)
    return records


def _rows(a: np.ndarray, k: int) -> list:
    return a[k].tolist()


def _messages(problem: Problem, result: SolveResult, motion: Motion | None):
    """Yield (topic, log_time ns, message dict)."""
    for k, it in enumerate(result.history):
        msg = {"iter": int(it.get("iter", k)), **{str(a): b for a, b in it.items() if a != "iter"}}
        yield "/solver/iteration", k, msg
    if motion is not None:
        s = motion.samples
        for k, t in enumerate(s["t"]):
            ns = to_ns(t)
            yield "/biped/state", ns, {"t": t, "q": _rows(s["q"], k), "dq": _rows(s["dq"], k),
                                       "p": _rows(s["p"], k)}
            yield "/biped/torque", ns, {"t": t, "tau": _rows(s["tau"], k)}
            yield "/biped/contact", ns, {"t": t, "N_A": s["N_A"][k], "N_B": s["N_B"][k],
                                         "F_X": s["F_X"][k]}
        scene = SceneBuilder(problem)
        for k in frame_indices(len(s["t"])):
            t = float(s["t"][k])
            update = scene.scene(t, s["q"][k], float(s["N_A"][k]), float(s["N_B"][k]))
            if update is not None:
                yield "/biped/scene", to_ns(t), update
                yield "/tf", to_ns(t), scene.transforms(t, s["q"][k])
        if motion.resim is not None:
            r = motion.resim
            for k, t in enumerate(r["t"]):
                yield "/evaluator/resim", to_ns(t), {"t": t, "q": _rows(r["q"], k),
                                                     "dq": _rows(r["dq"], k)}
    if result.solution is not None:
        yield from _node_messages(problem, result.solution)
    if result.costate is not None:
        c = result.costate
        w = np.asarray(c.w, dtype=float)
        for k, t in enumerate(np.asarray(c.t, dtype=float)):
            yield "/biped/costate", to_ns(t), {"t": t, "w": w[k].tolist()}


def _node_messages(problem: Problem, sol):
    """The /solver/nodes messages: the solution exactly as the method returned it (its
    node values are copied, never recomputed, so a reader gets the evaluator's input)."""
    m = problem.model
    n, active = m.n, list(m.active)
    x, Q = np.asarray(sol.x, dtype=float), np.asarray(sol.Q, dtype=float)
    q6, p6, Q6 = (np.full((len(x), 6), np.nan) for _ in range(3))
    q6[:, active], p6[:, active], Q6[:, active] = x[:, :n], x[:, n:], Q
    for j, value in m.locked.items():
        q6[:, j] = value
    for k, t in enumerate(np.asarray(sol.t, dtype=float)):
        yield "/solver/nodes", to_ns(t), {"t": float(t), "q": q6[k].tolist(),
                                          "p": p6[k].tolist(), "Q": Q6[k].tolist()}


def _attachment(problem: Problem) -> tuple[str, str, bytes]:
    src = problem.scenario.source
    if src and Path(src).is_file():
        return Path(src).name, "application/toml", Path(src).read_bytes()
    return f"{problem.scenario.name}.json", "application/json", encode(problem.scenario.to_dict())


def _write(stream, problem: Problem, result: SolveResult, extra: dict[str, Any] | None):
    note = ""
    try:
        motion = motion_of(problem, result)
        messages = list(_messages(problem, result, motion))
    except Exception as exc:  # noqa: BLE001 - the log must exist even if the motion is broken
        note = f"motion not recorded: {type(exc).__name__}: {exc}"
        motion = None
        try:
            messages = list(_messages(problem, replace(result, costate=None), None))
        except Exception as exc2:  # noqa: BLE001 - nodes that cannot be written either
            note += f"; nodes not recorded: {type(exc2).__name__}: {exc2}"
            messages = list(_messages(problem, replace(result, costate=None, solution=None),
                                      None))
    # the data section's CRC is what covers the metadata records (run, evaluation, ...):
    # MCAP puts no CRC of their own on them
    writer = Writer(stream, compression=CompressionType.ZSTD, enable_data_crcs=True)
    writer.start(profile=PROFILE, library=f"gaitbench {provenance()['gaitbench_version']}")
    channels = {}
    for topic, name in TOPICS.items():
        sid = writer.register_schema(name=name, encoding=SCHEMA_ENCODING,
                                     data=schema_text(name).encode("utf-8"))
        channels[topic] = writer.register_channel(topic=topic, message_encoding=MESSAGE_ENCODING,
                                                  schema_id=sid)
    messages.sort(key=lambda m: m[1])
    sequence = dict.fromkeys(TOPICS, 0)
    for topic, ns, msg in messages:
        writer.add_message(channel_id=channels[topic], log_time=ns, publish_time=ns,
                           data=encode(msg), sequence=sequence[topic])
        sequence[topic] += 1
    name, media, data = _attachment(problem)
    now = int(datetime.datetime.now(datetime.UTC).timestamp() * 1e9)
    writer.add_attachment(create_time=now, log_time=0, name=name, media_type=media, data=data)
    for rec, values in _records(problem, result, motion, {"log_note": note, **(extra or {})}
                                ).items():
        writer.add_metadata(name=rec, data={str(k): dumps(v) for k, v in values.items()})
    writer.finish()


PART_SUFFIX = ".part"
"""Ending of the temporary file ``write_log`` writes before renaming it into place."""


def unfinished(folder: str | Path) -> list[Path]:
    """The temporary files of logs whose writer died before renaming them (``write_log``
    names them ``.NAME.PID.HEX.part``); only call it where no writer is running."""
    folder = Path(folder)
    return sorted(folder.glob(f".*.mcap.*{PART_SUFFIX}")) if folder.is_dir() else []


def write_log(path: str | os.PathLike, problem: Problem, result: SolveResult,
              extra_metadata: dict[str, Any] | None = None) -> Path:
    """Write ``result`` of ``problem`` as one complete MCAP file.

    Args:
        path: the file to write, or an existing folder (then the name is ``log_name``).
        problem: the problem that was solved (model, end states, obstacle for the scene).
        result: the solve's result, failed or not; its evaluation supplies the fine-grid
            motion and the re-simulation when present, else the solution's nodes are used.
        extra_metadata: more keys for the ``run`` record (they win over the standard ones).

    Returns:
        The path of the finished file. Nothing is left under that name if writing fails.
    """
    path = Path(path)
    if path.is_dir():
        path = path / log_name(result)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:12]}{PART_SUFFIX}")
    try:
        with open(tmp, "wb") as stream:
            _write(stream, problem, result, extra_metadata)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
