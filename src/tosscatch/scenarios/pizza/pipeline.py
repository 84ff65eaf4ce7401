"""The pizza scenario as a pipeline of phases (Satici Sec. VII), on one clock from the toss.

::

    PizzaConfig ──validate once──► toss_phase(TossSetup) ──TossResult──┐
                                                                      ▼ release
                          flight_phase(FlightSetup, TossResult) ──FlightResult──┐
                                                                               ▼ t_f
                  absorb_phase(AbsorbSetup, arm at contact) ──AbsorbResult (matched mode)
                                                                               ▼
                 catch_phase(CatchSetup, TossResult, FlightResult, AbsorbResult) ──CatchResult
                                                                               ▼
                      PizzaResult (headline status, statuses.py) ──► serialise ──► run folder

A phase that cannot run (no release, no t_f) ends the pipeline; the headline status is the
first failed phase's (:func:`~tosscatch.scenarios.pizza.statuses.headline_status`). A new
phase is a function from a frozen input to a frozen result, added to :func:`run_pizza`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from tosscatch.bodies.dough import Dough
from tosscatch.robots import Robot
from tosscatch.scenarios.pizza.absorb import AbsorbResult, AbsorbSetup, absorb_phase
from tosscatch.scenarios.pizza.catch import CatchResult, CatchSetup, catch_phase
from tosscatch.scenarios.pizza.config import PizzaConfig, TossSetup, ensure_config, make_dough
from tosscatch.scenarios.pizza.flight import FlightResult, FlightSetup, flight_phase
from tosscatch.scenarios.pizza.planned_toss import planned_toss_phase
from tosscatch.scenarios.pizza.result import PizzaResult, Timing
from tosscatch.scenarios.pizza.statuses import (
    TOSS_MODEL_FAILURES,
    CatchStatus,
    RunStatus,
    headline_status,
)
from tosscatch.scenarios.pizza.toss import TossResult, make_toss_grasp, toss_phase
from tosscatch.sim.profiling import SectionClock

__all__ = ["ProgressFn", "run_pizza"]

ProgressFn = Callable[[float, str], None]

_SECTIONS = ["toss", "flight", "sensing", "planning", "control", "dynamics", "absorb"]


def run_pizza(config: object = None, *, progress: ProgressFn | None = None) -> PizzaResult:
    """Run the full pizza scenario (module docstring) and return its result.

    Args:
        config: a :class:`PizzaConfig` (validated here, the API boundary); ``None`` runs
            the defaults.
        progress: called as ``progress(fraction, note)`` with the share of the expected
            simulated time done.

    Returns:
        A :class:`PizzaResult`; a dough that cannot be caught is a status, not an exception.

    Raises:
        ConfigError: ``config`` is not a :class:`PizzaConfig`, or a parameter is out of
            range (naming the dotted field).
    """
    cfg = ensure_config(config)
    clock = SectionClock(_SECTIONS)
    report = progress if progress is not None else (lambda fraction, note: None)
    robot = cfg.arm()  # the config's robot (validated above)
    expected = 0.08 + 2.0 * math.sqrt(2.0 * cfg.toss.h_d / cfg.gravity)  # [s]

    t0 = clock.now()
    toss_fn = planned_phase if cfg.toss.mode == "planned" else toss_phase
    toss = toss_fn(
        cfg.toss_setup(),
        robot,
        make_dough(cfg.dough),
        progress=lambda t: report(t / expected, "toss"),
    )
    clock.add("toss", t0)
    if toss.release is None:
        reason = f"the toss ended with status {toss.status!r}"
        return _result(cfg, robot, clock, (toss, None, None), ("toss_failed", reason))
    flight = flight_phase(FlightSetup.of(cfg), robot, toss, clock, report, expected)
    catch, absorb = None, None
    if flight.status == "reached_t_f":
        t0 = clock.now()
        absorb = _absorb(cfg, robot, flight)
        clock.add("absorb", t0)
        catch = catch_phase(CatchSetup.of(cfg), robot, toss, flight, absorb)
    result = _result(cfg, robot, clock, (toss, flight, catch), _headline(toss, flight, catch))
    return replace(result, absorb=absorb)


def planned_phase(
    setup: TossSetup,
    robot: Robot,
    dough: Dough,
    *,
    progress: Callable[[float], None] | None = None,
) -> TossResult:
    """The planned toss phase's pipeline result (:mod:`.planned_toss`)."""
    return planned_toss_phase(setup, robot, dough, progress=progress)[0]


def _absorb(cfg: PizzaConfig, robot: Robot, flight: FlightResult) -> AbsorbResult | None:
    """The absorb phase from the arm at contact (matched mode only: a ``stop`` catch's impact
    is beyond the rigid grasp, :mod:`.absorb`)."""
    if cfg.catch.mode != "matched" or flight.truth_at_t_f is None:
        return None
    grasp = make_toss_grasp(cfg, flight.dough)
    return absorb_phase(
        AbsorbSetup.of(cfg), robot, flight.dough, grasp, flight.arm.q[-1], flight.arm.qdot[-1],
        flight.t_f, flight.truth_at_t_f,
    )  # fmt: skip


def _headline(
    toss: TossResult, flight: FlightResult, catch: CatchResult | None
) -> tuple[RunStatus, str]:
    """The run's status and reason from its phases' (:mod:`.statuses`)."""
    if catch is not None:
        later: CatchStatus = catch.outcome  # whether the catch holds the dough (issue 14)
        reason = catch.outcome_reason
    else:
        assert flight.status != "reached_t_f"
        later, reason = flight.status, flight.reason
    status = headline_status(toss.status, later)
    if toss.status in TOSS_MODEL_FAILURES:
        reason = (
            f"the toss released the dough outside its model (toss status {toss.status!r}); "
            f"the flight and catch ran on: {later}: {reason}"
        )
    return status, reason


def _result(
    config: PizzaConfig,
    robot: Robot,
    clock: SectionClock,
    phases: tuple[TossResult, FlightResult | None, CatchResult | None],
    headline: tuple[RunStatus, str],
) -> PizzaResult:
    toss, flight, catch = phases
    wall = clock.total()
    t_end = (
        float(flight.arm.t[-1]) if flight is not None and flight.arm.t.size else float(toss.t[-1])
    )
    sim_time = t_end - float(toss.t[0])
    timing = Timing(
        wall_s=wall,
        simulated_s=sim_time,
        real_time_factor=sim_time / wall if wall > 0 else math.inf,
        seconds=dict(clock.seconds),
        shares=clock.shares(),
        control_rate_hz=config.catch.control_rate,
        integrator=config.catch.integrator,
    )
    return PizzaResult(
        status=headline[0], reason=headline[1], config=config, robot=robot, toss=toss,
        flight=flight, catch=catch, timing=timing,
    )  # fmt: skip
