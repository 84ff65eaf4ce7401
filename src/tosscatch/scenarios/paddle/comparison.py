"""The comparison with the paper: notes whose every sentence is computed from the run.

:func:`comparison_facts` extracts from a :class:`~tosscatch.scenarios.paddle.PaddleRun` the
measured numbers the notes depend on; :func:`paddle_notes` turns them into sentences,
branching on them: when the data say the opposite of the paper (or of what the default run
finds), the note says the opposite. The only fixed sentences are the interpretations the
scenario assumes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from tosscatch.scenarios.paddle.flexibility import Limiting
from tosscatch.scenarios.paddle.methods import WorkspaceError
from tosscatch.scenarios.paddle.paper import PAPER
from tosscatch.scenarios.paddle.status import OPTIMISED_CASES, STUDIES, STUDY_CASES

if TYPE_CHECKING:
    from tosscatch.scenarios.paddle.run import PaddleRun

__all__ = ["CaseFacts", "ComparisonFacts", "comparison_facts", "paddle_notes"]

Violations = Mapping[str, Mapping[str, float | str]]

KINEMATIC = ("q1", "q2", "q3", "qdot1", "qdot2")
DYNAMIC = ("tau1", "tau2")
#: Lowest q3 over a Fig. 5 sweep varying by less than this counts as rate independent [m]
#: (0.1 mm: a hundred times the RK4 workspace error the paper reports, Schill Sec. IV-C).
RATE_INDEPENDENT_TOL_M = 1e-4
#: A fit of the heading scan "locates" the discrepancy when its RMS error is below this
#: fraction of the configured heading's.
FIT_RATIO = 0.5
_STUDY_NAMES = {"gamma": "gamma_rel", "v0": "v0", "d": "d"}
_UNITS = {"q3": ("cm", 100.0), "qdot1": ("rad/s", 1.0), "qdot2": ("rad/s", 1.0)}


@dataclass(frozen=True)
class CaseFacts:
    """What the notes use of one case.

    Attributes:
        name: ``"S1a"`` ... ``"S3b"``.
        feasible: every constraint holds.
        violations: ``ConstraintLimits.violation_report`` of its trajectory.
        max_abs_torque_Nm: peak ``|tau1|``, ``|tau2|`` [N m].
        min_margin: least normalised margin of the optimum (None for S1).
        starts: SLSQP starts (None for S1).
        k: optimised gradient gain (S3 only) [m^2/s].
        paper_violations: the same report for the paper's ``c*`` on our model (None for S1).
    """

    name: str
    feasible: bool
    violations: Violations
    max_abs_torque_Nm: tuple[float, float]
    min_margin: float | None = None
    starts: int | None = None
    k: float | None = None
    paper_violations: Violations | None = None


@dataclass(frozen=True)
class ComparisonFacts:
    """The measured numbers the notes branch on.

    Attributes:
        virtual_joint_angle_deg: the assumed paddle direction [deg].
        tau_limit_Nm: largest torque magnitude allowed [N m].
        cases: ``"S1a"`` ... ``"S3b"`` -> its facts.
        fig5_lowest_q3_m: lowest ``q3`` of each trajectory of the Fig. 5 sweep (S2a) [m].
        empty_studies: S2 case -> the studies (``gamma_rel``, ``v0``, ``d``) with no
            feasible grid point.
        configured_heading_deg, best_heading_deg: heading of the configured task and of the
            scan's best fit [deg]; ``configured_rms``, ``best_rms`` their RMS errors [rad/s].
        scan_deg: first and last heading of the scan [deg]; ``scan_step_deg`` its step.
        paper_s2a_at_best_feasible: the paper's ``c*_S2a`` is feasible at the best heading.
        paper_s2a_at_best_q3_range_m: its ``q3`` range there [m].
        gamma_s2b_g: the S2b ``gamma_rel`` interval [g] (None: no feasible point).
        gamma_s2b_limiting: what limits its ends.
        experiment_workspace: the RK4 workspace errors of the experiment's reference [m].
    """

    virtual_joint_angle_deg: float
    tau_limit_Nm: float
    cases: Mapping[str, CaseFacts]
    fig5_lowest_q3_m: Sequence[float]
    empty_studies: Mapping[str, Sequence[str]]
    configured_heading_deg: float
    configured_rms: float
    best_heading_deg: float
    best_rms: float
    scan_deg: tuple[float, float]
    scan_step_deg: float
    paper_s2a_at_best_feasible: bool
    paper_s2a_at_best_q3_range_m: tuple[float, float]
    gamma_s2b_g: tuple[float, float] | None
    gamma_s2b_limiting: Limiting | None
    experiment_workspace: WorkspaceError


def comparison_facts(run: PaddleRun) -> ComparisonFacts:
    """The facts of a run."""
    cases = {}
    for name, c in run.methods.cases.items():
        opt = c.optimisation
        tau = c.trajectory.max_abs_torque
        cases[name] = CaseFacts(
            name=name,
            feasible=c.feasible,
            violations=c.violations,
            max_abs_torque_Nm=(float(tau[0]), float(tau[1])),
            min_margin=None if opt is None else opt.min_margin,
            starts=None if opt is None else opt.starts,
            k=opt.params.k if opt is not None and name[:2] == "S3" else None,
            paper_violations=c.paper_violations,
        )
    studies = run.flexibility.studies
    empty: dict[str, list[str]] = {
        case: [_STUDY_NAMES[k] for k in STUDIES if studies[k][case].interval.interval is None]
        for case in STUDY_CASES
    }
    cons = run.consistency
    s2a = cons.paper_c_at_best["S2a"]
    gamma = studies["gamma"].get("S2b")
    t = run.config.task
    return ComparisonFacts(
        virtual_joint_angle_deg=t.virtual_joint_angle_deg,
        tau_limit_Nm=max(abs(t.tau_limits[0]), abs(t.tau_limits[1])),
        cases=cases,
        fig5_lowest_q3_m=[tr.q3_range[0] for tr in run.flexibility.fig5.values()],
        empty_studies=empty,
        configured_heading_deg=cons.configured.heading_deg,
        configured_rms=cons.configured.rms_error,
        best_heading_deg=cons.best.heading_deg,
        best_rms=cons.best.rms_error,
        scan_deg=(cons.scan_deg[0], cons.scan_deg[1]),
        scan_step_deg=cons.scan_deg[2],
        paper_s2a_at_best_feasible=s2a.feasible,
        paper_s2a_at_best_q3_range_m=s2a.q3_range,
        gamma_s2b_g=None if gamma is None else gamma.interval.interval,
        gamma_s2b_limiting=None if gamma is None else gamma.limiting,
        experiment_workspace=run.experiment.workspace_error,
    )


def _join(names: Sequence[str]) -> str:
    names = list(names)
    if not names:
        return "none"
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def violation_text(violations: Violations) -> str:
    """One clause per violated constraint: worst value, limit, excess and when."""
    parts = []
    for name, r in violations.items():
        if r["side"] == "non-finite":
            parts.append(f"{name} not finite")
            continue
        unit, scale = _UNITS.get(name, ("N m" if name.startswith("tau") else "rad", 1.0))
        worst, limit = float(r["worst"]), float(r["limit"])
        excess, share = float(r["excess"]), float(r["excess_normalized"])
        parts.append(
            f"{name} reaches {scale * worst:.3g} {unit} against its {r['side']} limit "
            f"{scale * limit:.3g} {unit} (by {scale * excess:.2g} {unit} = "
            f"{100 * share:.1f} % of its range; outside for t in "
            f"[{1e3 * float(r['t_first']):.0f}, {1e3 * float(r['t_last']):.0f}] ms)"
        )
    return "; ".join(parts) if parts else "none"


def _cause(case: CaseFacts, tau_limit: float) -> str:
    """Kinematic, dynamic or both, from the constraints the optimum violates."""
    kin = [n for n in case.violations if n in KINEMATIC]
    dyn = [n for n in case.violations if n in DYNAMIC]
    tau = max(case.max_abs_torque_Nm)
    if kin and not dyn:
        return (
            f"The failure is kinematic: the optimum violates only {_join(kin)} and the "
            f"torques stay below {tau:.0f} N m (limit {tau_limit:.0f} N m), so no torque model or "
            "drive-train inertia changes it"
        )
    if dyn and not kin:
        return (
            f"The failure is dynamic: the optimum violates only {_join(dyn)} (peak {tau:.0f} N m "
            f"against {tau_limit:.0f} N m), so the torque model (and task.rotor_inertia) "
            "decides it"
        )
    if kin and dyn:
        return (
            f"The failure is both kinematic ({_join(kin)}) and dynamic ({_join(dyn)}, peak "
            f"{tau:.0f} N m against {tau_limit:.0f} N m)"
        )
    return "No constraint report explains it"


def _rate_clause(facts: ComparisonFacts) -> str:
    """Whether the Fig. 5 sweep (S2a) shows the q3 excursion independent of gamma_rel."""
    lows = facts.fig5_lowest_q3_m
    if len(lows) < 2:
        return ""
    lo, hi = 100 * min(lows), 100 * max(lows)
    if max(lows) - min(lows) <= RATE_INDEPENDENT_TOL_M:
        return (
            f"; the Fig. 5 sweep finds S2 rate independent here (lowest q3 {lo:.3g} to "
            f"{hi:.3g} cm for every gamma_rel: q(x1) is fixed by the path geometry), so no "
            "gamma_rel removes the q3 excursion"
        )
    return (
        f"; the Fig. 5 sweep finds the lowest q3 varying with gamma_rel ({lo:.3g} to "
        f"{hi:.3g} cm), so S2 is not rate independent on this task"
    )


def _gradient_clause(s3: CaseFacts, s2: CaseFacts) -> str:
    """Whether S3's gradient term improves on S2 of the same paddle length (least margin)."""
    if s3.min_margin is None or s2.min_margin is None:
        return ""
    k = s3.k if s3.k is not None else 0.0
    if s3.min_margin > s2.min_margin + 1e-9:
        return (
            f"; the gradient term raises the least normalised margin from "
            f"{s2.min_margin:.3g} ({s2.name}) to {s3.min_margin:.3g} (optimised k = {k:.3g}), "
            "but not to feasibility"
        )
    return (
        f"; the gradient term does not help: least normalised margin {s3.min_margin:.3g} "
        f"against {s2.min_margin:.3g} for {s2.name} (optimised k = {k:.3g})"
    )


