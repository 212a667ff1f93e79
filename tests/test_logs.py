"""MCAP run logs (issue 4): round trip, plain-mcap reading, Foxglove schemas, failures."""

from __future__ import annotations

import importlib.metadata
import json
import math
import multiprocessing
import shutil
from dataclasses import replace
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.decoder import DecoderFactory
from mcap.reader import make_reader
from scipy.interpolate import interp1d

from gaitbench.logs import TOPICS, LogError, read, write_log
from gaitbench.logs.encoding import plain, schema
from gaitbench.problems import Costate, GaitbenchError, Solution, SolveResult, paper_problem
from gaitbench.problems.evaluator import evaluate

NODES = 11


def guess_result(problem, K: int = NODES, **kw) -> SolveResult:
    """A 'solve' that returns the problem's own initial guess (a real trajectory, not a
    converged one), with a two-step solver history and zero costates."""
    x, Q = problem.initial_guess(K)
    t = np.linspace(0.0, problem.duration, K)
    f = interp1d(t, Q, axis=0)
    sol = Solution(t, x, Q, lambda s: f(s), "linear")
    history = [{"iter": 0, "objective": 2.0, "inf_pr": 1.0, "inf_du": math.nan},
               {"iter": 1, "objective": 1.5, "inf_pr": 0.1, "inf_du": 0.2}]
    fields = dict(scenario=problem.name, method="guess", success=True, status="converged",
                  options={"formulation": "hard", "scheme": "trapezoidal", "N": K - 1},
                  solution=sol, costate=Costate(t, np.zeros((K, 2 * problem.n)), "pmp"),
                  stats={"iterations": 1, "setup_s": 0.5, "solve_s": 1.25}, history=history)
    fields.update(kw)
    return SolveResult(**fields)


@pytest.fixture(scope="module")
def obstacle():
    return paper_problem("obstacle")


@pytest.fixture(scope="module")
def evaluated(obstacle, tmp_path_factory):
    """A log of the guess judged by the common evaluator (fine grid + re-simulation)."""
    r = guess_result(obstacle)
    r = replace(r, evaluation=evaluate(obstacle, r.solution))
    path = write_log(tmp_path_factory.mktemp("logs") / "evaluated.mcap", obstacle, r)
    return r, path


def vec(df, name, k=6):
    return df[[f"{name}_{i}" for i in range(1, k + 1)]].to_numpy()


@pytest.mark.parametrize("name", ["table1", "table5_flexed_knee"])
def test_the_solver_nodes_topic_is_the_solution_bit_for_bit(name, tmp_path):
    """/solver/nodes holds what the evaluator judged: t, x = (qa, p) and Q of the
    Solution, unchanged; a locked joint has its lock's angle and no momentum or torque."""
    problem = paper_problem(name)
    r = guess_result(problem)
    log = read(write_log(tmp_path / "run.mcap", problem, r))
    df = log.topics["/solver/nodes"]
    m, n = problem.model, problem.n
    act = list(m.active)
    lock = [j for j in range(6) if j not in act]
    np.testing.assert_array_equal(df["t"], r.solution.t)
    np.testing.assert_array_equal(vec(df, "q")[:, act], r.solution.x[:, :n])
    np.testing.assert_array_equal(vec(df, "p")[:, act], r.solution.x[:, n:])
    np.testing.assert_array_equal(vec(df, "Q")[:, act], r.solution.Q)
    np.testing.assert_array_equal(vec(df, "q")[:, lock], [[m.locked[j] for j in lock]] * NODES)
    assert np.isnan(vec(df, "p")[:, lock]).all() and np.isnan(vec(df, "Q")[:, lock]).all()
    assert list(log.topics["/solver/nodes"].columns) == [
        "t", *(f"{f}_{j}" for f in ("q", "p", "Q") for j in range(1, 7))]


