"""The file layout every reader relies on: topics, their schemas, metadata record names.

Topics (log_time = motion time from the start of the swing, in ns, except
``/solver/iteration`` whose log_time is the message's index in ns; units and the meaning of
each field are in the schemas, ``schemas/<name>.json``, with a ``unit`` annotation per
number):

====================  ==========================  =========================================
topic                 schema                      fields
====================  ==========================  =========================================
/biped/state          gaitbench.BipedState        t (s), q (6, rad), dq (6, rad/s), p (6)
/biped/torque         gaitbench.BipedTorque       t, tau (6, N m; locked joint: holding
                                                  torque of its lock)
/biped/contact        gaitbench.BipedContact      t, N_A, N_B, F_X (N)
/biped/costate        gaitbench.Costate           t, w (2n: the scaled angles' then the
                                                  momenta's, active joints in order)
/solver/iteration     gaitbench.SolverIteration   iter, then the method's fields
/solver/nodes         gaitbench.SolverNode        t, q (6), p (6; null at a locked joint),
                                                  Q (6, N m; null at a locked joint): the
                                                  method's own nodes, which the fine grid
                                                  interpolates (torques: by the
                                                  ``interpolant`` record)
/evaluator/resim      gaitbench.Resim             t, q (6), dq (6)
/biped/scene          foxglove.SceneUpdate        the step drawn in 3D
/tf                   foxglove.FrameTransforms    world -> link1..link6
====================  ==========================  =========================================

Metadata records (MCAP metadata is string -> string; every value here is the JSON text of
the value, non-finite numbers as null): ``run``, ``scenario`` (every resolved parameter),
``options``, ``stats``, ``evaluation``, and in a log with a solution ``interpolant``: how
its torques between the /solver/nodes follow from them (``problems.interpolant``), one of

- kind 'piecewise-lagrange' (collocation): span (s), intervals N, local_nodes c_j,
  index (N rows of node numbers, the i-th /solver/nodes message in time order being node
  i): with h = span / N, k = min(max(floor(t / h), 0), N - 1) and s = t / h - k,
  Q(t) = sum_j l_j(s) Q[index[k][j]], l_j the Lagrange basis of the c_j;
- kind 'linear' (SCP, a solution read back): numpy.interp through the nodes;
- kind 'costate-law' (PMP): node times t, scaled costates w and their rates dw (K x 2n),
  scale (xi_i nu_i), torque_max, eps: Q_i(t) = torque_max_i Sat_eps(w_{n+i}(t) /
  scale_i) of eq. (39), w(t) the cubic Hermite spline of (t, w, dw);
- kind 'method': a method's own closure, named by ``interpolation``; not rebuildable
  from the log (PMP logs written before the costate law was recorded, 2026-12-25);

each with a ``definition`` in words (logs written before 2026-12-25 have no such record).
Attachment: the scenario file as it was read.
"""

TOPICS: dict[str, str] = {
    "/biped/state": "gaitbench.BipedState",
    "/biped/torque": "gaitbench.BipedTorque",
    "/biped/contact": "gaitbench.BipedContact",
    "/biped/costate": "gaitbench.Costate",
    "/solver/iteration": "gaitbench.SolverIteration",
    "/solver/nodes": "gaitbench.SolverNode",
    "/evaluator/resim": "gaitbench.Resim",
    "/biped/scene": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
}
"""Topic -> schema name (file ``schemas/<name>.json``)."""

FOXGLOVE_TOPICS = ("/biped/scene", "/tf")
"""Topics with nested Foxglove messages (not flattened into columns by ``read``)."""

RECORDS = ("run", "scenario", "options", "stats", "evaluation", "interpolant")
"""Metadata record names, in the order they are written (``interpolant`` only where the
result has a solution)."""

RUN_FIELDS = (
    "schema_version", "scenario", "method", "formulation", "scheme", "N", "status", "success",
    "message", "energy_J", "cost", "max_violation", "dyn_consistency", "setup_s", "solve_s",
    "iterations", "motion_source", "interpolation", "active_joints", "locked_joints",
    "gaitbench_version", "git_commit", "git_commit_source", "python_version", "casadi_version",
    "ipopt_version",
    "cvxpy_version", "osqp_version", "clarabel_version", "mcap_version", "numpy_version",
    "scipy_version", "pandas_version", "cpu", "cpu_count", "platform",
    "written_at", "log_note",
)
"""Keys of the ``run`` record (extra metadata given to ``write_log`` adds more)."""

MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
PROFILE = ""
"""MCAP header profile: none of the well-known ones (ros1, ros2) applies."""