def _infeasible_note(facts: ComparisonFacts, case: CaseFacts) -> str:
    paper = (
        "not simulated" if case.paper_violations is None else violation_text(case.paper_violations)
    )
    margin = case.min_margin if case.min_margin is not None else float("nan")
    text = (
        f"{case.name}: no feasible c on our model. The optimisation ({case.starts} SLSQP "
        f"start{'' if case.starts == 1 else 's'}, then the least-infeasible search) ends at "
        f"min normalised margin {margin:.3g}: {violation_text(case.violations)}. The paper's "
        f"own c* on our model: {paper}. {_cause(case, facts.tau_limit_Nm)}"
    )
    if case.name == "S2a":  # the Fig. 5 sweep uses the S2a solution
        text += _rate_clause(facts)
    if case.name[:2] == "S3":
        s2 = facts.cases.get("S2" + case.name[2])
        if s2 is not None:
            text += _gradient_clause(case, s2)
    text += "."
    empty = facts.empty_studies.get(case.name, ())
    if empty:
        text += f" The {', '.join(empty)} studies of {case.name} find no feasible grid point."
    return text


def _consistency_note(facts: ComparisonFacts) -> str:
    cfg, best = facts.configured_heading_deg, facts.best_heading_deg
    head = (
        "Consistency with the paper (diagnostic, no default changed): with the paper's own c*, "
        f"our lowest joint velocities differ from the published ones ({facts.scan_deg[0]:.0f} "
        f"to {facts.scan_deg[1]:.0f} deg heading scan) by {facts.configured_rms:.2f} rad/s RMS "
        f"at the configured heading {cfg:.1f} deg"
    )
    infeasible = [c for c in OPTIMISED_CASES if c in facts.cases and not facts.cases[c].feasible]
    on_task = (
        f"on which {_join(infeasible)} have no feasible c"
        if infeasible
        else "on which every optimised case is feasible"
    )
    if abs(best - cfg) < 0.5 * facts.scan_step_deg:
        return head + f", the best fit of the scan: the published numbers fit this task, {on_task}."
    lo, hi = facts.paper_s2a_at_best_q3_range_m
    s2a = "feasible" if facts.paper_s2a_at_best_feasible else "still infeasible"
    text = (
        head + f", and by {facts.best_rms:.3f} rad/s at {best:.2f} deg, where the paper's "
        f"c*_S2a is {s2a} (q3 in [{100 * lo:.3g}, {100 * hi:.3g}] cm)."
    )
    if not facts.best_rms < FIT_RATIO * facts.configured_rms:
        return text + (
            " The scan does not single out another heading (the fit improves by less than "
            f"a factor {1 / FIT_RATIO:g}); the configured task, {on_task}, is kept."
        )
    shape = "shallower" if abs(best) < abs(cfg) else "steeper"
    return text + (
        f" The published S2/S3 numbers thus fit a path about {abs(cfg - best):.1f} deg "
        f"{shape} at x0 than the configured one (or another unreported difference in the task "
        f"geometry) rather than the configured task, {on_task}."
    )