def test_round_trip_of_the_method_nodes(table1, tmp_path):
    r = guess_result(table1)
    log = read(write_log(tmp_path / "run.mcap", table1, r))
    m, n = table1.model, table1.n
    st, tq = log.topics["/biped/state"], log.topics["/biped/torque"]
    act = list(m.active)
    lock = [j for j in range(6) if j not in act]
    np.testing.assert_allclose(st["t"], r.solution.t, rtol=0, atol=1e-15)
    q = vec(st, "q")
    np.testing.assert_allclose(q[:, act], r.solution.x[:, :n], rtol=0, atol=0)
    np.testing.assert_allclose(q[:, lock], [[m.locked[j] for j in lock]] * NODES, atol=0)
    # Locked joints do not move; at the active joints the momenta M(q) dq are the state's
    # conjugate momenta p = S'M S dqa (eq. 5).
    np.testing.assert_array_equal(vec(st, "dq")[:, lock], 0.0)
    np.testing.assert_allclose(vec(st, "p")[:, act], r.solution.x[:, n:], rtol=1e-10, atol=1e-10)
    tau = vec(tq, "tau")
    np.testing.assert_allclose(tau[:, act], r.solution.Q, rtol=0, atol=0)
    # A locked joint carries its holding torque: with those six torques the free chain's
    # forward dynamics (eq. 4) keeps the locked accelerations at zero and reproduces the
    # reduced model's active accelerations.
    full = m.full
    for k in (0, NODES // 2, NODES - 1):
        x, Q = r.solution.x[k], r.solution.Q[k]
        dqa = np.array(m.velocity(x)).ravel()
        ddqa = np.array(m.forward_dynamics(x[:n], dqa, Q)).ravel()
        dq6 = vec(st, "dq")[k]
        ddq6 = np.linalg.solve(np.array(full.mass_matrix(q[k])),
                               tau[k] - np.array(full.bias(q[k], dq6)).ravel())
        np.testing.assert_allclose(ddq6[lock], 0.0, atol=1e-8)
        np.testing.assert_allclose(ddq6[act], ddqa, rtol=1e-8, atol=1e-8)
    c = log.topics["/biped/contact"]
    NA, NB, FX = m.contact_state(r.solution.x[3], r.solution.Q[3])
    assert (c["N_A"][3], c["N_B"][3], c["F_X"][3]) == pytest.approx(
        (float(NA), float(NB), float(FX)), rel=1e-12)
    np.testing.assert_array_equal(vec(log.topics["/biped/costate"], "w", 2 * n), r.costate.w)
    it = log.topics["/solver/iteration"]
    assert list(it["iter"]) == [0, 1] and math.isnan(it["inf_du"][0]) and it["inf_du"][1] == 0.2
    assert log.topics["/evaluator/resim"].empty
    run = log.run
    assert (run["scenario"], run["method"], run["formulation"], run["scheme"], run["N"]) == (
        "table1", "guess", "hard", "trapezoidal", NODES - 1)
    assert (run["success"], run["status"], run["iterations"], run["solve_s"]) == (
        True, "converged", 1, 1.25)
    assert run["motion_source"] == "nodes" and run["energy_J"] is None
    for key in ("gaitbench_version", "git_commit", "casadi_version", "ipopt_version",
                "cvxpy_version", "osqp_version", "clarabel_version", "numpy_version",
                "scipy_version", "pandas_version", "cpu", "schema_version"):
        assert key in run
    assert log.metadata["scenario"] == plain(table1.scenario.to_dict())
    source = Path(table1.scenario.source)
    assert log.attachments == {source.name: source.read_bytes()}


def test_round_trip_of_the_evaluator_verdict(evaluated):
    r, path = evaluated
    log = read(path)
    fine, ev = r.evaluation.fine, r.evaluation
    st = log.topics["/biped/state"]
    assert len(st) == len(fine["t"])
    for topic, name in (("/biped/state", "q"), ("/biped/state", "dq"), ("/biped/state", "p"),
                        ("/biped/torque", "tau")):
        np.testing.assert_array_equal(vec(log.topics[topic], name), fine[name])
    for name in ("N_A", "N_B", "F_X"):
        np.testing.assert_array_equal(log.topics["/biped/contact"][name], fine[name])
    rs = log.topics["/evaluator/resim"]
    np.testing.assert_array_equal(vec(rs, "q"), np.where(np.isfinite(ev.resim["q"]),
                                                          ev.resim["q"], np.nan))
    run = log.run
    assert run["motion_source"] == "evaluator"
    assert (run["energy_J"], run["cost"], run["max_violation"], run["dyn_consistency"]) == (
        ev.energy_J, ev.cost, ev.max_violation, ev.dyn_consistency)
    assert log.metadata["evaluation"]["violations"] == ev.violations
    assert log.duration == pytest.approx(r.solution.t[-1])


@pytest.mark.slow
def test_round_trip_of_a_real_solve(tmp_path):
    from gaitbench.methods import registry, solve

    if "collocation" not in registry.available():
        pytest.skip("the collocation method is not registered yet")
    from gaitbench.methods.collocation.options import CollocationOptions

    problem = paper_problem("table1")
    r = solve(problem, "collocation", CollocationOptions(scheme="trapezoidal", N=20))
    log = read(write_log(tmp_path, problem, r))
    assert log.run["status"] == r.status and log.run["success"] == r.success
    assert log.run["N"] == 20 and log.run["scheme"] == "trapezoidal"
    assert len(log.topics["/solver/iteration"]) == len(r.history)
    if r.evaluation is not None:
        assert log.run["energy_J"] == r.evaluation.energy_J
        np.testing.assert_array_equal(vec(log.topics["/biped/torque"], "tau"),
                                      r.evaluation.fine["tau"])


class _JsonDecoderFactory(DecoderFactory):
    """The smallest decoder a plain mcap user would write: JSON bytes -> dict."""

    def decoder_for(self, message_encoding, schema):
        return (lambda data: json.loads(data)) if message_encoding == "json" else None


def test_plain_mcap_reader_sees_topics_metadata_and_statistics(evaluated):
    r, path = evaluated
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[_JsonDecoderFactory()])
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == set(TOPICS)
        for topic, ch in topics.items():
            sch = summary.schemas[ch.schema_id]
            assert (sch.name, sch.encoding, ch.message_encoding) == (
                TOPICS[topic], "jsonschema", "json")
        counts = {summary.channels[c].topic: k
                  for c, k in summary.statistics.channel_message_counts.items()}
        K = len(r.evaluation.fine["t"])
        assert counts["/biped/state"] == counts["/biped/contact"] == K
        assert summary.statistics.message_count == sum(counts.values())
        assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {
            "zstd"}
        last_t = {}
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if "t" in decoded:
                assert message.log_time == round(decoded["t"] * 1e9)
                last_t[channel.topic] = decoded["t"]
        assert last_t["/biped/state"] == pytest.approx(r.solution.t[-1])
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert json.loads(meta["run"]["scenario"]) == "obstacle"
        assert json.loads(meta["run"]["schema_version"]) == 1
        assert [a.name for a in reader.iter_attachments()] == ["obstacle.toml"]


