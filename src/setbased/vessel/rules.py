"""COLREGs-constrained multi-ship guidance (extension of Algorithms 3-5; ``rules = "colregs"``).

The paper's Algorithm 4 re-chooses lambda whenever the active obstacle changes, and its cost
function (Algorithm 5) ignores COLREGs; eq. (30) engaged at ``R_m`` steers towards ``R_s``,
i.e. it starts by closing on the ship it avoids. This module keeps the paper's tangent-cone
switching and eq. (30), and changes the decisions around them (``docs/vessel.md``, "COLREGs
rules extension"):

1. **One decision per target per encounter.** At a target's first engagement (inside its
   ``R_m``) its encounter is classified (:func:`encounter_type`) and kept until the CPA is
   passed and the ship is clear (outside ``R_m``, opening at the present heading and under
   path following, or beyond ``FORGET_RANGE_FACTOR R_m``), then forgotten. Head-on,
   give-way and stand-on crossings bind lambda = -1 (starboard, pass it on the own port side)
   for the whole encounter (+1 for a give-way ship already crossed ahead of, item 24); for
   the others (overtaking, islands), where COLREGs allow either side, lambda is the less sharp
   turn chosen when the target becomes the active one, kept while it stays active, unless the
   other side has fewer conflicts (item 19).
2. **COLREGs as constraints on Algorithm 5's choice.** A candidate (active target j,
   lambda_j) violates another engaged rule-bound target i if, under the candidate heading,
   the own ship closes on i while circling it against lambda_i (sign of the relative angular
   momentum). The choice minimises (number of violations, the paper's cost), so when no
   direction satisfies every engaged ship it takes the one that violates the fewest, and
   among them the paper's cheapest.
3. **Stand-on.** For a stand-on target (crossing from the own port side, or overtaken) the
   own ship keeps course and speed (the heading at first engagement, not LOS (28), unless
   avoidance of another ship intervenes) until the target is within its action
   radius ``R_act = min(R_m, R_s + m)`` (``m``: the smallest safe mode margin,
   :func:`~setbased.vessel.derived.min_mode_margin_m`, at ``action_speed_mps``), and then
   never turns to port of the
   heading it had when action started.
4. **No manoeuvre begins by closing.** With ``approach = "hold-distance"`` eq. (30) uses, for
   a moving target, the tracked radius ``R_t = max(R_s, min over the encounter of sigma)``
   instead of ``R_s``, so the ship circles at the distance it has (never closer than it
   already is, never inside ``R_s``); islands keep ``R_s``; ``approach = "paper"`` keeps
   ``R_s`` for all.
5. **No chattering.** Avoidance is left only after ``min_dwell_s`` in it, only when the
   path-following rate opens every acting target by at least :data:`EXIT_RATE_FRACTION` of
   the own speed, and only if the turn back to ``psi_pf`` keeps ``R_s``
   (:meth:`ColregsGuidance._safe_turn_back`). While avoiding, a target stays acting up to
   ``R_act + ACTION_BAND_FRACTION (R_act - R_s)``; the active obstacle changes for cost alone
   only after ``min_dwell_s`` and for a cost lower by ``SWITCH_COST_FRACTION k2 U``.
6. **Safety first.** Before COLREGs and cost, a candidate is ranked by how many *other*
   acting obstacles it would bring inside ``R_s`` within the horizon
   ``T_h = T + pi / (2 r_max) + Delta_oa / U``, predicted along the turn to the candidate
   heading (at the least distance rate swept on the way) and then straight at it, and then by
   the predicted depth inside ``R_s``: Algorithm 5 follows one obstacle, and its cost alone
   let a second one close in.
7. **Give-way action is apparent** (rule 16): at least :data:`APPARENT_TURN_RAD` to starboard
   (to port with lambda +1, item 24) of the heading when action started, and avoidance is
   not left before the ship has turned that far (the turn commanded is
   :data:`APPARENT_MARGIN_RAD` larger, so that a first-order heading response reaches it).
8. **In doubt, head-on** (rule 14(c)): :func:`encounter_type`.
9. **No turn under way when a stand-on ship engages**: while a moving ship not yet in an
   encounter, that would be a stand-on encounter if it engaged now, is within
   ``R_m + (U + |V_o|) PRE_HOLD_LAGS T`` (it could engage within :data:`PRE_HOLD_LAGS` lags),
   path following commands the present heading (a turn under way stops, none begins; also
   when avoidance is left), so that the course kept from engagement (item 3) is the course
   the ship is on, not the middle of a turn back to the path (which carried on 6 deg to port
   past the kept heading: a port turn for a ship on the own port side, rule 17).
10. **Stand-on, past a reversal**: the no-port-turn clamp of item 3 applies only to a turn
    to port (from the present heading) to a heading port of ``psi_act``; a heading port of
    ``psi_act`` reached by a starboard turn has passed ``psi_act + 180 deg`` and is kept, and
    once the ship itself is more than 90 deg port of ``psi_act`` (past that reversal) the
    clamp keeps the present heading instead of ``psi_act``. Before, the heading the law asked
    for moved across ``psi_act + 180 deg`` as the ship turned, and the clamp sent it back to
    ``psi_act`` every time, towards the crossing ship (141 m inside ``R_s`` in one run,
    31-39 m in two others).
11. **The hysteresis band yields to a stand-on duty**: while a stand-on ship is about to
    engage (item 9) or is engaged and not yet acted on with no course kept (it engaged while
    the own ship was avoiding another), a target acting only through the band of item 5
    (beyond its ``R_act``) stops acting, and path following keeps the present heading.
    Before, the ship kept circling a give-way target just outside its ``R_m``, turning to
    port, as a crosser from port engaged (rule 17, 4 of 1000 runs at 10 m/s once item 7
    counted the apparent turn).
12. **No port turn back to the path while a crosser from port is kept**: after action for a
    crossing ship on the own port side, until its encounter is forgotten (item 1), the
    path-following heading (and the exit tests of item 5 with it) obeys the clamp of items 3
    and 10. Before, the ship left avoidance once that ship's range opened for a while and
    turned to port back to the path, 120 m outside ``R_act``, while the slow crosser was
    still to pass (rule 17).
13. **Faster ships are evaded** (``evade_above_mps``; the overtaken encounter): law (37) has
    no real root once a target's radial speed reaches ``U``, and saturated it steers
    straight away from a ship that closes anyway. A target at or above ``evade_above_mps``
    (the scenario's 95 % of the own worst-case ground speed) acts only once it is within
    its action radius :func:`~setbased.vessel.derived.evasion_action_radius_m` and its
    straight-line closest approach at the present heading is below ``(1 + m_e) R_s``
    (rule 17: the give-way ship's action alone no longer suffices); it then stays acting
    while it closes. Its candidate heading is not eq. (30) but the *evasion heading*: of
    headings on a :data:`EVASION_STEP_RAD` grid, the one nearest the present heading whose
    straight-line closest approach is at least ``(1 + m_e) R_s`` (ties: starboard), or, if
    none, the one with the largest closest approach; for a head-on or crossing
    classification only headings starboard of the heading at action. The scenario refuses a
    faster ship that does not start overtaking from astern, that has other obstacles beside
    it (the evasion looks at no other), or whose ``R_m`` is below that action radius.

14. **An escape heading when every candidate is unsafe.** The candidates of Algorithm 5 are
    one-obstacle headings: where the safe circles of several slow ships overlap, each one's
    circle can lead into the pocket between the others, and item 6 then only picks the least
    deep of unsafe candidates, step after step (seed 215 at 4 m/s: 35.6 m inside ``R_s``).
    When the best candidate still has a predicted safety conflict, the *escape heading* is
    considered: of headings on an :data:`ESCAPE_STEP_RAD` grid, ranked by (acting obstacles
    predicted inside ``R_s``, the summed depth, COLREGs conflicts, obstacles predicted
    closer than the kept radius ``min(R_t, R_s + Delta_oa)``, the summed shortfall, the
    turn; ties: starboard), with every acting obstacle predicted by
    :func:`_escape_clearance`: the turn to the heading (first-order response of time
    constant ``T``, rate limited to ``r_max``, stepped by :data:`ESCAPE_DT_S`) and then the
    straight line's closest approach, without a horizon (each ship keeps its velocity).
    COLREGs conflicts are those of item 2 plus, for each engaged rule-bound ship, a turn to
    port. It replaces the candidate when its (conflicts, depth) are lower. Once taken, it is
    left only for a candidate that has no conflict with the other ships (item 6) and none
    with its own obstacle along the turn to it (the range at the least rate swept on the
    way, as in item 5; eq. (30) keeps ``R_t`` once on its heading, not during the turn).
    Measured on the 1000-seed sets of ``docs/vessel.md`` (no violation at 4 and 10 m/s, no
    verdict worse); variants measured on single seeds: by least turn alone, without the
    kept-radius tier, the escape grazed ``R_s`` (20.5 m above it at 10 m/s, seed 539);
    without the port-turn conflict it turned to port past a head-on ship (seed 590,
    passed starboard to starboard); an earlier variant without the leaving rule turned
    back through the ship it had escaped (seed 424, 11.8 m inside ``R_s``).

15. **Leaving into a held heading** (``docs/vessel.md`` item 19): while a stand-on ship is
    about to engage (item 9), path following keeps the present heading, so avoidance is
    left only if that heading, as well as ``psi_pf``, opens every acting target by
    :data:`EXIT_RATE_FRACTION` of ``U``. Before, the exit tests at ``psi_pf`` alone let the
    ship leave, keep a heading that closed, and re-enter the next step (0.2 s stays; 25
    switches in one run at 10 m/s).

16. **Predictions in the water frame under a current** (``docs/vessel.md`` item 20): the
    distance rates (42) at headings other than the one just commanded, the ranges predicted
    along a turn (items 5, 6, 14) and the side a ship is circled on (item 2) are computed
    with the own water-relative velocity (surge and sway turned to each heading) and each
    target's velocity relative to the water (over ground minus the current): the relative
    motion at any heading, exact for a constant current. Before, they used the ground speed
    and drift of the commanded heading at every heading of a 180 deg turn, so a turn across
    a 0.6 m/s current was predicted safe and ran 26.7 m into ``R_s`` (seed 46 of
    ``docs/scripts/vessel_encounters.py --current``). Without a current nothing changes, bit
    for bit. Eq. (30) and the COLREGs classification keep the ground-frame ``U`` and
    ``beta``.
17. **No exact reversal** (``docs/vessel.md`` item 21): the reversal candidate of the escape
    and evasion grids is ``psi + pi -`` :data:`REVERSAL_MARGIN_RAD`, a starboard turn (the
    direction the predictions assume). Exactly opposite, the heading autopilot's error
    flipped between ``+pi`` and ``-pi`` by rounding and the ship kept its heading for 30 s.
18. **Eq. (30) at its own heading under a current** (``docs/vessel.md`` item 22): the
    controller evaluates the ground speed and drift at the heading its first pass commanded
    (one fixed-point step); when the second pass chose another obstacle, its eq. (30) heading
    was computed with the drift of the first pass's heading (seed 176 of
    ``vessel_encounters.py --current``: 12 deg of drift unaccounted, the range to a slow
    ship falling 1.2 m/s for 80 s, 38.3 m inside ``R_s``). With ``drift_at_heading`` each
    candidate's eq. (30) is evaluated once more at the ground speed and drift of the heading
    it gave.
19. **Either side, when it lessens the conflicts** (``docs/vessel.md`` item 24): a target
    COLREGs let the own ship pass on either side (overtaking, islands) is a candidate with
    the lambda of item 1 (kept while it is the active one, else the less sharp turn) and
    with the other lambda, ranked one tier below (after the safety and COLREGs conflicts,
    before the hysteresis and the cost), so the other side is taken only for fewer
    conflicts. Before, only the first was a candidate: seed 239 at 10 m/s passed a ship it
    overtook on the less sharp side and then crossed 1421 m ahead of a give-way crosser;
    seed 569 of the current family went 23.3 m inside ``R_s`` among three ships.
20. **The starboard way round** (``docs/vessel.md`` item 25): a head-on candidate heading
    more than ``pi -`` :data:`STARBOARD_WINDOW_RAD` to port of the present heading (nearly
    behind: the hold-distance law running from a fast head-on ship) is replaced by
    ``psi + pi -`` :data:`REVERSAL_MARGIN_RAD`, a starboard turn, until the ship has turned
    far enough that the heading is the shorter way to starboard. Before, the heading
    autopilot took the shorter way, to port: a Gunnerus at 4 m/s turned 110 deg to port as a
    head-on ship engaged (run 82 of ``vessel-random-4mps``, rule 14). Not for give-way ships
    (run 503 then crossed ahead of a crosser that became active again, rule 15).
21. **Leaving avoidance at the drift of its own heading** (``docs/vessel.md`` item 26; in
    :class:`~setbased.vessel.controller.VesselGuidanceController`): under a current, when the
    second decision of a step (at the drift of the first one's heading, item 18) leaves
    avoidance, the decision is made once more at the drift of the path-following heading it
    commands. Before, the next step left at the avoidance heading's drift and came back at
    the path heading's (0.2 s stays).
22. **Passed astern, not round ahead** (``docs/vessel.md`` item 28): once the own ship has
    been astern of a give-way target on its starboard side (it has passed astern, rule 15),
    that target's candidate heading is clamped to the target's course over ground while the
    own ship is on its starboard side, abeam of it or less than ``R_m`` ahead, and the
    heading would close on its track (port of its course). Before, the hold-distance
    circle carried the ship on round the slow crosser and across its bow (seed 496 at
    4 m/s: past abeam with lambda -1, 693 m ahead of it, rule 15), as path following
    pointed at the crosser and avoidance was never left. The clamp compares headings, not
    ground courses, and is applied only where the target's course opens the range (eq. (42)
    relative to the water, item 16): abeam or ahead of it, with the drift of a current or of
    side slip the ship could otherwise close on it at ``R_t``. Astern of it the faster own
    ship would run up alongside at the lateral distance it has (197 m inside ``R_s`` in a
    first version, run 763 of ``vessel-random-10mps``).
23. **Ships about to engage count in the choice, and the other side is checked for its own
    obstacle** (``docs/vessel.md`` item 27): a moving ship not yet in an encounter that
    could engage within :data:`PRE_HOLD_LAGS` lags (the band of item 9) and would be
    rule-bound if it engaged now (:meth:`ColregsGuidance._coming`) is a COLREGs conflict of
    item 2 for a candidate avoiding a moving ship that closes on it while circling it
    against lambda = -1 (not for a candidate avoiding an island or a still target: there it
    squeezed the own ship against the island in stress tests); and the other side of item
    19 is predicted for its own obstacle on the turn to it (as the escape is left, item 14),
    so a reversal that sweeps into that obstacle's ``R_s`` is an unsafe candidate. Before,
    only engaged ships counted: a slow ship overtaken on the starboard bow was passed on the
    less sharp side, to port, while a ship head-on at the present heading was 30-140 m
    outside its ``R_m``; it engaged 40 deg on the starboard bow after the port swing, as a
    give-way crossing, and the starboard turn crossed its bow (rule 15 at 601 m and 695 m,
    seeds 898 and 215 at 4 m/s). A first version without the check flipped the side of an
    island for a ship still km away and swept over the island (313.6 m inside its ``R_s``).

24. **Already across its bow** (``docs/vessel.md`` item 29): a give-way crossing whose ship
    the own ship is, at first engagement, already on the starboard side of and ahead of (its
    track passes astern of the own ship: the own ship crossed ahead of it before the
    encounter began) binds lambda = +1 and is passed on the own starboard side without
    crossing its track again, unless an island, land or another rule-bound ship is within
    :data:`ALONE_RANGE_FACTOR` of its own ``R_m`` (:meth:`ColregsGuidance._not_alone`;
    lambda -1 then, as before). Its candidate heading is not eq. (30) but the evasion heading
    of item 13 on the port side (the heading nearest the present one, not starboard of the
    heading at action, whose straight-line closest approach is ``(1 + m_e) R_s``); item 7's
    apparent turn is then to port, the escape of item 14 counts a turn to starboard, not to
    port, as its COLREGs conflict, and item 22 (passed astern) does not apply. Before, the
    starboard turn crossed the target's bow within ``R_m`` (rule 15 at 650 m, seed 464 at
    4 m/s; 637 m, run 16 of ``vessel-random-4mps``: a slow ship 23-25 deg on the starboard
    bow heading 3 deg off straight at the own ship). A first version with eq. (30) of the
    hold-distance law (a port turn of about 100 deg, to keep the range) and only ships
    counted as near was attacked by a helper: next to a cape on the port side it ran into
    the land's ``R_s`` (23 of 111 Gunnerus runs, up to 30 m), and with a ship 1.4-1.6 km
    away seed 893 went 2.8 m inside ``R_s``. Preferring, of the clear headings, one that
    does not close on the target's track (6 runs fewer crossed it) took a larger turn and
    went 124 m inside ``R_s`` in a current (stress run oe_b-316); not kept.

25. **Across its bow with other ships near** (``docs/vessel.md`` item 30; 2026-12-21): a
    rule-bound ship within :data:`ALONE_RANGE_FACTOR` of its ``R_m`` no longer keeps item 24
    from applying if the port evasion heading is a turn that passes it clear: a straight-line
    closest approach (:func:`_signed_miss`) of at least ``(1 + m_e) R_s``, not smaller than
    at the present heading, and for a head-on or give-way ship not moved from the own port
    side to the starboard side. With no turn (the present heading already clears the
    crosser) every such ship counts, as before. Islands and land always count. And while the
    own ship is still ahead of a crosser so passed, on its starboard side and at least
    ``(1 + m_e) R_s`` off its track, a path heading that would close on its track becomes
    the reciprocal of its course (:func:`_off_the_bow`), until the crosser has passed.
    Before, seed 893 at 4 m/s (and 506 and 713 of the current family) kept lambda -1 for
    such a crosser, with another ship 0.85-1.6 km away, and crossed its bow 623-658 m ahead
    (rule 15); applied there without the clamp, seed 893 left avoidance and went back to the
    path across the bow 655 m ahead. A first version that asked only for a closest
    approach not smaller and not on the other side also passed seed 506 (no current), but
    put 7 runs of a helper's stress families (4800 runs aimed at item 24) inside ``R_s``;
    with the ``(1 + m_e) R_s`` test 1 remained (183 m: a kinematic run at 7.5 m/s that
    needed no turn at engagement and later reversed onto a second ship), hence the no-turn
    case. Its measured cost is progress: of a helper's 3600 runs aimed at it (none newly
    inside ``R_s``, 89 fewer COLREGs failures), 6 no longer reach the path's end in the run
    time (4 newly do), circling near a slow crosser or between two head-on ships.

26. **Not across its bow before it engages** (``docs/vessel.md`` item 31; 2026-12-21): a
    moving ship never yet in an encounter, within :data:`ALONE_RANGE_FACTOR` of its
    ``R_m``, with the own ship ahead of it on its port side and the path heading closing on
    its track, is kept off that track (:func:`_before_the_bow`): the path heading becomes
    the reciprocal of its course, a starboard turn that stops the closing. It is latched
    when the straight-line closest approach is below ``(1 + m_e) R_s`` at the present
    heading (such a ship is always head-on or a give-way crossing) and the path heading
    would reach its track within the time to engagement at ``U + V_o`` plus
    :data:`PRE_HOLD_LAGS` lags, but not so soon that the turn cannot stop it; and kept while
    the path heading would still pass it closer than ``(1 + m_e) R_s`` or cross its track
    less than ``R_m`` ahead of it. Not while a stand-on ship's course is kept or about to be
    (items 3, 9). Before, the path carried the own ship across such a ship's track before
    eq. (30) could act: seed 908 at 4 m/s was 13.7 m on its port side at engagement and its
    own lag took it across, 700 m ahead (rule 15); seed 506 crossed 1.1 km ahead before
    engagement and, another ship near (item 25), turned back across at 647 m; with item 26
    both pass, and seed 725 of the current family (669 m before). Each condition of the
    latch comes from a failure of a first version: the time test alone let go 32 s before
    engagement and the path heading turned the ship 66 deg to port and across the bow
    (seed 744, 676 m; it passed before); swept across by a turn begun too late, the ship
    let go on the far side and the path took it farther across, 46 m into another ship's
    ``R_s`` (a helper's stress run); applied again after an encounter, the reciprocal led
    back to the ship just left (12 engagements, circling); judged at the present heading
    alone, the latch went on and off every step.

27. **A hand-over, not a step back on the path** (``docs/vessel.md`` item 32; 2026-12-21):
    avoidance is not left while an obstacle not acting would start acting within
    :data:`HANDOVER_S` at its path-following range rate (one in an encounter on reaching
    its acting radius; one not yet met on reaching ``R_m``, unless it would be a stand-on
    encounter or a faster ship): :meth:`ColregsGuidance._about_to_act`. With the Gunnerus
    turning ability of its course over ground (2026-12-21), seed 625 at 4 m/s left the
    avoidance of a head-on ship and a give-way crosser crossed its ``R_m`` 0.2 s later
    (seed 788: a stand-on crosser reaching its action radius 0.4 s later): stays of 0.2 and
    0.4 s in path following, the issue's chattering symptom.

The choice is therefore lexicographic: (safety conflicts, their depth, COLREGs conflicts,
hysteresis and the other side of item 19, the paper's cost). When no candidate satisfies
every engaged ship, the one with the fewest safety conflicts wins, then the shallowest, then
the fewest COLREGs conflicts, then the paper's cheapest; if even that one has a safety
conflict, the escape heading of item 14 is taken when it has fewer (or the same number,
shallower).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from setbased.core.tangent_cone import in_tangent_cone
from setbased.mobile.angles import angle_diff
from setbased.mobile.avoidance import ObstacleGeometry, ObstacleState, obstacle_geometry
from setbased.mobile.colregs import (
    Situation,
    classify_bearing,
    classify_omega,
    contact_angle,
    less_sharp_lambda,
)
from setbased.mobile.records import GuidanceMemory, GuidanceOutput, GuidanceParams, Mode, oa_heading
from setbased.vessel.derived import (
    EVASION_MARGIN_FRACTION,
    FAST_TARGET_RATIO,
    TurningAbility,
    evasion_action_radius_m,
    min_mode_margin_m,
)

__all__ = [
    "RULE_BOUND",
    "STAND_ON",
    "ColregsGuidance",
    "Encounter",
    "GuidanceSnapshot",
    "encounter_type",
]

_INF = math.inf
#: Leaving avoidance needs a path-following opening rate of this fraction of ``U``.
EXIT_RATE_FRACTION = 0.05
#: Avoidance is not left for an obstacle that would start acting within this time [s] (item
#: 27: a hand-over from one ship to the next, not a 0.2 s stay in path following between).
HANDOVER_S = 1.0
#: While avoiding, a target stays acting until ``R_act + this fraction of (R_act - R_s)``
#: (hysteresis: the hold-distance circle drifts a few metres about ``R_t``, and with
#: ``R_t`` just inside ``R_act`` the target left and re-entered the acting set every few
#: seconds, 63 mode switches in one run).
ACTION_BAND_FRACTION = 0.1
#: An encounter is forgotten outside ``R_m``, opening at the present heading, and either
#: opening under path following or farther than this many ``R_m`` (before, only the first two:
#: a ship hovering about ``R_m`` forgot a give-way crosser, re-classified it and passed ahead).
FORGET_RANGE_FACTOR = 2.0
#: A give-way ship the own ship is already across the bow of is passed on the own starboard
#: side (item 24) only if no island, land or other rule-bound ship is within this many of
#: its own ``R_m`` (2 let a head-on ship at 2.6 R_m engage later, in a helper's stress
#: families: 4 runs newly inside ``R_s`` of 4800 instead of 1).
ALONE_RANGE_FACTOR = 3.0
#: Item 24 is not applied to a ship slower than this fraction of the own speed (a near-still
#: ship's track means nothing: one at 2e-9 m/s was circled for the rest of a stress run).
TRACK_SPEED_FRACTION = 0.05
#: Switching the active obstacle for cost alone needs ``min_dwell_s`` with the present one
#: and a cost lower by this fraction of ``k2 U`` (hysteresis: two overtaken ships of nearly
#: equal cost took turns every 5 s, 24 switches in one run).
SWITCH_COST_FRACTION = 0.05
#: A give-way ship turns at least this far to starboard of its heading when action starts,
#: before leaving avoidance (rule 16: action large enough to be apparent; the evaluator's
#: ``APPARENT_DEG`` is 30 deg; before, a mild crossing was resolved with a 13 deg turn).
APPARENT_TURN_RAD = math.radians(35.0)
#: The apparent turn is commanded this much beyond :data:`APPARENT_TURN_RAD` (a first-order
#: heading response, like the kinematic model's, approaches a commanded heading only
#: asymptotically: commanding exactly the 35 deg to be reached, the give-way ship kept that
#: heading, never counted the turn as made, and crossed ahead of the target, 9 of 540
#: give-way crossings at 10 m/s).
APPARENT_MARGIN_RAD = math.radians(1.0)
#: Path following stops turning when a stand-on ship could engage within this many lags ``T``
#: of the turning ability (item 9; the Gunnerus yaw rate decays within about one lag).
PRE_HOLD_LAGS = 2.0
#: The reversal candidate of the escape and evasion grids is ``psi + pi`` less this (item 17):
#: exactly opposite, the heading autopilot's error ``remainder(psi_des - psi)`` flips between
#: +pi and -pi with rounding and the ship does not turn [rad].
REVERSAL_MARGIN_RAD = math.radians(1.0)
#: A head-on candidate heading more than ``pi`` less this to port of the present heading is
#: reached by a starboard turn (item 20) [rad].
STARBOARD_WINDOW_RAD = math.radians(30.0)
#: Grid of the evasion heading of a faster ship (item 13) [rad].
EVASION_STEP_RAD = math.radians(1.0)
#: Grid of the escape heading (item 14) [rad].
ESCAPE_STEP_RAD = math.radians(5.0)
#: Step [s] of the escape heading's prediction (item 14).
ESCAPE_DT_S = 1.0
#: Horizon [s] of the safety ranking when the turning ability is unknown.
DEFAULT_HORIZON_S = 60.0

#: Situations whose direction binds every candidate heading (lambda = -1, starboard).
RULE_BOUND = (Situation.HEAD_ON, Situation.CROSSING_FROM_RIGHT, Situation.CROSSING_FROM_LEFT)
#: Situations whose avoidance must turn to starboard (item 20: rule 14; the stand-on clamp
#: of items 3 and 10 covers the stand-on ships).
STARBOARD_TURN = (Situation.HEAD_ON,)
#: Rule 14(c): a crossing with both bearings within this is taken as head-on [rad].
DOUBT_HEAD_ON_RAD = math.radians(22.5)
#: Situations in which the own ship stands on.
STAND_ON = (Situation.CROSSING_FROM_LEFT, Situation.OVERTAKEN)


def encounter_type(
    *, x_m: float, y_m: float, psi_rad: float, speed_mps: float, obstacle: ObstacleState
) -> Situation:
    """Woerner's bearing/aspect sectors (:func:`~setbased.mobile.classify_bearing`), with the
    paper's contact-angle sectors where Woerner's leave a gap; ``STATIONARY`` for islands.

    Rule 14(c), "in doubt, assume head-on" (extension): a crossing in Woerner's sectors whose
    bearing ``beta`` and contact angle ``alpha`` are both within :data:`DOUBT_HEAD_ON_RAD`
    (each ship within two points of the other's bow; the paper's own head-on sector is
    ``|alpha| < 22.5 deg``) is head-on. Woerner's 13 deg sector called a ship 17 deg off the
    reciprocal course with the own ship on its bow a give-way crossing: the starboard turn
    then had to cross its bow (rule 15 failed at 639-680 m).
    """
    if obstacle.vx_mps == 0.0 and obstacle.vy_mps == 0.0:
        return Situation.STATIONARY
    sit = classify_bearing(
        x_m=x_m, y_m=y_m, psi_rad=psi_rad, speed_mps=speed_mps, obstacle=obstacle
    )
    alpha = contact_angle(x_m, y_m, obstacle)
    if sit is Situation.NO_CONFLICT:
        sit = classify_omega(alpha)
    if sit in (Situation.CROSSING_FROM_RIGHT, Situation.CROSSING_FROM_LEFT):
        beta = angle_diff(math.atan2(obstacle.y_m - y_m, obstacle.x_m - x_m), psi_rad)
        if abs(alpha) < DOUBT_HEAD_ON_RAD and abs(beta) < DOUBT_HEAD_ON_RAD:
            sit = Situation.HEAD_ON
    return sit


@dataclass
class Encounter:
    """What is latched about one target for one encounter.

    Attributes:
        situation: Encounter type at first engagement.
        lam: Latched direction.
        tracked_radius_m: ``R_t`` of the hold-distance law [m].
        action_radius_m: ``R_act`` [m] (``R_m`` unless the own ship stands on).
        heading_at_action_rad: Own heading when avoidance of this target started (NaN before).
        in_action: It was acting in the last avoidance step (its action radius is then
            widened by :data:`ACTION_BAND_FRACTION` of the margin, hysteresis).
        hold_heading_rad: Stand-on: the heading kept from first engagement until action
            (rule 17, keep course; NaN: none, or given up once avoidance ran).
        apparent_done: Give-way: the own heading has turned :data:`APPARENT_TURN_RAD` to
            starboard of ``heading_at_action_rad`` (rule 16, apparent action).
        fast: The target is evaded (item 13), not avoided by eq. (30).
        astern_starboard: Give-way: the own ship has been astern of the target on its
            starboard side, i.e. has passed astern (item 22).
    """

    situation: Situation
    lam: int
    tracked_radius_m: float
    action_radius_m: float
    heading_at_action_rad: float = math.nan
    in_action: bool = False
    hold_heading_rad: float = math.nan
    apparent_done: bool = False
    fast: bool = False
    astern_starboard: bool = False


def _copied(encounters: dict[int, Encounter]) -> dict[int, Encounter]:
    """Copies of the encounter records (their fields are plain values; about a third of the time
    of ``dataclasses.replace``, which the controller paid at every step under a current)."""
    out: dict[int, Encounter] = {}
    for i, e in encounters.items():
        c = object.__new__(Encounter)
        c.__dict__.update(e.__dict__)
        out[i] = c
    return out


class GuidanceSnapshot(NamedTuple):
    """The memory of :class:`ColregsGuidance` (:meth:`~ColregsGuidance.snapshot`)."""

    encounters: dict[int, Encounter]
    mode: Mode
    active: int
    dwell_s: float
    active_s: float
    escaping: bool
    before_bow: frozenset[int]
    bow_met: frozenset[int]


class ColregsGuidance:
    """The extension's decision logic (module docstring); one object per own ship.

    Args:
        params: The paper's options (look-ahead, weights, ``u_des``).
        approach: ``"hold-distance"`` or ``"paper"``.
        min_dwell_s: Shortest stay in avoidance [s].
        dt_s: Control period [s].
        turning: The own ship's turning ability, for the stand-on action radius
            ``R_act = min(R_m, R_s + min_mode_margin_m(...))`` (None: ``R_act = R_m``).
        evade_above_mps: Targets at or above this speed are evaded (item 13; None: never).
        action_speed_mps: The own speed of the stand-on action radius (the scenario sets its
            fastest ground speed, ``speed_mps + current.speed_mps``, the speed the evaluator
            judges rule 17 with); None: the speed at first engagement.
    """

    def __init__(
        self,
        params: GuidanceParams,
        *,
        approach: str,
        min_dwell_s: float,
        dt_s: float,
        turning: TurningAbility | None,
        evade_above_mps: float | None = None,
        action_speed_mps: float | None = None,
    ) -> None:
        self.params = params
        self.evade_above_mps = evade_above_mps
        self.action_speed_mps = action_speed_mps
        self.hold = approach == "hold-distance"
        self.min_dwell_s = min_dwell_s
        self.dt_s = dt_s
        self.turning = turning
        self.reset()

    def reset(self) -> None:
        """Forget every encounter and the mode."""
        self.encounters: dict[int, Encounter] = {}
        self.mode = Mode.PATH_FOLLOWING
        self.active = -1
        self.dwell_s = 0.0
        self.active_s = 0.0
        self.escaping = False
        self.before_bow: frozenset[int] = frozenset()  # item 26: kept off
        self.bow_met: frozenset[int] = frozenset()  # item 26: ever in an encounter

    def snapshot(self) -> GuidanceSnapshot:
        """The memory, to :meth:`restore` after a trial :meth:`step`."""
        return GuidanceSnapshot(
            _copied(self.encounters),
            self.mode,
            self.active,
            self.dwell_s,
            self.active_s,
            self.escaping,
            self.before_bow,
            self.bow_met,
        )

    def restore(self, saved: GuidanceSnapshot) -> None:
        """Put back a :meth:`snapshot` (copies of its encounters: a snapshot can be restored
        more than once, as the controller does leaving avoidance in a current, item 21)."""
        (encounters, self.mode, self.active, self.dwell_s, self.active_s, self.escaping,
         self.before_bow, self.bow_met) = saved  # fmt: skip
        self.encounters = _copied(encounters)

    def _update_encounters(
        self,
        x: float,
        y: float,
        psi: float,
        speed: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
        beta: float,
        psi_pf: float,
        rel: _Relative,
        water: tuple[float, float],
        current: tuple[float, float],
    ) -> None:
        for i, (o, g) in enumerate(zip(obstacles, geos)):
            enc = self.encounters.get(i)
            if enc is None:
                if g.distance_m <= o.mode_radius_m:
                    sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=speed, obstacle=o)
                    fast = self._is_fast(o)
                    if sit in RULE_BOUND:
                        has_track = not fast and g.speed_mps >= TRACK_SPEED_FRACTION * speed
                        lam = _bound_lambda(sit, x, y, o, has_track)
                        if lam > 0 and self._not_alone(
                            i, x, y, psi, speed, obstacles, geos, water, current
                        ):
                            lam = -1  # another duty or land near: starboard (item 24)
                    else:
                        lam = self._less_sharp(g, psi, speed, beta)
                    act = o.mode_radius_m
                    if fast and self.turning is not None:
                        act = min(
                            act,
                            evasion_action_radius_m(
                                safe_radius_m=o.safe_radius_m,
                                speed_mps=self._slowest_mps(),
                                target_speed_mps=g.speed_mps,
                                turning=self.turning,
                            ),
                        )
                    elif sit in STAND_ON and self.turning is not None:
                        own = self.action_speed_mps
                        margin = min_mode_margin_m(
                            speed_mps=speed if own is None else own,
                            target_speed_mps=g.speed_mps,
                            turning=self.turning,
                            lookahead_oa_m=self.params.lookahead_oa_m,
                        )
                        act = min(act, o.safe_radius_m + margin)
                    enc = self.encounters[i] = Encounter(
                        sit, lam, max(o.safe_radius_m, g.distance_m), act, fast=fast
                    )
                    self.bow_met = self.bow_met | {i}  # item 26 is for the first approach
                    if sit in STAND_ON and self.mode is Mode.PATH_FOLLOWING:
                        enc.hold_heading_rad = psi  # rule 17: keep course until action
                continue
            enc.tracked_radius_m = max(o.safe_radius_m, min(enc.tracked_radius_m, g.distance_m))
            if (
                enc.situation is Situation.CROSSING_FROM_RIGHT
                and enc.lam < 0
                and not enc.astern_starboard
            ):  # (not across its bow, item 24: there the target passes astern)
                ahead, starboard = _track_frame(x, y, o)
                enc.astern_starboard = ahead < 0.0 and starboard > 0.0  # item 22
            if (
                g.distance_m > o.mode_radius_m
                and _opening(x, y, psi, rel.speed, rel.beta, rel.obstacles[i]) >= 0.0
                and (
                    g.distance_m > FORGET_RANGE_FACTOR * o.mode_radius_m
                    or _opening(x, y, psi_pf, rel.speed, rel.beta, rel.obstacles[i]) >= 0.0
                )
            ):
                del self.encounters[i]  # CPA passed and clear, also once back on the path

    def _not_alone(
        self,
        i: int,
        x: float,
        y: float,
        psi: float,
        speed: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
        water: tuple[float, float],
        current: tuple[float, float],
    ) -> bool:
        """Whether an obstacle other than ``i`` is within :data:`ALONE_RANGE_FACTOR` of its own
        ``R_m`` and is still (an island, land), or is a rule-bound ship (its encounter's type,
        or the type it would have now), unless the port evasion heading for ``i`` is a turn
        that passes that ship clear: its straight-line closest approach
        (:func:`_signed_miss`) at least ``(1 + m_e) R_s``, not smaller than at the present
        heading and, head-on or give-way, not moved from the own port side to the starboard
        side (item 25; before it every rule-bound ship there counted, as it still does when
        the evasion heading is the present one)."""
        cand = math.nan
        for k, (o, g) in enumerate(zip(obstacles, geos)):
            if k == i or g.distance_m > ALONE_RANGE_FACTOR * o.mode_radius_m:
                continue
            if o.vx_mps == 0.0 and o.vy_mps == 0.0:
                return True
            enc = self.encounters.get(k)
            if enc is not None:
                sit = enc.situation
            else:
                sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=speed, obstacle=o)
            if sit not in RULE_BOUND:
                continue
            if cand != cand:
                cand = self._evasion_heading(x, y, psi, water, current, obstacles[i], psi, -1)[0]
            if abs(angle_diff(cand, psi)) < 0.5 * EVASION_STEP_RAD:
                return True  # no turn yet: nothing predicted, every such ship counts
            now = _signed_miss(x, y, psi, water, current, o)
            then = _signed_miss(x, y, cand, water, current, o)
            if (
                abs(then) < (1.0 + EVASION_MARGIN_FRACTION) * o.safe_radius_m
                or abs(then) < abs(now)
                or (sit is not Situation.CROSSING_FROM_LEFT and now < 0.0 < then)
            ):
                return True  # not clear of it, closer, or a head-on or give-way ship passing
                # on the own port side would pass on the starboard side
        return False

    def _pre_hold(
        self,
        x: float,
        y: float,
        psi: float,
        speed: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
    ) -> bool:
        """Whether a stand-on ship could engage within :data:`PRE_HOLD_LAGS` lags (item 9),
        or is engaged, not yet acted on and its course not kept (item 11)."""
        if self.turning is None:
            return False
        lead_s = PRE_HOLD_LAGS * self.turning.lag_s
        for i, (o, g) in enumerate(zip(obstacles, geos)):
            enc = self.encounters.get(i)
            if enc is not None:
                if (
                    enc.situation in STAND_ON
                    and enc.heading_at_action_rad != enc.heading_at_action_rad
                    and enc.hold_heading_rad != enc.hold_heading_rad
                    and g.distance_m <= o.mode_radius_m
                ):
                    return True
                continue
            if o.vx_mps == 0.0 and o.vy_mps == 0.0:
                continue
            if g.distance_m - (speed + g.speed_mps) * lead_s > o.mode_radius_m:
                continue
            sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=speed, obstacle=o)
            if sit in STAND_ON:
                return True
        return False

    def _coming(
        self,
        x: float,
        y: float,
        psi: float,
        speed: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
    ) -> list[int]:
        """Moving ships not yet in an encounter that could engage within
        :data:`PRE_HOLD_LAGS` lags (the band of item 9) and would be rule-bound if they
        engaged now (item 23)."""
        if self.turning is None:
            return []
        lead_s = PRE_HOLD_LAGS * self.turning.lag_s
        out: list[int] = []
        for i, (o, g) in enumerate(zip(obstacles, geos)):
            if i in self.encounters or (o.vx_mps == 0.0 and o.vy_mps == 0.0):
                continue
            if g.distance_m - (speed + g.speed_mps) * lead_s > o.mode_radius_m:
                continue
            sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=speed, obstacle=o)
            if sit in RULE_BOUND:
                out.append(i)
        return out

    def _about_to_act(
        self,
        x: float,
        y: float,
        psi: float,
        speed: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
        rates: Sequence[float],
        acting: Sequence[int],
    ) -> bool:
        """Whether an obstacle not acting would start acting within :data:`HANDOVER_S` at its
        path-following range rate ``rates`` (item 27): one in an encounter on reaching its
        acting radius, one not yet in an encounter on reaching ``R_m``, unless it would be a
        stand-on encounter (path following keeps the course then, item 3) or a faster ship
        (evaded only when its own test says so, item 13)."""
        for i, (o, g) in enumerate(zip(obstacles, geos)):
            if i in acting or rates[i] >= 0.0:
                continue
            enc = self.encounters.get(i)
            if enc is not None:
                if enc.fast:
                    continue
                radius = _acting_radius(enc, o.safe_radius_m)
            else:
                if self.evade_above_mps is not None and g.speed_mps >= self.evade_above_mps:
                    continue
                sit = encounter_type(x_m=x, y_m=y, psi_rad=psi, speed_mps=speed, obstacle=o)
                if sit in STAND_ON:
                    continue
                radius = o.mode_radius_m
            if g.distance_m + rates[i] * HANDOVER_S <= radius:
                return True
        return False

    def _slowest_mps(self) -> float:
        """The own worst-case ground speed that ``evade_above_mps`` is 95 % of (the speed the
        scenario checked ``R_m`` with, and the evaluator judges rule 17 with)."""
        assert self.evade_above_mps is not None
        return self.evade_above_mps / FAST_TARGET_RATIO

    def _is_fast(self, o: ObstacleState) -> bool:
        """Whether ``o`` is a ship evaded as faster (item 13)."""
        limit = self.evade_above_mps
        return limit is not None and math.hypot(o.vx_mps, o.vy_mps) >= limit

    def _evasion_heading(
        self,
        x: float,
        y: float,
        psi: float,
        water: tuple[float, float],
        current: tuple[float, float],
        o: ObstacleState,
        ref: float | None,
        side: int = 1,
    ) -> tuple[float, bool]:
        """The evasion heading of item 13 and whether it reaches ``(1 + m_e) R_s``.

        ``water``, ``current``: as in :func:`_miss_distance` (under a current the ground
        velocity, not only its direction, depends on the heading); ``ref``: only headings
        starboard of it (``side`` -1: port of it, item 24; None: any side)."""
        keep = (1.0 + EVASION_MARGIN_FRACTION) * o.safe_radius_m
        n = round(2.0 * math.pi / EVASION_STEP_RAD)
        best_turn, best_miss, best_psi = _INF, -_INF, psi
        for k in range(n):
            # turns 0, +1, -1, +2, -2, ... grid steps: the first admissible is the nearest
            step, cand = _grid_heading(psi, k, n, EVASION_STEP_RAD)
            if ref is not None and side * angle_diff(cand, ref) < 0.0:
                continue
            miss = _miss_distance(x, y, cand, water, current, o)
            if miss >= keep:
                return cand, True
            if miss > best_miss or (miss == best_miss and abs(step) < best_turn):
                best_turn, best_miss, best_psi = abs(step), miss, cand
        return best_psi, False

    def _escape_heading(
        self,
        x: float,
        y: float,
        psi: float,
        speed: float,
        beta: float,
        obstacles: Sequence[ObstacleState],
        geos: Sequence[ObstacleGeometry],
        engaged: Sequence[bool],
        acting: Sequence[int],
    ) -> tuple[float, int, float]:
        """The escape heading of item 14 and its predicted safety conflicts and depth.

        Of headings on an :data:`ESCAPE_STEP_RAD` grid, the one with the fewest acting
        obstacles predicted inside ``R_s`` (:func:`_escape_clearance`: along the turn to the
        heading and the straight line after it), then the least summed depth inside, then
        the fewest COLREGs conflicts (item 2, and a turn to port for each engaged rule-bound
        ship), then the fewest acting obstacles predicted closer than
        :meth:`_kept_radius`, then the least summed shortfall, then the least turn (ties:
        starboard).
        """
        if self.turning is not None:
            lag, yaw = self.turning.lag_s, self.turning.max_yaw_rate_radps
        else:
            lag, yaw = 0.0, _INF
        n = round(2.0 * math.pi / ESCAPE_STEP_RAD)
        best: tuple[int, float, int, int, float, int] | None = None
        best_psi = psi
        for k in range(n):
            step, cand = _grid_heading(psi, k, n, ESCAPE_STEP_RAD)
            unsafe = 0
            depth = 0.0
            closer = 0
            closer_depth = 0.0
            for i in acting:
                o = obstacles[i]
                least = _escape_clearance(x, y, psi, cand, speed, beta, o, lag, yaw)
                if least < o.safe_radius_m:
                    unsafe += 1
                    depth += o.safe_radius_m - least
                kept = self._kept_radius(i, o)
                if least < kept:
                    closer += 1
                    closer_depth += kept - least
            violations = 0
            for i in range(len(obstacles)):
                enc_i = self.encounters.get(i)
                if not engaged[i] or enc_i is None or enc_i.situation not in RULE_BOUND:
                    continue
                g = geos[i]
                rate = speed * math.cos(g.phi_rad - cand - beta) - g.radial_speed_mps
                if step * enc_i.lam > 0 or (
                    rate < 0.0
                    and enc_i.lam * _circling(x, y, cand, speed, beta, obstacles[i]) < 0.0
                ):
                    violations += 1  # a turn to port (lambda -1; to starboard for +1, item
                    # 24), or closing against lambda (item 2)
            rank = (unsafe, depth, violations, closer, closer_depth, abs(step))
            if best is None or rank < best:
                best, best_psi = rank, cand
        assert best is not None
        return best_psi, best[0], best[1]

    def _kept_radius(self, i: int, o: ObstacleState) -> float:
        """The range the escape heading (item 14) prefers to keep from obstacle ``i``: the
        radius eq. (30) keeps (``R_t`` of item 4, or ``R_s``), at most ``R_s + Delta_oa``."""
        enc = self.encounters.get(i)
        kept = o.safe_radius_m
        if self.hold and enc is not None and enc.situation is not Situation.STATIONARY:
            kept = enc.tracked_radius_m
        return min(kept, o.safe_radius_m + self.params.lookahead_oa_m)

    def _geometry(self, i: int, x: float, y: float, o: ObstacleState) -> ObstacleGeometry:
        enc = self.encounters.get(i)
        if self.hold and enc is not None and enc.situation is not Situation.STATIONARY:
            o = o._replace(safe_radius_m=enc.tracked_radius_m)
        return obstacle_geometry(x, y, o)

    def _safe_turn_back(
        self,
        g: ObstacleGeometry,
        safe_radius_m: float,
        psi: float,
        psi_pf: float,
        speed: float,
        beta: float,
    ) -> bool:
        """Whether turning from ``psi`` to ``psi_pf`` keeps ``R_s`` of this obstacle (item 5).

        The distance rate (42) is a cosine of the heading, so along the turn (the shorter
        way, as the autopilot turns) its least value is at an end unless the turn sweeps
        through the heading pointing at the obstacle (then ``-U - V_o``). The turn takes
        ``T + |psi_pf - psi| / r_max``; leaving is safe if the range stays above ``R_s``
        when it falls at that least rate for the whole turn. (The previous rule asked for a
        non-negative rate at the present heading, which the hold-distance circle holds only
        to within about 1 % of ``U``: a give-way ship kept circling past the target's stern
        and crossed ahead of it.)
        """
        turn = angle_diff(psi_pf, psi)
        inward = angle_diff(g.phi_rad + math.pi - beta, psi)
        if inward * turn > 0.0 and abs(inward) < abs(turn):
            least = -speed - g.radial_speed_mps
        else:
            now = speed * math.cos(g.phi_rad - psi - beta) - g.radial_speed_mps
            least = min(now, speed * math.cos(g.phi_rad - psi_pf - beta) - g.radial_speed_mps)
        if least >= 0.0:
            return True
        t_turn = self._turn_time(turn, _INF, DEFAULT_HORIZON_S)
        return g.distance_m + least * t_turn >= safe_radius_m

    def _less_sharp(self, g: ObstacleGeometry, psi: float, speed: float, beta: float) -> int:
        """The lambda whose eq. (30) heading is the smaller turn from ``psi`` (ties: -1)."""
        cw = oa_heading(g, 1, speed, beta, self.params)[0]
        ccw = oa_heading(g, -1, speed, beta, self.params)[0]
        return less_sharp_lambda(psi, cw, ccw)

    def _candidates(
        self,
        acting: Sequence[int],
        x: float,
        y: float,
        psi: float,
        speed: float,
        beta: float,
        obstacles: Sequence[ObstacleState],
    ) -> list[tuple[int, int, bool]]:
        """Algorithm 5's candidates (obstacle, lambda, other side): a rule-bound target its
        latched lambda; a target either side of which COLREGs allow (overtaking, islands) its
        kept lambda when active, the less sharp turn otherwise, and also the other side
        (item 19)."""
        out: list[tuple[int, int, bool]] = []
        for j in acting:
            enc = self.encounters[j]
            if enc.situation in RULE_BOUND or enc.fast:
                out.append((j, enc.lam, False))
                continue
            if j != self.active:
                # either side is allowed: the less sharp turn, chosen when it becomes active
                geo_j = self._geometry(j, x, y, obstacles[j])
                lam_j = self._less_sharp(geo_j, psi, speed, beta)
            else:
                lam_j = enc.lam
            out.append((j, lam_j, False))
            out.append((j, -lam_j, True))
        return out

    def _turn_time(self, turn: float, cap: float, unknown: float) -> float:
        """The time to turn by ``turn`` [rad]: lag plus the turn at the largest yaw rate, at
        most ``cap``; ``unknown`` without a turning ability."""
        if self.turning is None:
            return unknown
        return min(cap, self.turning.lag_s + abs(turn) / self.turning.max_yaw_rate_radps)

    def step(
        self,
        *,
        x_m: float,
        y_m: float,
        psi_rad: float,
        psi_pf_rad: float,
        speed_mps: float,
        beta_rad: float,
        obstacles: Sequence[ObstacleState],
        water_mps: tuple[float, float] | None = None,
        current_ne_mps: tuple[float, float] = (0.0, 0.0),
        drift_at_heading: bool = False,
    ) -> GuidanceOutput:
        """One decision: path following or avoidance of one obstacle with its latched lambda.

        ``water_mps`` (water-relative surge and sway; None: ``speed_mps`` at ``beta_rad``) and
        ``current_ne_mps`` give the own velocity over ground at any heading, for the evasion of
        a faster ship (item 13) and the predictions (item 16); ``drift_at_heading``: eq. (30)
        of each candidate is evaluated again at the ground speed and drift of the heading it
        gave (item 18; the controller sets it under a current with the side-slip term on)."""
        x, y, psi, speed, beta = x_m, y_m, psi_rad, speed_mps, beta_rad
        water = water_mps
        if water is None:
            water = (speed * math.cos(beta), speed * math.sin(beta))
        geos = [obstacle_geometry(x, y, o) for o in obstacles]
        rel = _relative_motion(x, y, speed, beta, water, current_ne_mps, obstacles, geos)
        self._update_encounters(
            x, y, psi, speed, obstacles, geos, beta, psi_pf_rad, rel, water, current_ne_mps
        )
        held = False
        if self.mode is Mode.PATH_FOLLOWING:
            for e in self.encounters.values():
                if e.hold_heading_rad == e.hold_heading_rad:
                    psi_pf_rad = e.hold_heading_rad  # stand-on: keep course, not LOS (28)
                    held = True
                    break
        pre_hold = not held and self._pre_hold(x, y, psi, speed, obstacles, geos)
        if pre_hold and self.mode is Mode.PATH_FOLLOWING:
            psi_pf_rad = psi  # a stand-on ship is about to engage: no turn under way (item 9)
        for i in sorted(self.encounters):  # no port turn back to the path (item 12)
            e = self.encounters[i]
            ref = e.heading_at_action_rad
            if (
                e.situation is Situation.CROSSING_FROM_LEFT
                and ref == ref
                and angle_diff(psi_pf_rad, ref) < 0.0
                and angle_diff(psi_pf_rad, psi) < 0.0
            ):
                psi_pf_rad = psi if angle_diff(psi, ref) < -0.5 * math.pi else ref
        psi_pf_rad = _off_the_bow(x, y, psi_pf_rad, self.encounters, obstacles)  # item 25
        if self.turning is not None and not held and not pre_hold:
            psi_pf_rad, self.before_bow = _before_the_bow(
                x,
                y,
                psi,
                speed,
                psi_pf_rad,
                obstacles,
                geos,
                water,
                current_ne_mps,
                PRE_HOLD_LAGS * self.turning.lag_s,
                self.turning.max_yaw_rate_radps,
                _INF if self.evade_above_mps is None else self.evade_above_mps,
                self.before_bow,
                self.bow_met,
            )  # item 26
        rates = tuple(
            rel.speed * math.cos(g.phi_rad - psi_pf_rad - rel.beta) - g.radial_speed_mps
            for g in rel.geos
        )  # eq. (42) under path following (item 16: relative to the water)
        sigmas = tuple(g.distance_m for g in geos)
        engaged = tuple(g.distance_m <= o.mode_radius_m for g, o in zip(geos, obstacles))
        acting = [
            i
            for i, g in enumerate(geos)
            if i in self.encounters
            and g.distance_m <= _acting_radius(self.encounters[i], obstacles[i].safe_radius_m)
            and not (pre_hold and g.distance_m > self.encounters[i].action_radius_m)
            and not (
                self.encounters[i].fast
                and not self.encounters[i].in_action
                and _miss_distance(x, y, psi, water, current_ne_mps, obstacles[i])
                >= (1.0 + EVASION_MARGIN_FRACTION) * obstacles[i].safe_radius_m
            )
        ]  # the hysteresis band yields to a stand-on duty (item 11); a faster ship that
        # passes clear at the present heading needs no action yet (item 13)
        ok = all(
            in_tangent_cone(geos[i].distance_m, rates[i], self.encounters[i].action_radius_m, _INF)
            for i in acting
        )  # Algorithm 1 on sigma_a with C = [R_act, inf)
        if self.mode is Mode.OBSTACLE_AVOIDANCE:
            self.dwell_s += self.dt_s
            if ok and acting and self.dwell_s < self.min_dwell_s:
                ok = False  # minimum dwell in avoidance (no chattering)
            if ok and any(
                rates[i] < EXIT_RATE_FRACTION * speed
                or not self._safe_turn_back(
                    rel.geos[i], obstacles[i].safe_radius_m, psi, psi_pf_rad, rel.speed, rel.beta
                )
                for i in acting
            ):
                ok = False  # hysteresis: leave only when clearly opening, and only if the
                # turn back to psi_pf (the ship turns slowly) keeps R_s
            if (
                ok
                and pre_hold
                and any(
                    rel.speed * math.cos(rel.geos[i].phi_rad - psi - rel.beta)
                    - rel.geos[i].radial_speed_mps
                    < EXIT_RATE_FRACTION * speed
                    for i in acting
                )
            ):
                ok = False  # item 15: path following will keep the present heading (item 9),
                # so leave only if that heading opens every acting target as well
            if ok and any(
                self.encounters[i].situation is Situation.CROSSING_FROM_RIGHT
                and not self.encounters[i].apparent_done
                and self.encounters[i].heading_at_action_rad
                == self.encounters[i].heading_at_action_rad
                for i in acting
            ):
                ok = False  # the give-way turn is not yet apparent (rule 16)
            if ok and self._about_to_act(x, y, psi, speed, obstacles, geos, rates, acting):
                ok = False  # item 27: a hand-over, not a step back on the path between
        if ok or not acting:
            self.mode, self.active, self.dwell_s = Mode.PATH_FOLLOWING, -1, 0.0
            self.escaping = False
            for e in self.encounters.values():
                e.in_action = False
            return GuidanceOutput(
                psi if pre_hold else psi_pf_rad,
                Mode.PATH_FOLLOWING,
                -1,
                -1,
                Situation.NO_CONFLICT,
                sigmas,
                rates,
                engaged,
                0.0,
                True,
                GuidanceMemory(),
            )
        if self.mode is Mode.PATH_FOLLOWING:
            self.dwell_s = 0.0
        if self.turning is not None:
            horizon = (
                self.turning.lag_s
                + 0.5 * math.pi / self.turning.max_yaw_rate_radps
                + self.params.lookahead_oa_m / max(speed, 1e-6)
            )
        else:
            horizon = DEFAULT_HORIZON_S
        incumbent = self.active if self.active in acting else -1
        margin = SWITCH_COST_FRACTION * self.params.k2 * speed
        coming = self._coming(x, y, psi, speed, obstacles, geos)
        best: tuple[tuple[int, float, int, int, float], int, float, float, bool, int] | None = None
        for j, lam_j, other_side in self._candidates(acting, x, y, psi, speed, beta, obstacles):
            enc = self.encounters[j]
            geo_j = self._geometry(j, x, y, obstacles[j])
            psi_j, k_j, feas = oa_heading(geo_j, lam_j, speed, beta, self.params)
            if drift_at_heading:  # item 18: eq. (30) at its own heading's U and beta
                u_j, beta_j = _ground_speed_beta(psi_j, water, current_ne_mps)
                psi_j, k_j, feas = oa_heading(geo_j, lam_j, u_j, beta_j, self.params)
            if enc.lam > 0 and enc.situation is Situation.CROSSING_FROM_RIGHT and not enc.fast:
                # item 24: across its bow, the evasion heading to port, not eq. (30)
                ref = enc.heading_at_action_rad
                psi_j, feas = self._evasion_heading(
                    x, y, psi, water, current_ne_mps, obstacles[j], psi if ref != ref else ref, -1
                )
                k_j = 0.0
            if enc.fast:  # item 13: the evasion heading, not eq. (30)
                ref = enc.heading_at_action_rad
                side = (psi if ref != ref else ref) if enc.situation in RULE_BOUND else None
                psi_j, feas = self._evasion_heading(
                    x, y, psi, water, current_ne_mps, obstacles[j], side
                )
                k_j = 0.0
                circling = _circling(x, y, psi_j, rel.speed, rel.beta, rel.obstacles[j])
                lam_j = 1 if circling >= 0.0 else -1
            elif enc.situation in STAND_ON:
                ref = enc.heading_at_action_rad
                ref = psi if ref != ref else ref
                if angle_diff(psi_j, ref) < 0.0 and angle_diff(psi_j, psi) < 0.0:
                    # never turn to port as the stand-on ship (a heading port of ref reached
                    # by a starboard turn has passed ref + 180 deg: kept, item 10); past
                    # that reversal the present heading, not ref, is the limit
                    psi_j = psi if angle_diff(psi, ref) < -0.5 * math.pi else ref
            elif enc.situation is Situation.CROSSING_FROM_RIGHT and not enc.apparent_done:
                ref = enc.heading_at_action_rad
                ref = psi if ref != ref else ref
                way = -enc.lam  # +1: to starboard; to port across its bow (item 24)
                if way * angle_diff(psi, ref) >= APPARENT_TURN_RAD:
                    enc.apparent_done = True
                elif way * angle_diff(psi_j, ref) < APPARENT_TURN_RAD + APPARENT_MARGIN_RAD:
                    # rule 16: apparent action
                    psi_j = math.remainder(
                        ref + way * (APPARENT_TURN_RAD + APPARENT_MARGIN_RAD), 2.0 * math.pi
                    )
            if enc.astern_starboard and not enc.fast:  # item 22: passed astern, not round ahead
                course = math.atan2(obstacles[j].vy_mps, obstacles[j].vx_mps)
                ahead, starboard = _track_frame(x, y, obstacles[j])
                g = rel.geos[j]
                if (
                    starboard > 0.0
                    and 0.0 <= ahead < obstacles[j].mode_radius_m
                    and angle_diff(psi_j, course) < 0.0
                    and rel.speed * math.cos(g.phi_rad - course - rel.beta) >= g.radial_speed_mps
                ):
                    psi_j = course  # abeam or ahead of it, and its course opens the range
            if (
                not enc.fast
                and enc.situation in STARBOARD_TURN
                and angle_diff(psi_j, psi) < -(math.pi - STARBOARD_WINDOW_RAD)
            ):  # item 20: nearly behind, the starboard way round (the autopilot turns the
                # shorter way)
                psi_j = math.remainder(psi + math.pi - REVERSAL_MARGIN_RAD, 2.0 * math.pi)
            violations = 0
            unsafe = 0
            depth = 0.0
            cost = self.params.k1 * abs(angle_diff(psi, psi_j))
            turn = angle_diff(psi_j, psi)
            t_turn = self._turn_time(turn, horizon, 0.0)
            for i in range(len(obstacles)):
                if i == j or not engaged[i]:
                    continue
                g = rel.geos[i]
                rate = rel.speed * math.cos(g.phi_rad - psi_j - rel.beta) - g.radial_speed_mps
                if i in acting:
                    cost -= self.params.k2 * rate  # Algorithm 5 line 15
                    ahead = _predicted_range(
                        g, psi, turn, rate, rel.speed, rel.beta, t_turn, horizon
                    )
                    if ahead < obstacles[i].safe_radius_m:
                        unsafe += 1
                        depth += obstacles[i].safe_radius_m - ahead
                enc_i = self.encounters.get(i)
                if (
                    enc_i is not None
                    and enc_i.situation in RULE_BOUND
                    and rate < 0.0
                    and enc_i.lam * _circling(x, y, psi_j, rel.speed, rel.beta, rel.obstacles[i])
                    < 0.0
                ):
                    violations += 1
            moving_j = not (obstacles[j].vx_mps == 0.0 and obstacles[j].vy_mps == 0.0)
            for i in coming if moving_j else []:  # item 23: a rule-bound ship about to
                # engage (lambda -1), for a candidate that avoids a moving ship
                g = rel.geos[i]
                rate = rel.speed * math.cos(g.phi_rad - psi_j - rel.beta) - g.radial_speed_mps
                if (
                    rate < 0.0
                    and _circling(x, y, psi_j, rel.speed, rel.beta, rel.obstacles[i]) > 0.0
                ):
                    violations += 1
            if other_side:  # item 23: the other side is also safe for its own obstacle on the
                # turn to it (eq. (30) keeps R_t once on its heading, not on the way)
                own = _depth_on_turn(rel, j, psi, psi_j, turn, t_turn, obstacles[j].safe_radius_m)
                if own > 0.0:
                    unsafe += 1
                    depth += own
            rank = (unsafe, depth, violations, 0, cost)
            if other_side:  # item 19: the other side only for fewer conflicts
                rank = (unsafe, depth, violations, 2, cost)
            elif incumbent >= 0 and j != incumbent:  # hysteresis on the active obstacle
                if self.active_s < self.min_dwell_s:
                    rank = (unsafe, depth, violations, 1, cost)
                else:
                    rank = (unsafe, depth, violations, 0, cost + margin)
            if best is None or rank < best[0]:
                best = (rank, j, psi_j, k_j, feas, lam_j)
        assert best is not None  # acting is not empty
        _, j, psi_des, k, feasible, lam = best
        unsafe, depth = best[0][0], best[0][1]
        if self.escaping:
            # the escape is left only for a candidate that is also safe for its own obstacle
            # on the turn to it (eq. (30) keeps R_t once on its heading, not on the way)
            turn = angle_diff(psi_des, psi)
            t_turn = self._turn_time(turn, horizon, 0.0)
            own = _depth_on_turn(rel, j, psi, psi_des, turn, t_turn, obstacles[j].safe_radius_m)
            if own > 0.0:
                unsafe += 1
                depth += own
        self.escaping = False
        if unsafe > 0:  # every candidate is predicted unsafe: the escape heading (item 14)
            esc = self._escape_heading(
                x, y, psi, rel.speed, rel.beta, rel.obstacles, rel.geos, engaged, acting
            )
            if esc[1:3] < (unsafe, depth):
                psi_des, k, feasible = esc[0], 0.0, esc[1] == 0
                self.escaping = True
        self.active_s = self.active_s + self.dt_s if j == self.active else 0.0
        enc = self.encounters[j]
        enc.lam = lam
        if enc.heading_at_action_rad != enc.heading_at_action_rad:
            enc.heading_at_action_rad = psi
        self.mode, self.active = Mode.OBSTACLE_AVOIDANCE, j
        for i, e in self.encounters.items():
            e.in_action = i in acting
            e.hold_heading_rad = math.nan  # manoeuvring now: the course is no longer kept
        return GuidanceOutput(
            psi_des,
            Mode.OBSTACLE_AVOIDANCE,
            j,
            enc.lam,
            enc.situation,
            sigmas,
            rates,
            engaged,
            k,
            feasible,
            GuidanceMemory(Mode.OBSTACLE_AVOIDANCE, enc.lam, j, enc.situation),
        )


def _grid_heading(psi: float, k: int, n: int, step_rad: float) -> tuple[int, float]:
    """Candidate ``k`` of an ``n``-heading grid around ``psi``: the grid step (0, +1, -1, +2,
    -2, ...) and the heading, the reversal ``psi + pi`` a little short of pi so that the
    autopilot turns to starboard (item 17)."""
    step = (k + 1) // 2 * (1 if k % 2 else -1)
    reversal = REVERSAL_MARGIN_RAD if 2 * step == n else 0.0
    return step, math.remainder(psi + step * step_rad - reversal, 2.0 * math.pi)


def _ground_body_velocity(
    psi: float, u_r: float, v_r: float, cur_n: float, cur_e: float
) -> tuple[float, float]:
    """Body-frame velocity over ground ``(u_g, v_g)`` [m/s]: ``nu_r + R(psi)^T v_c``."""
    c, s = math.cos(psi), math.sin(psi)
    return u_r + c * cur_n + s * cur_e, v_r - s * cur_n + c * cur_e


def _ground_speed_beta(
    psi: float, water: tuple[float, float], current: tuple[float, float]
) -> tuple[float, float]:
    """Speed over ground and drift ``atan2(v_g, u_g)`` at heading ``psi`` (item 18), of the
    water-relative ``water`` (surge, sway) and the current (north, east)."""
    u, v = _ground_body_velocity(psi, water[0], water[1], current[0], current[1])
    return math.hypot(u, v), math.atan2(v, u)


class _Relative(NamedTuple):
    """The own speed and drift and the obstacles the predictions of item 16 use."""

    speed: float
    beta: float
    obstacles: Sequence[ObstacleState]
    geos: Sequence[ObstacleGeometry]


def _relative_motion(
    x: float,
    y: float,
    speed: float,
    beta: float,
    water: tuple[float, float],
    current: tuple[float, float],
    obstacles: Sequence[ObstacleState],
    geos: Sequence[ObstacleGeometry],
) -> _Relative:
    """Item 16: without a current, the ground-frame ``speed``, ``beta``, ``obstacles`` and
    ``geos`` themselves; under a current, the own water-relative speed and drift (``water``:
    surge, sway) and every obstacle with its velocity relative to the water."""
    cn, ce = current
    if cn == 0.0 and ce == 0.0:
        return _Relative(speed, beta, obstacles, geos)
    moved = [o._replace(vx_mps=o.vx_mps - cn, vy_mps=o.vy_mps - ce) for o in obstacles]
    return _Relative(
        math.hypot(water[0], water[1]),
        math.atan2(water[1], water[0]),
        moved,
        [obstacle_geometry(x, y, o) for o in moved],
    )


def _escape_clearance(
    x: float,
    y: float,
    psi: float,
    cand: float,
    speed: float,
    beta: float,
    o: ObstacleState,
    lag: float,
    yaw: float,
) -> float:
    """The least range [m] to ``o`` when the own ship turns from ``psi`` to ``cand`` and then
    keeps ``cand`` for good, at constant speed and drift ``beta``, and ``o`` keeps its
    velocity: the turn (``lag + |cand - psi| / yaw``; first-order heading response of time
    constant ``lag``, its rate limited to ``yaw``) in Euler steps of :data:`ESCAPE_DT_S`,
    then the straight line's closest approach."""
    dt = ESCAPE_DT_S
    h = psi
    rx, ry = x - o.x_m, y - o.y_m
    least2 = rx * rx + ry * ry
    n = math.ceil((lag + abs(angle_diff(cand, psi)) / yaw) / dt) if lag > 0.0 else 0
    for _ in range(n):
        r = angle_diff(cand, h) / lag
        r = max(-yaw, min(yaw, r))
        h += r * dt
        rx += (speed * math.cos(h + beta) - o.vx_mps) * dt
        ry += (speed * math.sin(h + beta) - o.vy_mps) * dt
        d2 = rx * rx + ry * ry
        if d2 < least2:
            least2 = d2
    wx = speed * math.cos(cand + beta) - o.vx_mps
    wy = speed * math.sin(cand + beta) - o.vy_mps
    w2 = wx * wx + wy * wy
    closing = rx * wx + ry * wy
    if closing < 0.0 and w2 > 0.0:
        c = rx * wy - ry * wx
        d2 = c * c / w2  # the closest approach of the straight line
        if d2 < least2:
            least2 = d2
    return math.sqrt(least2)