def _s1_note(facts: ComparisonFacts) -> str | None:
    """S1 against the paper's Fig. 4, which shows S1 violating velocity and torque limits."""
    s1 = [facts.cases[c] for c in ("S1a", "S1b") if c in facts.cases]
    if not s1:
        return None
    fast = [c.name for c in s1 if any(n in c.violations for n in ("qdot1", "qdot2"))]
    strong = [c.name for c in s1 if any(n in c.violations for n in DYNAMIC)]
    if len(fast) == len(s1):
        speed = f"{_join(fast)} violate the velocity limits, as in the paper's Fig. 4"
    elif fast:
        speed = (
            f"only {_join(fast)} violates the velocity limits (the paper's Fig. 4 shows both "
            "cases violating them)"
        )
    else:
        speed = "S1 stays within the velocity limits, unlike the paper's Fig. 4"
    peaks = ", ".join(f"{c.name}: {max(c.max_abs_torque_Nm):.1f} N m" for c in s1)
    if len(strong) == len(s1):
        torque = f"its peak torques ({peaks}) exceed the torque limit, as in the paper's Fig. 4"
    elif strong:
        torque = (
            f"of its peak torques ({peaks}) only {_join(strong)} exceeds the torque limit "
            f"{facts.tau_limit_Nm:.0f} N m, whereas the paper's Fig. 4 shows torque violations "
            "in both"
        )
    else:
        torque = (
            f"on our model its peak torques ({peaks}) stay below the torque limit "
            f"{facts.tau_limit_Nm:.0f} N m, whereas the paper's Fig. 4 shows torque violations"
        )
    return f"S1: {speed}; {torque}."