def test_every_message_validates_against_our_schema_copies(evaluated, obstacle):
    _, path = evaluated
    validators = {t: jsonschema.Draft202012Validator(schema(s, nullable=s.startswith("gaitbench")))
                  for t, s in TOPICS.items()}
    seen = dict.fromkeys(TOPICS, 0)
    scene = tf = None
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
            msg = json.loads(message.data)
            validators[channel.topic].validate(msg)
            seen[channel.topic] += 1
            if channel.topic == "/biped/scene" and message.log_time > 0 and scene is None:
                scene = msg
            if channel.topic == "/tf" and message.log_time > 0 and tf is None:
                tf = msg
    assert all(seen[t] > 0 for t in TOPICS), seen
    assert seen["/biped/scene"] == seen["/tf"] > 0
    # The scene draws the ground, the obstacle curve phi (eq. 24), the biped and two arrows.
    ents = {e["id"]: e for e in scene["entities"]}
    ground = ents["ground"]["lines"]
    assert len(ground) == 2 and {p["z"] for p in ground[0]["points"]} == {0.0}
    curve = ground[1]["points"]
    assert max(p["z"] for p in curve) == pytest.approx(obstacle.scenario.obstacle_height, rel=1e-3)
    assert len(ents["contact_forces"]["arrows"]) == 2
    # /tf: frame link<i> sits at joint O_i, turned so that its x axis is the paper's X_i.
    joints = [p for p in ents["biped"]["lines"][1]["points"]] + \
        ents["biped"]["lines"][2]["points"][1:]
    for i, tr in enumerate(tf["transforms"]):
        tv, rot = tr["translation"], tr["rotation"]
        assert (tv["x"], tv["z"]) == pytest.approx((joints[i]["x"], joints[i]["z"]), abs=1e-12)
        x, y, z, w = rot["x"], rot["y"], rot["z"], rot["w"]
        assert x * x + y * y + z * z + w * w == pytest.approx(1.0)
        axis = (1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w))
        nxt = joints[i + 1] if i < 5 else None
        if nxt is not None and (nxt["x"], nxt["z"]) != (tv["x"], tv["z"]):
            d = np.array([nxt["x"] - tv["x"], nxt["z"] - tv["z"]])
            assert (axis[0], axis[2]) == pytest.approx(tuple(d / np.linalg.norm(d)), abs=1e-9)
            assert axis[1] == pytest.approx(0.0, abs=1e-12)