def _predicted_range(
    g: ObstacleGeometry,
    psi: float,
    turn: float,
    rate: float,
    speed: float,
    beta: float,
    t_turn: float,
    horizon: float,
) -> float:
    """The range at the end of the horizon (item 6): the turn ``turn`` from ``psi`` at the
    least distance rate swept on the way, for ``t_turn``, then the rest of the horizon at the
    rate ``rate`` of the new heading."""
    inward = angle_diff(g.phi_rad + math.pi - beta, psi)
    if inward * turn > 0.0 and abs(inward) < abs(turn):
        least = -speed - g.radial_speed_mps
    else:
        now = speed * math.cos(g.phi_rad - psi - beta) - g.radial_speed_mps
        least = min(now, rate)
    return g.distance_m + least * t_turn + rate * (horizon - t_turn)


def _depth_on_turn(
    rel: _Relative,
    j: int,
    psi: float,
    psi_to: float,
    turn: float,
    t_turn: float,
    safe_radius_m: float,
) -> float:
    """How far obstacle ``j``'s range falls inside ``safe_radius_m`` on the turn from ``psi``
    to ``psi_to`` (``turn``, taking ``t_turn``), predicted as in item 6 over the turn alone;
    0 if it stays outside."""
    g = rel.geos[j]
    rate = rel.speed * math.cos(g.phi_rad - psi_to - rel.beta) - g.radial_speed_mps
    ahead = _predicted_range(g, psi, turn, rate, rel.speed, rel.beta, t_turn, t_turn)
    return safe_radius_m - ahead if ahead < safe_radius_m else 0.0