def _gamma_note(facts: ComparisonFacts) -> str | None:
    paper = PAPER["gamma_rel_feasible_g"]["S2b"]
    interval, lim = facts.gamma_s2b_g, facts.gamma_s2b_limiting
    if interval is None or lim is None:
        return f"S2b has no feasible gamma_rel on our model (paper [{paper[0]}, {paper[1]}] g)."

    def by(names: Sequence[str] | None, paper_name: str) -> str:
        if names is None:
            return "the search grid end"
        said = "/".join(names) or "none"
        return f"{said} ({'as in the paper' if paper_name in names else 'paper: ' + paper_name})"

    text = (
        f"S2b gamma_rel interval [{interval[0]:.2f}, {interval[1]:.2f}] g (paper "
        f"[{paper[0]}, {paper[1]}] g): the upper end is set by {by(lim.upper, 'tau1')}, the "
        f"lower end by {by(lim.lower, 'q3')}."
    )
    upper_torque = lim.upper is not None and any(n in DYNAMIC for n in lim.upper)
    s1_torque = any(
        any(n in DYNAMIC for n in facts.cases[c].violations)
        for c in ("S1a", "S1b")
        if c in facts.cases
    )
    if not upper_torque and not s1_torque:
        text += (
            " Our model's torques are lower than the paper's: neither S1 nor this end reaches "
            "a torque limit where the paper's do; Table I lists link data only, and a "
            "drive-train inertia (task.rotor_inertia) raises them."
        )
    return text


def _workspace_note(facts: ComparisonFacts) -> str:
    paper = PAPER["planner_workspace_error_m"]
    e = facts.experiment_workspace

    def vs(x: float) -> str:
        return f"{x:.2g} m ({x / paper:.2g} x the paper's {paper:g} m)"

    return (
        "Workspace error of the fixed-step RK4 (1 ms) on the experiment's ramp: planner and "
        f"joints integrated as one ODE {vs(e.coupled_rk4_m)}; as two separate loops (half-step "
        f"task velocity from the mean of two planner samples) {vs(e.decoupled_rk4_m)}."
    )


def paddle_notes(facts: ComparisonFacts) -> list[str]:
    """The notes of ``summary.json`` (see the module docstring)."""
    notes = [
        "W is only defined up to scale (J_W(sW) = J_W(W)); c is reported with W11 = 1 and the "
        "paper's c is compared through its normalised weights.",
        "Interpretations: the task is the paddle contact point, a virtual prismatic joint "
        f"q3 in [0, Q3max] along link 2 (psi = {facts.virtual_joint_angle_deg} deg); c[0] = "
        "q3(t0) and q_m(t0) is the overarm (q2 < 0) inverse kinematics of x0 at q3(t0); "
        "xi_1 = -v; Zghal's barrier (u-l)^2/(4(u-h)(h-l)) for the garbled eq. (9); "
        "constraints checked at every dt sample.",
    ]
    for name in OPTIMISED_CASES:
        case = facts.cases.get(name)
        if case is not None and not case.feasible:
            notes.append(_infeasible_note(facts, case))
    notes.append(_consistency_note(facts))
    for note in (_s1_note(facts), _gamma_note(facts)):
        if note is not None:
            notes.append(note)
    notes.append(_workspace_note(facts))
    return notes
