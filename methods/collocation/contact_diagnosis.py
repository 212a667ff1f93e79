"""Why collocation 'hard' found no contact-feasible motion on Tables III and IV when O of
eqs. (16)-(17) was read as the ground point under the stance ankle: which of our
boundary-data choices made them infeasible (a diagnosis for the notes, not a scenario
change).

    python -m gaitbench.methods.collocation.contact_diagnosis
        [--groups base q1 q2 q3 q4 q5 fine warm walk ends] [--only LABEL-SUBSTRING ...]
        [--origin stance_ankle | stance_toe]

Every figure below was measured under that earlier reading of O, which the variants still
use by default (``ORIGIN``); the scenario files now read O as the stance toe B
(docs/choices.md), under which Table III solves and Table IV still does not
(docs/results.md). ``--origin stance_toe`` builds the same variants on the new reading.

Every line is one hard Hermite-Simpson N = 100 solve (torque box |Q_i| <= 150 N m, N_A >= 0,
N_B >= 0 as hard path constraints, the default homotopy start) of a variant of a paper
scenario built with ``dataclasses.replace``; the scenario files are not changed. Columns:
q1 ends (deg) and the hip travel (m) the variant gets, the swing leg's reach margins at
toe-off / heel-touch (mm; negative: no end posture, no solve), IPOPT's status (and the
smallest contact relaxation s the homotopy solved), iterations, wall time, and for a
success the common evaluator's energy E, largest violation and smallest normal forces.

Variants (groups):

- base: the scenarios as they are.
- q1: Table IV with the swing ankle locked (active joints 1, 3, 4, 5; q6 = beta = 0; the
  end states are those of Table IV, whose q6 ends are 0 with zero rates), as is and with
  q1 shifted by -1 deg.
- q2: Table III with the heel-down toe-off knee (knee = counter, flexed), with its own
  q5 <= 0 bound (the heel-down toe-off posture has q5 = -3.4 deg, inside it) and with the
  other scenarios' [-120, 20] deg.
- q3: Tables III and IV with both q1 ends shifted by the same delta (deg; the q1 travel is
  kept, the hip travel changes by < 3 mm), and with the hip travel v-bar T scaled by 0.9
  and 1.1 (the hip-travel rule of problems/problem.py::stance_angles places it).
- q4: Tables I and V under shifts, for contrast.
- q5: Table II and the obstacle (the same end data) under shifts, for contrast.
- fine: Table IV at -0.75 / -0.25 deg, Table I at -0.25 / +0.25 deg.
- q6 (not in the default groups): Table IV with other swing-ankle end angles q6^i -> q6^f
  (deg; the scenario's are 0 -> 0, a CHOICE the paper does not state), ``Q6_ENDS``; the
  hip-travel rule re-places q1 for each.
- beta (not in the default groups): Tables I, II and V with the locked swing-ankle angle
  beta (both ends, the whole swing; the scenarios' 0 is a CHOICE) set to each of
  ``BETAS`` deg.
- q6walk (not in the default groups; ~3 min): Table IV's toe-off q6^i walked from +10 deg
  towards 0, each solve from the last (``q6_walk_lines``).
- walk (not in the default groups; ~10 min): Table IV's q1 shift walked from -1.0 deg
  towards 0 in 0.1 deg steps, each solve started from the last success (multipliers
  carried), with the evaluator's fine-grid verdict; it stops after two failures in a row.
- ends (no solve, seconds): at the fixed toe-off and heel-touch states of every paper
  scenario, the largest min(N_A, N_B) that a torque in the box can give (the normal forces
  are affine in Q at a given state: a linear program).
- warm: a failed case re-solved from the solution of a neighbouring variant that solved
  (the default 'auto' start: warm direct solve on the same NLP, else the homotopy from it;
  the iterations leave out a failed warm direct attempt before the homotopy, the wall time
  of the second solve includes it).

The shifts asked for (+-2, +-4 deg) mostly have no end posture: the hip-travel rule leaves
the nearly straight swing leg 4-13 mm of reach at both ends, so q1 can move only by
[-0.5, +0.75] deg (Table I), [-0.5, +1.25] (III, and +1.0 already puts the heel-touch knee
at q5 = +2.1 deg, outside III's q5 <= 0), [-1.5, +2.5] (IV), [-1.25, +2.0] (V) (0.25 deg
scan); the in-window shifts +-0.25 .. +-1 were added.

Measured 2026-12-15, commits 97c93ac / eff0dc9 (the lead's commits in between touch no
solver code), the shared 2-core machine at load average 0.0-2.0 over the runs (the lead's
jobs running at times: wall times are from a loaded machine). viol: the evaluator's
largest violation on its fine grid (N for contact) and its family; at the method's nodes
every success is <= 1e-6. "fail" statuses are IPOPT's local verdicts after the homotopy
(s: the smallest contact relaxation solved, inf: none), not proofs of infeasibility (see
'warm').

    variant                 q1 ends deg   reach mm   status (s)           it  wall s      E J  viol
    table1 as is            106.17 79.37   4.2  4.2  ok                    26    0.8    50.4  3e-12
    table3 as is            102.28 82.79   4.5  4.5  Infeasible (0.093)  3248   97.4
    table4 as is            106.91 77.91  13.1 13.1  Infeasible (0.075)  4079  209.2
    table5 as is            101.10 78.08   9.8  9.8  ok                   115    4.2    99.8  1.6 B
    q1 table4 ankle locked  106.91 77.91  13.1 13.1  Infeasible (0.316)  2007   48.8
    q1 t4 locked -1.0       105.91 76.91   5.2 18.0  Infeasible (0.032)  2718   96.3
    q2 t3 heel-down q5<=0   102.28 82.79   4.5  4.5  Infeasible (inf)    1369   28.6
    q2 t3 heel-down q5<=20  102.28 82.79   4.5  4.5  ok                    63    2.4   134.3  2.7 B
    q3 table3 -4, -2, -1    toe-off out of reach (margins -21.0, -8.3, -1.9 mm)
    q3 table3 -0.5          101.78 82.29   1.3  6.2  Infeasible (0.56)   3640   84.4
    q3 table3 +0.5          102.78 83.29   7.8  2.8  Infeasible (0.056)  3712   80.3
    q3 table3 +1            heel-touch q5 = +2.09 deg, outside q5 <= 0
    q3 table3 +2, +4        heel-touch out of reach (-2.3, -8.9 mm)
    q3 table3 travel x0.9   heel-touch q5 = +5.70 deg, outside q5 <= 0 (reach 0.1 mm)
    q3 table3 travel x1.1   102.96 81.51   9.0  9.0  Infeasible (0.56)   2112   42.8
    q3 table4 -4, -2        toe-off out of reach (-17.9, -2.5 mm)
    q3 table4 -1.0          105.91 76.91   5.2 18.0  ok                   338    6.5   143.9  1.0 A
    fine table4 -0.75       106.16 77.16   7.2 16.8  ok                   682   13.2   270.3  6.5 A
    q3 table4 -0.5          106.41 77.41   9.1 15.5  ok                   589   11.7   638.1   28 A
    fine table4 -0.25       106.66 77.66  11.1 14.3  Infeasible (0.056)  2848  128.1
    q3 table4 +0.5          107.41 78.41  17.0 10.6  MaxIter (0.316)     3184  182.0
    q3 table4 +1.0          107.91 78.91  20.9  8.2  MaxIter (0.316)     3794  179.7
    q3 table4 +2.0          108.91 79.91  28.9  3.3  MaxIter (0.316)     3945  145.9
    q3 table4 +4            heel-touch out of reach (-6.4 mm)
    q3 table4 travel x0.9   105.77 79.73   4.2  4.2  ok                    75    1.4   477.5  2.2 B
    q3 table4 travel x1.1   108.05 76.09  22.1 22.1  MaxIter (inf)       3000   93.1
    q4 table1 -2, +2        out of reach (toe-off -11.5, heel-touch -5.7 mm)
    q4 table1 -0.5          105.67 78.87   0.3  6.7  Infeasible (inf)     980   18.0
    fine table1 -0.25       105.92 79.12   2.2  5.5  ok                    75    1.1   103.0  3.0 A
    fine table1 +0.25       106.42 79.62   6.2  3.0  ok                    66    1.1    52.3 7e-3 B
    q4 table1 +0.5          106.67 79.87   8.2  1.7  Infeasible (0.056)  2737   71.3
    q4 table5 -2            toe-off out of reach (-5.7 mm)
    q4 table5 -0.5          100.60 77.58   5.9 12.2  ok                   115    3.0    83.5  0.3 B
    q4 table5 +0.5          101.60 78.58  13.7  7.3  Infeasible (0.0075) 3729  348.0
    q4 table5 +2.0          103.10 80.08  25.5  0.1  Infeasible (inf)    1980   61.5
    q5 table2 -0.50         110.09 74.75   1.0  9.1  ok                   103    1.2   444.4  0.9 A
    q5 table2 -0.25         110.34 75.00   3.4  7.4  ok                   113    2.5   168.9  4.1 A
    q5 table2 +0.00         110.59 75.25   5.8  5.8  ok                    57    0.9    93.7  0.5 B
    q5 table2 +0.25         110.84 75.50   8.1  4.1  ok                   148    3.0   166.7  1.7 A
    q5 table2 +0.50         111.09 75.75  10.5  2.4  Infeasible (0.316)  3027   69.6
    q5 table2 +1.00         heel-touch out of reach (-0.9 mm)
    q5 obstacle -0.50       110.09 74.75   1.0  9.1  ok                    59    1.1   714.9  2.0 A
    q5 obstacle -0.25       110.34 75.00   3.4  7.4  ok                    85    1.5   136.3  0 *
    q5 obstacle +0.00       110.59 75.25   5.8  5.8  ok                    82    1.0   107.8  0.3 B
    q5 obstacle +0.25       110.84 75.50   8.1  4.1  ok                   226    3.7   287.9  1.3 A
    q5 obstacle +0.50       111.09 75.75  10.5  2.4  Infeasible (inf)    1377   24.4
    q5 obstacle +1.00       heel-touch out of reach (-0.9 mm)
    warm t4 as is <- -1.0                            MaxIter (0.075)     4723  271.1
    warm t4 as is <- -0.5                            MaxIter (0.075)     4680  293.0
    warm t4 -0.5 <- -1.0                             ok                   165    6.2   638.1   28 A
    warm t1 -0.5 <- as is                            Infeasible (inf)    1978  108.2
    warm t1 +0.5 <- as is                            ok                   217    8.3   243.4  0.1 B
    warm t3 as is <- heel-down q5<=20                MaxIter (inf)       2000   48.6

viol: N, contact_A (A) or contact_B (B), on the evaluator's fine grid. Peak |Q| (N m) per
active joint of the successes: table1 32 26 17 30; table5 92 63 90 79 107; t3 heel-down
65 124 84 98; t4 -1.0 88 107 118 68 9; -0.75 97 150 151 108 11; -0.5 145 151 152 139 90;
travel x0.9 114 122 151 151 77; t1 -0.25 37 99 151 22; +0.25 52 40 49 51; warm t1 +0.5
70 150 150 150; t5 -0.5 97 50 92 56 62. warm t3 <- heel-down: a different NLP (q5 bound),
so the homotopy from the re-sampled heel-down motion; it solved no s (inf).

(* no contact violation; the largest, clearance, 6e-6 m.) Group q5 was measured later
(2026-12-15 14:38-14:45 UTC, commit 0fa862d plus this group, load under 1, this module
only; two runs, the same iterations and energies, wall times within 40 %; the +0.00 lines
from the second). On the fine grid the evaluator finds Table II's -0.5, -0.25 and +0.25 deg
motions and the obstacle's -0.5 deg motion infeasible, not by contact but by the torque
box: 0.12-0.43 % over Q_max between nodes, where the torques switch at the box (peak |Q|
131 150 150 80 at Table II -0.5 deg); the obstacle's -0.25 and +0.25 deg motions are
feasible. Table II's -0.25 deg optimum (J = 0.2594) is a worse local optimum than a motion
that is feasible for it: the obstacle's -0.25 deg optimum (J = 0.1369) meets every
constraint of Table II as well.

The heel-down Table III motion (q5 <= 20) uses the knee bound: q5 reaches +20.0 deg at
t = 0.08 s (a counter-flexion), which q5 <= 0 forbids. End rates of the swing hip and knee
follow from dq1 through the swing leg's 2x2 velocity Jacobian, near-singular with the leg
nearly straight: Table I dq4, dq5 at toe-off 7.6, -15.6 rad/s as is, 33.9, -62.7 at -0.5 deg
(0.3 mm of reach); Table IV 4.0, -9.2 as is, 6.9, -14.5 at -1 deg; Table V at heel-touch
2.4, -6.8 as is, 49.5, -92.3 at +2 deg (0.1 mm).

Conclusion. Table III: the heel-up toe-off knee (the paper's own datum) with the q5 <= 0
bound is what fails: the same data with the heel-down knee solves at 150 N m (E = 134 J)
once the knee may counter-flex to 20 deg (it fails with q5 <= 0), and no q1 placement
that has end postures (-0.5, +0.5 deg, travel x1.1) solves with the heel up. Table IV:
not the extra dof (the locked ankle fails too, as is and at -1 deg); it is our q1
placement: the equal-reach rule puts q1 just outside a narrow window that solves. Both
ends shifted by -1.0 / -0.75 / -0.5 deg give E = 144 / 270 / 638 J, -0.25 and 0 (and
+0.5 .. +2) fail, travel x0.9 solves at 478 J; the as-is data also fail when started from
either solved neighbour (warm). Tables I, II, V and the obstacle are as sensitive: Table I
solves at -0.25 / 0 / +0.25 deg (E = 103 / 50 / 52 J) and fails cold at -0.5 and +0.5
(+0.5 solves from the as-is motion, E = 243 J); Table II solves at -0.5 / -0.25 / 0 /
+0.25 deg (E = 444 / 169 / 94 / 167 J) and fails at +0.5, the obstacle likewise (E = 715 /
136 / 108 / 288 J); Table V solves at -0.5 / 0 and fails at +0.5, +2. Of the placements
measured, our rule's gives the lowest E on Tables I, II and the obstacle, not on Table V
(-0.5 deg: 83.5 J against 99.8 J). So with hard
contact constraints, feasibility and E hinge on sub-degree q1 placement in every case:
the hip-travel rule leaves the swing leg 4-13 mm from straight at both ends, where the
swing hip and knee end rates that eq. (16)-(17) derive from dq1 change steeply with q1.
The torque box alone is not the explanation; the cold failures are IPOPT's local
verdicts, not proofs (one, Table I +0.5, solves from a neighbour).

Group q6, under the stance-toe reading (``--groups q6 --origin stance_toe``, 2026-12-15
18:24-18:34 UTC, commit e71850c, from the clearing neutral guess, load under 1): the
scenario's Table IV (q6 0 -> 0 deg) fails (docs/results.md); q6^i -> q6^f

    -10 -> 0   reach 24.3 mm  Infeasible_Problem_Detected (s 0.316, 3112 it, 59 s)
     +5 -> 0   reach 10.3 mm  ok, 449 it, E 169.2 J; fine grid: contact_B -2.2 N (within
                              the 8.6 N bound), min N_A -0.3 N; peak |Q| 110 100 150 65 22
    +10 -> 0   reach  4.9 mm  ok, 1030 it, E 49.7 J; fine grid feasible (2e-7), min N_A,
                              N_B 273.8, 4.5 N; peak |Q| 62 30 15 32 13
    +15 -> 0   reach -0.8 mm  no end posture
     0 -> -10  reach 10.5 mm  ok, 1257 it, E 159.4 J; fine grid contact_A -2.9 N
     0 -> +10  reach 19.1 mm  Infeasible_Problem_Detected (s 0.087, 5446 it, 192 s)

(q1 is re-placed by the hip-travel rule for each: 103.9 -> 74.95 deg at +10 against 102.4
-> 73.4 for the scenario.) So Table IV's failure hangs on the unstated swing-ankle end
angles: 10 deg more at toe-off (the foot 4.8 deg flatter, the swing knee at -5.3 deg
instead of the +6.2 deg counter-flexion) gives an easy motion, below the paper's 75 J.
The scenario is not changed: q6 = 0 was chosen before any of this was seen.

Group q6walk (``--groups q6walk --origin stance_toe``, 2026-12-15 18:42-18:45 UTC, commit
f54e0db, load about 1): J and E of the walk from q6^i = +10 deg towards 0:

    q6^i   10     9     8     7     6     5     4     3     2     1.75  (1.5, 1: max_iter)
    J    0.048 0.086 0.129 0.178 0.254 0.364 0.508 0.687 1.038 1.280
    E (J)  51.6  67.3  80.0  91.0 119.0 169.2 223.2 281.5 415.8 514.0

feasible on the fine grid from 10 to 6 deg; from 5 deg the torque box is exceeded between
nodes, from 2 deg contact too. The cost grows about 25-fold on the way to 1.75 deg and
the walk stops there: Table IV as posed (q6^i = 0) is at best an extreme motion, which is
consistent with it failing from every start and solving only with a 300 N m box at E =
1428 J (docs/results.md).

Group beta (``--groups beta --origin stance_toe``, 2026-12-15 18:56-18:58 UTC, commit
fdd2a05, load about 1; the scenarios have beta = 0, where hard HS N = 100 gives 58.6,
61.4, 143.4 J): E (J) with the locked swing ankle at beta = -5 / +5 / +10 deg:

    table1   87.2 /  52.2 / no end posture      (paper 70.6)
    table2   90.2 /  94.7 / Infeasible_Problem_Detected   (paper 121.5)
    table5  164.8 / 106.7 / 53.2                (paper 74)

every success within the evaluator's bounds on the fine grid (largest: contact 0.6 N on
Table V +5 deg). Over 15 deg of an angle the paper does not state, Table V's energy moves
by a factor of 3 and Table I's by 1.7, so a gap to the paper's energy smaller than that
says little; we keep beta = 0, chosen before this was seen.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from dataclasses import replace

from gaitbench.problems import Problem, paper_problem
from gaitbench.problems.boundary import reach_margin
from gaitbench.problems.errors import BoundaryError, ScenarioError
from gaitbench.problems.evaluator import evaluate
from gaitbench.problems.model import full_model
from gaitbench.problems.problem import end_data, hip_x, stance_angles

from .method import run
from .options import CollocationOptions
from .sensitivity import q1_shifted as shifted
from .sensitivity import with_beta

SHIFTS_III_IV = (-4.0, -2.0, -1.0, -0.5, 0.5, 1.0, 2.0, 4.0)
"""q1 shifts (deg) of group q3."""
SHIFTS_I_V = (-2.0, -0.5, 0.5, 2.0)
"""q1 shifts (deg) of group q4."""
SHIFTS_II = (-0.5, -0.25, 0.0, 0.25, 0.5, 1.0)
"""q1 shifts (deg) of group q5."""
TRAVEL_SCALES = (0.9, 1.1)
"""Hip-travel factors of group q3."""
BETAS = (-5.0, 5.0, 10.0)
"""Locked swing-ankle angles (deg) of group beta."""
Q6_ENDS = ((-10.0, 0.0), (5.0, 0.0), (10.0, 0.0), (15.0, 0.0), (0.0, -10.0), (0.0, 10.0))
"""Group q6: (toe-off, heel-touch) swing-ankle angles (deg) of the Table IV variants."""
OPTIONS = CollocationOptions(formulation="hard", scheme="hermite-simpson", N=100,
                             cold_direct_first=False)
"""Every solve of the diagnosis: hard, Hermite-Simpson, N = 100, the homotopy start it was
measured with."""
ORIGIN = "stance_ankle"
"""The reading of the origin O of eqs. (16)-(17) the variants are built on (``--origin``):
by default the earlier one, under which every figure of this docstring was measured; the
scenario files now read O as the stance toe (docs/choices.md)."""


def scenario(name: str):
    """The paper scenario ``name`` with O read as ``ORIGIN``."""
    return replace(paper_problem(name).scenario, origin=ORIGIN)


def heel_down(t3, knee_max_deg: float = 20.0):
    """Table III with the heel-down toe-off knee and the swing-knee bound
    [-120, knee_max_deg] deg (20: the other scenarios' bound)."""
    b = dict(t3.bounds)
    b[4] = (math.radians(-120.0), math.radians(knee_max_deg))
    return replace(t3, knee=("counter", "flexed"), bounds=b)


def variants(groups):
    """(label, scenario or exception) for the requested groups, in order."""
    out = []
    base = {n: scenario(n) for n in
            ("table1", "table3_heel_up", "table4_swing_ankle", "table5_flexed_knee")}
    t3, t4 = base["table3_heel_up"], base["table4_swing_ankle"]
    if "base" in groups:
        out += [(f"{n} as is", sc) for n, sc in base.items()]
    if "q1" in groups:
        locked = replace(t4, active=(0, 2, 3, 4), q6=(0.0, 0.0), dq6=(0.0, 0.0))
        out.append(("table4 ankle locked", locked))
        out.append(("table4 locked q1 -1.0 deg", shifted(locked, -1.0)))
    if "q2" in groups:
        out.append(("table3 heel-down knee", replace(t3, knee=("counter", "flexed"))))
        out.append(("table3 heel-down q5<=20", heel_down(t3)))
    if "q3" in groups:
        for name, sc in (("table3", t3), ("table4", t4)):
            out += [(f"{name} q1 {d:+.1f} deg", shifted(sc, d)) for d in SHIFTS_III_IV]
            for k in TRAVEL_SCALES:
                out.append((f"{name} travel x{k}", replace(sc, hip_speed=sc.hip_speed * k)))
    if "q4" in groups:
        for name, sc in (("table1", base["table1"]), ("table5", base["table5_flexed_knee"])):
            out += [(f"{name} q1 {d:+.1f} deg", shifted(sc, d)) for d in SHIFTS_I_V]
    if "q5" in groups:
        for name in ("table2", "obstacle"):
            sc = scenario(name)
            out += [(f"{name} q1 {d:+.2f} deg", shifted(sc, d)) for d in SHIFTS_II]
    if "q6" in groups:
        for a, b in Q6_ENDS:
            out.append((f"table4 q6 {a:+.0f} -> {b:+.0f} deg",
                        replace(t4, q6=(math.radians(a), math.radians(b)))))
    if "beta" in groups:
        for name in ("table1", "table2", "table5_flexed_knee"):
            sc = scenario(name)
            out += [(f"{name.split('_')[0]} beta {b:+.0f} deg",
                     with_beta(sc, b)) for b in BETAS]
    if "fine" in groups:
        out += [(f"table4 q1 {d:+.2f} deg", shifted(t4, d)) for d in (-0.75, -0.25)]
        out += [(f"table1 q1 {d:+.2f} deg", shifted(base["table1"], d)) for d in (-0.25, 0.25)]
    return out


def ends_text(sc) -> str:
    """q1 ends (deg), hip travel (m) and reach margins (mm) of a scenario variant."""
    try:
        q = stance_angles(sc)
    except BoundaryError as exc:
        return f"no q1 ({exc})"
    s, e = end_data(sc, q)
    f = full_model()
    travel = hip_x(q[1], sc.q2[1]) - hip_x(q[0], sc.q2[0])
    return (f"q1 {math.degrees(q[0]):7.2f} {math.degrees(q[1]):6.2f} travel {travel:.4f} "
            f"reach {1e3 * reach_margin(f, s):6.1f} {1e3 * reach_margin(f, e):6.1f} mm")


def line(label: str, sc, guess=None) -> str:
    """One solve of a variant (see the module docstring for the columns)."""
    head = f"{label:26s} {ends_text(sc):52s}"
    try:
        p = Problem(sc)
    except (BoundaryError, ScenarioError) as exc:
        return f"{head} | no end posture: {str(exc).split(': ', 1)[-1][:90]}"
    t0 = time.perf_counter()
    res = run(p, OPTIONS, guess)
    wall = time.perf_counter() - t0
    s_reached = res.stats.get("homotopy_s_reached", float("nan"))
    text = (f"{head} | {'ok' if res.success else res.status:28s} s {s_reached:<7.3g} "
            f"it {res.stats['iterations']:5d} {wall:6.1f} s")
    if res.success:
        ev = evaluate(p, res.solution)
        peak = " ".join(f"{v:4.0f}" for v in ev.peak_torque)
        worst = max(ev.violations, key=ev.violations.get)
        text += (f" | E {ev.energy_J:7.1f} J viol {ev.max_violation:.1e} ({worst}, mesh "
                 f"{ev.max_violation_mesh:.0e}) "
                 f"minN {ev.min_N_A:6.1f} {ev.min_N_B:6.1f} | peak |Q| {peak}")
    return text


def warm_pairs():
    """(label, from-scenario, to-scenario) of group 'warm': a failed case re-solved from the
    solution of a neighbouring variant that solved (continuation in the boundary data)."""
    t1 = scenario("table1")
    t3 = scenario("table3_heel_up")
    t4 = scenario("table4_swing_ankle")
    return [
        ("table4 as is <- q1 -1.0", shifted(t4, -1.0), t4),
        ("table4 q1 -0.5 <- q1 -1.0", shifted(t4, -1.0), shifted(t4, -0.5)),
        ("table4 as is <- q1 -0.5", shifted(t4, -0.5), t4),
        ("table1 q1 -0.5 <- as is", t1, shifted(t1, -0.5)),
        ("table1 q1 +0.5 <- as is", t1, shifted(t1, 0.5)),
        ("table3 as is <- heel-down", heel_down(t3), t3),
    ]


def warm_line(label: str, src, dst) -> str:
    """Solve ``src``, then ``dst`` from its solution (the default 'auto' start: a warm
    direct solve on the same NLP, else the homotopy from it); the line is the second solve."""
    first = run(Problem(src), OPTIONS)
    if not first.success:
        return f"{label:26s} | the start variant failed: {first.status}"
    return line(label, dst, guess=first)


WALK_SHIFTS = tuple(round(-1.0 + 0.1 * k, 2) for k in range(11))
"""q1 shifts (deg) of group walk, -1.0 to 0."""


def walk_lines():
    """Group walk: Table IV's q1 shift from -1.0 deg to 0 in 0.1 deg steps, each from the
    last success; stops after two failures in a row."""
    t4 = scenario("table4_swing_ankle")
    prev, failures = None, 0
    for d in WALK_SHIFTS:
        res, text = _walk_step(f"walk table4 q1 {d:+.2f} deg", shifted(t4, d), OPTIONS, prev)
        if res.success:
            prev, failures = res, 0
        else:
            failures += 1
        yield text
        if failures == 2:
            return


def _walk_step(label: str, sc, options, prev):
    """One solve of a walk from ``prev``: (result, its line with the fine-grid verdict)."""
    from gaitbench.problems.evaluator import infeasibilities

    p = Problem(sc)
    t0 = time.perf_counter()
    res = run(p, options, prev)
    text = (f"{label}  {res.status:28s} it {res.stats['iterations']:5d} "
            f"{time.perf_counter() - t0:6.1f} s")
    if res.success:
        ev = evaluate(p, res.solution)
        bad = infeasibilities(ev.violations, ev.dyn_consistency)
        text += (f" | J {res.stats['objective']:.4f} E {ev.energy_J:6.1f} J | fine grid "
                 + ("infeasible: " + ", ".join(f"{n} {v:.2g} > {t:.2g}" for n, v, t in bad)
                    if bad else "feasible"))
    return res, text


def q6_walk_lines():
    """Group q6walk: Table IV's toe-off swing-ankle angle walked from +10 deg (where the
    hard problem solves) down towards the scenario's 0 in 1 deg steps, each from the last
    success (the default 'auto' start: a warm solve on the same NLP, only the end-state
    bounds change), the step halved after a failure down to 0.25 deg; hard Hermite-Simpson
    N = 100 with at most 400 IPOPT iterations per call."""
    t4 = scenario("table4_swing_ankle")
    opts = CollocationOptions(N=100, max_iter=400)
    prev, a, step = None, 10.0, 1.0
    while a >= -1e-9:
        res, text = _walk_step(f"q6walk table4 q6^i {a:5.2f} deg",
                               replace(t4, q6=(math.radians(a), t4.q6[1])), opts, prev)
        yield text
        if res.success:
            prev, a = res, round(a - step, 6)
        elif step < 0.26:
            return
        else:
            a += step / 2
            step /= 2


def ends_lines():
    """Group ends: the best min(N_A, N_B) over the torque box at the fixed end states (a
    linear program: N_A, N_B are affine in Q at a given state)."""
    import numpy as np
    from scipy.optimize import linprog

    from gaitbench.problems import PAPER_SCENARIOS

    for name in PAPER_SCENARIOS:
        p = Problem(scenario(name))
        n = p.model.n
        for where, x in (("toe-off", p.x0), ("heel-touch", p.xf)):
            base = np.array([float(v) for v in p.model.contact_state(x, np.zeros(n))[:2]])
            cols = np.array([[float(v) for v in p.model.contact_state(x, e)[:2]]
                             for e in np.eye(n)]) - base  # (n, 2): d(N_A, N_B)/dQ_j
            # max t  s.t.  N_A(Q) >= t, N_B(Q) >= t, |Q_j| <= Q_j^max
            a_ub = np.hstack([-cols.T, np.ones((2, 1))])
            lp = linprog(np.r_[np.zeros(n), -1.0], A_ub=a_ub, b_ub=base,
                         bounds=[(-m, m) for m in p.torque_max] + [(None, None)])
            best = f"{lp.x[-1]:7.1f} N" if lp.success else lp.message
            yield (f"ends {name:20s} {where:10s} N_A, N_B at Q = 0: {base[0]:6.1f} "
                   f"{base[1]:6.1f} N; best min over the box: {best}")


def main(argv=None) -> None:
    global ORIGIN
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--groups", nargs="+",
                    default=["base", "q1", "q2", "q3", "q4", "q5", "fine", "warm"],
                    choices=["base", "q1", "q2", "q3", "q4", "q5", "fine", "warm", "walk",
                             "ends", "q6", "q6walk", "beta"])
    ap.add_argument("--only", nargs="+", default=None,
                    help="solve only the variants whose label contains one of these strings")
    ap.add_argument("--origin", choices=["stance_ankle", "stance_toe"], default=ORIGIN,
                    help="reading of O in eqs. (16)-(17) (default: the one this module's "
                    "figures were measured under)")
    args = ap.parse_args(argv)
    ORIGIN = args.origin
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=os.path.dirname(__file__)).stdout.strip()
    except OSError:
        commit = "?"
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} commit {commit} origin {ORIGIN} load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()), flush=True)
    for label, sc in variants(args.groups):
        if args.only and not any(k in label for k in args.only):
            continue
        print(line(label, sc), flush=True)
    if "warm" in args.groups:
        for label, src, dst in warm_pairs():
            if not args.only or any(k in label for k in args.only):
                print(warm_line(label, src, dst), flush=True)
    for group, lines in (("ends", ends_lines), ("walk", walk_lines), ("q6walk", q6_walk_lines)):
        if group in args.groups:
            for text in lines():
                print(text, flush=True)
    print("# load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