def _acting_radius(enc: Encounter, safe_radius_m: float) -> float:
    """``R_act``, widened by the hysteresis band while the target is in action."""
    if enc.in_action:
        return enc.action_radius_m + ACTION_BAND_FRACTION * (enc.action_radius_m - safe_radius_m)
    return enc.action_radius_m


def _rel_velocity(psi: float, speed: float, beta: float, o: ObstacleState) -> tuple[float, float]:
    return speed * math.cos(psi + beta) - o.vx_mps, speed * math.sin(psi + beta) - o.vy_mps


def _circling(x: float, y: float, psi: float, speed: float, beta: float, o: ObstacleState) -> float:
    """Sign of ``phi_dot`` about ``o`` under heading ``psi`` (+: clockwise in NED)."""
    wx, wy = _rel_velocity(psi, speed, beta, o)
    return (x - o.x_m) * wy - (y - o.y_m) * wx


def _miss_distance(
    x: float,
    y: float,
    psi: float,
    water: tuple[float, float],
    current: tuple[float, float],
    o: ObstacleState,
) -> float:
    """Straight-line closest approach [m] to ``o`` at heading ``psi`` (the present range when
    already opening), the own velocity over ground being the water-relative body velocity
    ``water`` (surge, sway) turned to ``psi`` plus the current ``current`` (north, east)."""
    return abs(_signed_miss(x, y, psi, water, current, o))