FOXGLOVE_SCALARS = {"boolean", "string", "number", "integer"}


def _foxglove_parses(node: dict, where: str):
    """The rules of Foxglove's JSON-schema reader (studio, mcap-support parseJsonSchema):
    objects list their properties; each property is a oneOf of numeric consts or has one
    type name; array items have one type name; nested objects follow the same rules."""
    assert node.get("type") == "object" and isinstance(node.get("properties"), dict), where
    for key, prop in node["properties"].items():
        path = f"{where}.{key}"
        if "oneOf" in prop:
            assert all(isinstance(alt.get("const"), int) for alt in prop["oneOf"]), path
            continue
        kind = prop.get("type")
        assert kind in FOXGLOVE_SCALARS | {"object", "array"}, f"{path}: type {kind!r}"
        if kind == "object":
            _foxglove_parses(prop, path)
        elif kind == "array":
            item = prop.get("items", {})
            assert item.get("type") in FOXGLOVE_SCALARS | {"object"}, f"{path}[]: {item}"
            if item["type"] == "object":
                _foxglove_parses(item, path + "[]")


@pytest.mark.parametrize("name", sorted(set(TOPICS.values())))
def test_every_schema_is_one_foxglove_can_read(name):
    s = schema(name)
    jsonschema.Draft202012Validator.check_schema(s)
    assert s["title"] == name
    _foxglove_parses(s, name)


def test_a_failed_solve_still_leaves_a_complete_readable_file(table1, tmp_path):
    r = SolveResult(scenario="table1", method="guess", success=False, status="error",
                    message="RuntimeError: the NLP could not be built", options={"N": 30})
    path = write_log(tmp_path, table1, r)
    assert path.parent == tmp_path and path.suffix == ".mcap"
    log = read(path)
    assert (log.run["success"], log.run["status"], log.run["message"]) == (
        False, "error", "RuntimeError: the NLP could not be built")
    assert log.run["energy_J"] is None and log.run["N"] == 30
    assert set(log.topics) == set(TOPICS) and all(df.empty for df in log.topics.values())
    assert {"t", "q_1", "q_6", "p_6"} <= set(log.topics["/biped/state"].columns)
    assert log.metadata["scenario"]["name"] == "table1"
    assert list(tmp_path.iterdir()) == [path]