def _signed_miss(
    x: float,
    y: float,
    psi: float,
    water: tuple[float, float],
    current: tuple[float, float],
    o: ObstacleState,
) -> float:
    """:func:`_miss_distance` signed by the side ``o`` passes on: positive on the own
    starboard side (the relative motion turns clockwise about it), negative to port."""
    vn, ve = _ground_ne(psi, water, current)
    wx, wy = vn - o.vx_mps, ve - o.vy_mps
    rx, ry = x - o.x_m, y - o.y_m
    w2 = wx * wx + wy * wy
    cross = rx * wy - ry * wx
    if rx * wx + ry * wy >= 0.0 or w2 == 0.0:
        return math.copysign(math.hypot(rx, ry), cross)
    return cross / math.sqrt(w2)


def _bound_lambda(sit: Situation, x: float, y: float, o: ObstacleState, has_track: bool) -> int:
    """The lambda a rule-bound encounter binds: -1 (starboard, pass the ship on the own port
    side), or +1 for a give-way crossing whose ship the own ship is already across the bow of
    (on its starboard side, ahead of it: its track passes astern of the own ship; item 24),
    if the ship ``has_track`` (not evaded as faster, not slower than
    :data:`TRACK_SPEED_FRACTION` of the own speed)."""
    if sit is Situation.CROSSING_FROM_RIGHT and has_track:
        ahead, starboard = _track_frame(x, y, o)
        if ahead > 0.0 and starboard > 0.0:
            return 1
    return -1