def test_non_finite_numbers_are_written_as_null(table1, tmp_path):
    r = guess_result(table1, stats={"iterations": 3, "solve_s": math.inf})
    x = r.solution.x.copy()
    x[4, 0] = math.nan
    r = replace(r, solution=replace(r.solution, x=x))
    path = write_log(tmp_path / "nan.mcap", table1, r)
    with open(path, "rb") as f:
        reader = make_reader(f)
        raw = [json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/biped/state"])]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert raw[4]["q"][0] is None and raw[3]["q"][0] is not None
    jsonschema.validate(raw[4], schema("gaitbench.BipedState", nullable=True))
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(raw[4], schema("gaitbench.BipedState"))
    assert meta["run"]["solve_s"] == "null"
    log = read(path)
    assert math.isnan(log.topics["/biped/state"]["q_1"][4])


def test_truncated_not_mcap_and_unknown_version_are_clear_errors(table1, tmp_path):
    good = write_log(tmp_path / "good.mcap", table1, guess_result(table1))
    cut = tmp_path / "cut.mcap"
    data = good.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogError, match="cut.mcap.*truncated"):
        read(cut)
    text = tmp_path / "notes.mcap"
    text.write_text("just text\n")
    with pytest.raises(LogError, match="notes.mcap.*not an MCAP file"):
        read(text)
    future = write_log(tmp_path / "future.mcap", table1, guess_result(table1),
                       extra_metadata={"schema_version": 99})
    with pytest.raises(LogError, match="future.mcap.*unknown log schema version 99"):
        read(future)
    with pytest.raises(GaitbenchError, match="missing.mcap"):
        read(tmp_path / "missing.mcap")


def test_check_finds_a_chunk_damaged_in_the_middle(table1, tmp_path):
    """The quick check a resumed suite makes of each finished log passed a chunk garbled in
    the middle, which ``read`` (plot, features) then refused on every later command (crash
    audit, 2026-12-21)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    from gaitbench.logs import check

    good = write_log(tmp_path / "good.mcap", table1, guess_result(table1))
    check(good)
    data = bytearray(good.read_bytes())
    with open(good, "rb") as stream:  # the first chunk's data, wherever the writer put it
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records
                  if isinstance(r, Chunk)]
    assert chunks and chunks[0].compression in ("zstd", "lz4", "")
    where = data.find(chunks[0].data) + len(chunks[0].data) // 2
    for junk in (b"JUNKJUNKJUNKJUNK", bytes(16)):
        bad = tmp_path / "bad.mcap"
        bad.write_bytes(bytes(data[:where]) + junk + bytes(data[where + len(junk):]))
        with pytest.raises(LogError, match="bad.mcap.*corrupt"):
            check(bad)
        with pytest.raises(LogError, match="bad.mcap"):
            read(bad)


def test_a_writer_that_fails_leaves_no_file(table1, tmp_path, monkeypatch):
    import gaitbench.logs.writer as writer

    def broken(*args, **kw):
        raise RuntimeError("disk full")

    monkeypatch.setattr(writer, "_attachment", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_log(tmp_path / "run.mcap", table1, guess_result(table1))
    assert list(tmp_path.iterdir()) == []


def _write_in_child(args):
    folder, method = args
    problem = paper_problem("table1")
    return str(write_log(folder, problem, guess_result(problem, 41, method=method)))


def test_two_concurrent_writers_both_leave_complete_files(tmp_path):
    ctx = multiprocessing.get_context("fork")
    jobs = [(tmp_path, "first"), (tmp_path, "second"), (tmp_path / "same.mcap", "first"),
            (tmp_path / "same.mcap", "second")]
    with ctx.Pool(2) as pool:
        paths = pool.map(_write_in_child, jobs)
    assert len(set(paths)) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        {Path(p).name for p in paths})
    for p in paths:
        log = read(p)
        assert len(log.topics["/biped/state"]) == 41
    assert read(paths[0]).run["method"] == "first" and read(paths[1]).run["method"] == "second"
    assert read(tmp_path / "same.mcap").run["method"] in ("first", "second")


def test_a_motion_that_cannot_be_completed_still_gives_a_file(table1, tmp_path):
    """Nodes of the wrong width (a method bug) cannot be turned into q, dq, ...: the file
    keeps status, metadata and solver history and says why the motion is missing."""
    r = guess_result(table1)
    bad = Solution(r.solution.t, r.solution.x[:, :3], r.solution.Q, r.solution.torque)
    log = read(write_log(tmp_path / "bad.mcap", table1, replace(r, solution=bad)))
    assert log.run["log_note"].startswith("motion not recorded:")
    assert log.topics["/biped/state"].empty and len(log.topics["/solver/iteration"]) == 2
    assert log.run["status"] == "converged"


def _numbers(node: dict, where: str):
    """(path, property) of every number-valued property of a schema (arrays by items)."""
    for key, prop in node.get("properties", {}).items():
        kind = prop.get("type")
        if kind == "array":
            kind = prop.get("items", {}).get("type")
        if kind in ("number", "integer"):
            yield f"{where}.{key}", prop


@pytest.mark.parametrize("name", sorted(s for s in set(TOPICS.values()) if "gaitbench" in s))
def test_gaitbench_schemas_say_how_null_is_written_and_give_every_unit(name):
    s = schema(name)
    # The writer writes non-finite numbers as null (test_non_finite_numbers_are_written_as_null);
    # the description says so, why the types stay single names, and what to validate with.
    assert "null" in s["description"] and "nullable=True" in s["description"]
    assert "Foxglove" in s["description"]
    assert plain([math.nan, math.inf, 1.0]) == [None, None, 1.0]
    loose = schema(name, nullable=True)
    for path, prop in _numbers(s, name):
        assert prop.get("unit"), f"{path}: no unit"
        assert prop.get("description"), f"{path}: no description"
    for key, strict in s["properties"].items():
        nullable = loose["properties"][key]
        if strict["type"] == "array":
            strict, nullable = strict["items"], nullable["items"]
        if strict["type"] == "number":
            assert nullable["type"] == ["number", "null"], key


class _Square:
    """r(y) = y^2 - 2: a shooting problem for the PMP method's own iterations."""

    def residual(self, y, par):
        return y * y - 2.0, np.diag(2.0 * y)


def _histories(table1):
    """The history rows the three methods write (short real runs; PMP's Newton,
    Levenberg-Marquardt and path following on a small system, a full PMP solve takes ~17 s
    on the loaded 2-core machine)."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation.options import CollocationOptions
    from gaitbench.methods.pmp.embedding import follow_path
    from gaitbench.methods.pmp.shooting import levenberg_marquardt, newton
    from gaitbench.methods.scp.options import SCPOptions

    out = {}
    res = solve(table1, "collocation", CollocationOptions(N=10, max_iter=3), evaluate=False)
    out["collocation"] = res.history
    res = solve(table1, "scp", SCPOptions(N=20, max_iter=3), evaluate=False)
    out["scp"] = res.history
    pmp: list[dict] = []
    y0 = np.array([1.0, 3.0])
    newton(_Square(), y0, [0.1], 1e-12, 20, 1e-8, pmp, "target eps=0.1")
    levenberg_marquardt(_Square(), y0, [0.0], 1e-12, 20, pmp, "target eps=0")
    r0 = _Square().residual(y0, None)[0]

    def H(v):
        r, J = _Square().residual(v[:2], None)
        return r - (1.0 - v[2]) * r0, np.hstack([J, r0[:, None]])

    follow_path(H, np.concatenate([y0, [0.0]]), pmp, "embedding", 0.1)
    out["pmp"] = pmp
    return out


def test_solver_iteration_schema_declares_every_field_the_methods_write(table1, tmp_path):
    s = schema("gaitbench.SolverIteration")
    props = s["properties"]
    assert s["additionalProperties"]  # other fields still pass
    validator = jsonschema.Draft202012Validator(schema("gaitbench.SolverIteration",
                                                       nullable=True))
    for method, history in _histories(table1).items():
        assert history, method
        keys = set().union(*history)
        assert keys <= set(props), f"{method}: undeclared {sorted(keys - set(props))}"
        for key in keys:
            assert props[key]["description"], key
            if props[key]["type"] in ("number", "integer"):
                assert props[key]["unit"], key
        label = {"collocation": "collocation", "pmp": "PMP", "scp": "SCP"}[method]
        for key in keys - {"iter"}:
            assert label in props[key]["description"], (method, key)
        # Written as messages they validate, with their declared types (and null for
        # non-finite numbers, e.g. Clarabel's qp_eps None).
        result = guess_result(table1, history=history)
        path = write_log(tmp_path / f"{method}.mcap", table1, result)
        with open(path, "rb") as f:
            msgs = [json.loads(m.data) for _, _, m in
                    make_reader(f).iter_messages(topics=["/solver/iteration"])]
        assert len(msgs) == len(history)
        for msg in msgs:
            validator.validate(msg)


def test_an_installed_copy_is_labelled_with_a_checkout_only_when_it_holds_its_files(tmp_path):
    """``pip install .`` then ``git checkout`` of another commit without re-installing: the
    working directory's HEAD is not the code that runs, so it must not be logged as such
    (it was, before 2026-12-21). A checkout equal to the installed copy matches; one changed
    file or one file more does not."""
    from gaitbench.logs import provenance

    installed = Path(provenance.__file__).resolve().parent.parent
    root = tmp_path / "checkout"
    for sub in provenance._SUBPACKAGES:
        shutil.copytree(installed / sub, root / sub, ignore=shutil.ignore_patterns("__pycache__"))
    assert provenance.installed_copy_matches(root)
    changed = root / "problems" / "evaluator.py"
    changed.write_bytes(changed.read_bytes() + b"\n# another commit\n")
    assert not provenance.installed_copy_matches(root)
    changed.write_bytes((installed / "problems" / "evaluator.py").read_bytes())
    assert provenance.installed_copy_matches(root)
    (root / "methods" / "newer.py").write_text("x = 1\n")
    assert not provenance.installed_copy_matches(root)


def test_the_run_record_names_the_numerical_packages_that_computed_it(tmp_path):
    """numpy and scipy compute the evaluator's verdict (DOP853 re-simulation), pandas the
    tables: their versions are in the log as in the results row."""
    from gaitbench.logs.provenance import provenance

    run = provenance()
    for pkg in ("numpy", "scipy", "pandas"):
        assert run[f"{pkg}_version"] == importlib.metadata.version(pkg)


def test_a_log_without_a_commit_always_says_why(tmp_path, monkeypatch):
    """Run from outside any checkout, an installed copy logged git_commit_source '-' too,
    and the report said only 'commit unknown' (README walkthrough audit, 2026-12-21)."""
    from gaitbench.logs import provenance

    monkeypatch.setattr(provenance, "checkout", lambda: None)
    monkeypatch.chdir(tmp_path)  # no pyproject.toml here
    assert "outside a gaitbench checkout" in provenance._no_commit_reason()
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "gaitbench"\n')
    assert "differs from the working directory's checkout" in provenance._no_commit_reason()
    monkeypatch.setattr(provenance, "checkout", lambda: (tmp_path, "package"))
    assert "not a git repository" in provenance._no_commit_reason()


def test_check_finds_a_flipped_bit_in_the_summary_section(table1, tmp_path):
    """Channels, schemas and chunk indexes are in the summary section, outside the chunks:
    a bit flipped in a channel's message encoding passed the chunk CRCs and then failed
    every read (re-audit, 2026-12-21). The footer's summary CRC covers it."""
    from gaitbench.logs import check

    good = write_log(tmp_path / "good.mcap", table1, guess_result(table1))
    data = bytearray(good.read_bytes())
    at = data.rfind(b"json")  # the last channel record's message encoding, in the summary
    data[at] ^= 1
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(LogError, match="bad.mcap.*summary section fails its CRC"):
        check(bad)
    with pytest.raises(LogError, match="bad.mcap"):
        read(bad)