def _off_the_bow(
    x: float,
    y: float,
    psi_pf: float,
    encounters: dict[int, Encounter],
    obstacles: Sequence[ObstacleState],
) -> float:
    """The path heading, unless it closes on the track of a give-way crosser passed on the
    own starboard side (item 24) while the own ship is still ahead of it, on its starboard
    side and at least ``(1 + m_e) R_s`` off its track: then the reciprocal of its course,
    until it has passed (item 25; back to the path across its bow failed rule 15)."""
    for i in sorted(encounters):
        e = encounters[i]
        if e.situation is not Situation.CROSSING_FROM_RIGHT or e.lam < 0 or e.fast:
            continue
        o = obstacles[i]
        ahead, starboard = _track_frame(x, y, o)
        course = math.atan2(o.vy_mps, o.vx_mps)
        if (
            ahead > 0.0
            and starboard >= (1.0 + EVASION_MARGIN_FRACTION) * o.safe_radius_m
            and angle_diff(psi_pf, course) < 0.0
        ):
            psi_pf = math.remainder(course + math.pi, 2.0 * math.pi)
    return psi_pf


def _before_the_bow(
    x: float,
    y: float,
    psi: float,
    speed: float,
    psi_pf: float,
    obstacles: Sequence[ObstacleState],
    geos: Sequence[ObstacleGeometry],
    water: tuple[float, float],
    current: tuple[float, float],
    lead_s: float,
    max_yaw_radps: float,
    fast_mps: float,
    latched: frozenset[int],
    met: frozenset[int],
) -> tuple[float, frozenset[int]]:
    """The path heading, unless it would carry the own ship across the track of a ship not
    yet met, on a collision course, before the own ship could act on it (item 26); and the
    ships so kept off (``latched``, the memory; ``met``: the ships that have been in an
    encounter, item 26 is for the first approach only).

    A moving ship (not near-still, not evaded as faster: ``fast_mps``) within
    :data:`ALONE_RANGE_FACTOR` of its ``R_m`` counts if the own ship is ahead of it on its
    port side and the path heading closes on its track (over ground) and would meet it: a
    straight-line closest approach below ``(1 + m_e) R_s`` or a crossing of its track less
    than ``R_m`` ahead of it. A ship that counts is latched if, in addition, the closest
    approach at the present heading is below ``(1 + m_e) R_s`` (such a ship is always
    head-on or a give-way crossing for :func:`encounter_type`: a property test) and the
    path heading would reach its track within the time to its engagement at ``U + V_o``
    plus ``lead_s``, but not so soon that the turn cannot stop it (the lateral distance at
    least the present closing rate times ``lead_s`` plus the turn at ``max_yaw_radps``); a
    latched ship stays latched while it counts. While latched, the path heading is the
    reciprocal of its course, which stops the closing (a starboard turn).

    Each condition answers a failure of a first version (seed 744 and a helper's stress
    runs): the time test alone let go as the time to engagement ran down, and the path
    heading turned the ship to port, across the bow, before it engaged; swept across by a
    turn begun too late, the ship let go on the far side and the path heading took it
    farther across, 46 m into another ship's ``R_s``; the reciprocal taken again after an
    encounter led back to the ship just left (circling, 12 engagements); and a latch
    judged at the present heading alone, or kept by other tests than those that set it,
    went on and off every step.
    """
    kept: set[int] = set()
    for i, (o, g) in enumerate(zip(obstacles, geos)):
        if (
            i in met
            or g.speed_mps <= 0.0
            or not TRACK_SPEED_FRACTION * speed <= g.speed_mps < fast_mps
            or g.distance_m > ALONE_RANGE_FACTOR * o.mode_radius_m
        ):
            continue
        course = math.atan2(o.vy_mps, o.vx_mps)
        if angle_diff(psi_pf, course) <= 0.0:
            continue  # not closing on its track from its port side
        ahead, starboard = _track_frame(x, y, o)
        if ahead <= 0.0 or starboard >= 0.0:
            continue
        recip = math.remainder(course + math.pi, 2.0 * math.pi)
        vn, ve = _ground_ne(psi_pf, water, current)
        lateral = (ve * o.vx_mps - vn * o.vy_mps) / g.speed_mps  # towards its starboard side
        if lateral <= 0.0:
            continue
        keep = (1.0 + EVASION_MARGIN_FRACTION) * o.safe_radius_m
        t_cross = -starboard / lateral
        along = (vn * o.vx_mps + ve * o.vy_mps) / g.speed_mps - g.speed_mps
        if (
            abs(_signed_miss(x, y, psi_pf, water, current, o)) >= keep
            and not 0.0 < ahead + along * t_cross < o.mode_radius_m
        ):
            continue  # the path heading passes clear and crosses its track astern or beyond
            # R_m ahead of it
        if i not in latched:
            if abs(_signed_miss(x, y, psi, water, current, o)) >= keep:
                continue  # no risk of collision at the present heading
            to_engage = (g.distance_m - o.mode_radius_m) / (speed + g.speed_mps)
            if t_cross > max(to_engage, 0.0) + lead_s:
                continue
            vn, ve = _ground_ne(psi, water, current)
            now = (ve * o.vx_mps - vn * o.vy_mps) / g.speed_mps
            if -starboard <= now * (lead_s + abs(angle_diff(recip, psi)) / max_yaw_radps):
                continue  # too late: the turn would carry the own ship across anyway
        kept.add(i)
        psi_pf = recip
    return psi_pf, frozenset(kept)


def _ground_ne(
    psi: float, water: tuple[float, float], current: tuple[float, float]
) -> tuple[float, float]:
    """The own velocity over ground (north, east) at heading ``psi``: the water-relative
    surge and sway ``water`` turned to it plus the current."""
    c, s = math.cos(psi), math.sin(psi)
    return water[0] * c - water[1] * s + current[0], water[0] * s + water[1] * c + current[1]


def _track_frame(x: float, y: float, o: ObstacleState) -> tuple[float, float]:
    """The own position in the target's track frame: distance ahead of it along its course
    over ground and to its starboard side [m] (item 22)."""
    speed = math.hypot(o.vx_mps, o.vy_mps)
    if speed == 0.0:
        return 0.0, 0.0
    cx, cy = o.vx_mps / speed, o.vy_mps / speed
    dx, dy = x - o.x_m, y - o.y_m
    return dx * cx + dy * cy, dy * cx - dx * cy


def _opening(x: float, y: float, psi: float, speed: float, beta: float, o: ObstacleState) -> float:
    """``d sigma / dt`` sign at the present heading (>= 0: past the CPA)."""
    wx, wy = _rel_velocity(psi, speed, beta, o)
    return (x - o.x_m) * wx + (y - o.y_m) * wy
