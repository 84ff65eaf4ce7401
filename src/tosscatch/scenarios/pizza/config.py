"""Configuration of the pizza scenario (Satici Sec. VII): defaults, ranges, validation.

Every value the paper does not give is an assumption, stated here with its reasoning and
written into every run summary (``dataclasses.asdict``). A TOML file overrides any subset
by the same names (:func:`tosscatch.config.apply_overrides`), e.g.::

    gravity = 9.81
    [dough]
    mass = 0.3
    [toss]
    h_d = 0.6
    release_tolerance = 0.02

==========================  ======================  ==========================================
field                       default                 source / reasoning
==========================  ======================  ==========================================
gravity                     9.81 m/s^2              Satici eq. (7), gamma ~ 9.81
l_h                         0.025 m                 assumed: tool origin (palm) to the dough's
                                                    centre of mass along the tool z-axis:
                                                    fingertips 0.02 m above the palm plus half
                                                    the dough thickness; the catch planner
                                                    uses the same value (Satici Sec. V-B)
robot                       "rodyman"               the arm: rodyman, panda, ur5,
                                                    talos_left_arm or a .urdf path, with a
                                                    ``[robot]`` table for a URDF's ee_frame,
                                                    mounting, tool, fingertips, home and
                                                    missing limits (:class:`RobotParams`,
                                                    :mod:`tosscatch.scenarios.pizza.arm`)
q0                          the arm's toss start    assumed, palm up: for RoDyMan the IK
                                                    start below, for a catalogue arm its
                                                    home configuration
dough.mass                  0.4 kg                  assumed: a pizza dough ball (~400 g)
dough.radius                0.15 m                  assumed: a 30 cm pizza
dough.thickness             0.01 m                  assumed: 1 cm disc
dough.shape                 "spin_stretch"          :class:`~tosscatch.bodies.shape.
                                                    SpinStretchShape` from the release on
                                                    (held constant in the hand); or "constant"
dough.stretch               1.1                     r_inf / r0 of the stretch law (assumed)
dough.stretch_time          0.5 s                   its time constant (assumed)
fingers.count               3                       Satici Sec. VII: k = 3
fingers.radius_fraction     0.6                     assumed: contacts at 0.6 r under the dough
fingers.phase_deg           90 deg                  finger 1 on the dough's +y axis (assumed)
fingers.mu                  0.8                     assumed Coulomb coefficient, dough on a
                                                    hand (floury dough on skin: 0.5-1)
fingers.torsional_friction  0.005 m                 assumed: (2/3) mu a for a contact patch of
                                                    radius a ~ 1 cm (soft finger)
fingers.min_normal_force    0 N                     assumed: the cones' apex; the least normal
                                                    force a finger may apply (toss.mu_required)
toss.h_d                    0.5 m                   Satici Sec. VII
toss.n_d                    5                       Satici Sec. VII
toss.twist_perturbation     [0.1, -0.1, 0, 0.75,    Satici Sec. VII: the commanded twist is the
                            -0.5, 0]                desired one plus this (body, [v; w])
toss.K_d                    95 I6 [1/s]             chosen so that the toss lasts 0.080 s, as
                                                    in Satici Sec. VII, with the tolerance below
toss.release_tolerance      0.025                   release when |V_so - V_so,d| (2-norm of
                                                    [m/s; rad/s]) is below it: 0.05 % of the
                                                    largest entry 49.199 rad/s
toss.control_rate           1000 Hz                 1 kHz control (assumed: a typical torque loop)
toss.substeps               2 (paper), 1 (planned)  RKMK4 steps per control period: keeps
                                                    the drift of one step below 1e-8; the
                                                    planned toss's accelerations are ten
                                                    times smaller: against 2 substeps, 1
                                                    moves its release twist by 1e-7 and its
                                                    limit usage by 4e-8 (measured on the
                                                    default run) at 3/4 of the cost
toss.max_duration           0.5 s                   give up (status ``not_released``) after it
                                                    (the paper's law; a plan has its own
                                                    duration bounds)
toss.hold_compensation      true                    evaluate eq. (16) at the state predicted
                                                    half a control period ahead (see
                                                    :mod:`tosscatch.scenarios.pizza.toss`)
toss.mode                   "planned" (pizza run)   "planned": :func:`~tosscatch.planning.toss.
                            "paper" (toss, preset)  plan_toss` tracked with the plan as feed-
                                                    forward, the brake executed; "paper": the
                                                    paper's law from rest
toss.h_d, toss.n_d          0.037 m, 1.5 (planned)  the nearest feasible target to the paper's
                                                    on the feasibility map (PLANNED_TARGET)
toss.brake_margin           0.5                     :mod:`tosscatch.planning.toss.release`
toss.finger_opening_time    0.02 s                  :mod:`tosscatch.planning.toss.release`
preset                      "default"               "paper": the paper's idealised toss
aero.enabled                true                    the true flight in air; false: the
                                                    paper's vacuum (Satici Sec. V-B)
aero.air_density            1.225 kg/m^3            ISA sea level, 15 C
aero.c_d0                   0.08                    assumed edge-on drag: skin friction plus
                                                    the 1 cm edge; the zero-incidence frisbee
                                                    drag of Hummel and Hubbard (2002) and
                                                    Potts and Crowther (2002) is of this order
aero.c_d90                  1.17                    face-on drag of a circular disc, Hoerner
                                                    (1965), Fluid-Dynamic Drag, ch. 3
aero.c_l_alpha              2.0 1/rad               low-aspect-ratio lift slope pi AR / 2 of
                                                    a disc (AR = 4 / pi); Hummel (2003)
                                                    identified about 1.9 for a frisbee
aero.c_m_alpha              0.5 1/rad               centre of pressure at the quarter chord:
                                                    c_l_alpha / 4 (thin-plate theory; Hummel
                                                    2003: about 0.43 for a frisbee)
aero.c_m_q                  -0.014                  transverse-rotation damping, order of
                                                    Hummel (2003)
aero.c_n_r                  -3.4e-5                 spin damping, order of Hummel (2003)
aero.wind                   [0, 0, 0] m/s           steady wind, world (assumed: still air)
aero.coefficient_std        0.2                     the estimator's prior std of c_d0, c_d90
                                                    and c_l_alpha, as a fraction of their
                                                    values (assumed: a floury, floppy dough
                                                    is no wind-tunnel plate)
release.sigma_p             0.001 m                 assumed: what the arm knows about the
                                                    dough's release state (joint encoders and
                                                    kinematics; the dough is held until the
                                                    release): std per axis of the position,
release.sigma_v             0.02 m/s                of the velocity,
release.sigma_deg           0.5 deg                 of the orientation
release.sigma_omega         0.5 rad/s               and of the angular velocity; the flight
                                                    estimator starts from this state
==========================  ======================  ==========================================

The aerodynamic model and its derivation are in :mod:`tosscatch.bodies.aero`. The table
with one row per key (meaning, unit, range, source), which ``--print-config`` prints and the
tests hold complete, is :data:`tosscatch.scenarios.pizza.parameters.PIZZA_PARAMETERS`; the
reasoning above is the long form of its sources.

Valid ranges (:data:`RANGES`; ``validate()`` refuses anything else, naming the key). The
physical ones span a pizza dough, a hand and a throw with a wide margin; the size-like ones,
with the two step budgets below, bound a run's time and memory before it starts.

=============================  ======================  ====================================
key                            range                   note
=============================  ======================  ====================================
gravity                        [0.1, 100] m/s^2        Moon to 10 g
l_h                            [0.001, 0.5] m
q0                             [-2 pi, 2 pi] rad       each of the arm's n entries, and
                                                       within its position limits
dough.mass                     [0.001, 10] kg
dough.radius                   [0.01, 1] m
dough.thickness                [0.0001, 0.1] m         and at most ``dough.radius``
dough.stretch                  [0.5, 5]
dough.stretch_time             [0.001, 100] s
fingers.count                  1 ... 12                an integer
fingers.radius_fraction        (0, 1]
fingers.phase_deg              [-360, 360] deg
fingers.mu                     [0.01, 10]              below, the force distribution is
                                                       numerically singular
fingers.torsional_friction     [0.0001, 0.1] m         likewise
fingers.min_normal_force       [0, 100] N
toss.h_d                       [0.01, 5] m
toss.n_d                       [0, 50]
toss.twist_perturbation        [-100, 100]             each entry [m/s, rad/s]
toss.K_d                       SPD, eigenvalues        [1/s]
                               <= 10000
toss.release_tolerance         [1e-09, 100]            [m/s, rad/s]
toss.control_rate              [100, 100000] Hz
toss.substeps                  1 ... 1000              an integer
toss.max_duration              [0.001, 10] s
toss.mode                      "planned" | "paper"
toss.brake_margin              [0.01, 5]
toss.finger_opening_time       [0, 0.5] s
preset                         "default" | "paper"
camera.rate                    [1, 100000] Hz          and at most ``catch.control_rate``
camera.sigma_p                 [1e-06, 0.1] m
camera.sigma_deg               [0.0001, 30] deg
camera.sigma_radius            [1e-06, 0.1] m          and at most ``dough.radius / 10``,
                                                       so that a measured radius is never
                                                       negative (a 10-sigma event)
catch.k_R                      [0.001, 10000] 1/s
catch.k_p                      [0.001, 10000] 1/s
catch.k_d                      [0.001, 10000] 1/s
catch.k_n                      [0, 1000] N m
catch.k_v                      [0, 10000] 1/s
catch.alpha                    (0, 1)
catch.control_rate             [100, 100000] Hz
catch.gradient_period          [1e-05, 1] s
catch.min_frames               2 ... 1000              an integer
catch.replan_cutoff            [0, 10] s
catch.replan_tolerance         [0, 0.1] m              0: replan at every accepted frame
catch.max_flight_time          [0.01, 10] s            the planner searches from 1 ms on
catch.reach_fraction           (0, 1]
catch.reach_torque_usage       [0.01, 100]             the torque edge of the catch window
catch.position_tolerance       [1e-06, 1] m
catch.angle_tolerance_deg      [0.0001, 90] deg
catch.mode                     matched | stop          matched: the palm moves with the dough
catch.approach_margin          [0, 0.1] m
catch.contact_window           [0, 1] s
catch.approach_margin_sigma    [0, 5]
catch.landing                  on | off                on: the plan ends matched a gap below
                                                       the dough, then the hand closes it
catch.landing_gap              [0, 0.02] m
catch.landing_speed            [0.001, 0.5] m/s
catch.landing_ramp             [0, 0.5] s
catch.landing_hold_sigma       [0, 5]
catch.touch_speed_max          [0, 1] m/s              0: a touch before matching collides
catch.palm_radius              [0, 0.5] m
catch.finger_close_time        [0, 0.5] s
catch.absorb_duration          [0.01, 5] s
catch.absorb_friction_safety   [1, 5]
catch.hold_time                [0, 5] s
catch.rest_speed               [1e-06, 1]              [m/s, rad/s]
aero.air_density               [0, 10] kg/m^3          0: a vacuum (as aero.enabled = false)
aero.c_d0                      [0, 2]
aero.c_d90                     [0, 5]                  and at least ``aero.c_d0``
aero.c_l_alpha                 [-10, 10] 1/rad
aero.c_m_alpha                 [-5, 5] 1/rad
aero.c_m_q                     [-10, 10]
aero.c_n_r                     [-10, 10]
aero.wind                      [-50, 50] m/s           each entry
aero.coefficient_std           [0, 1]
release.sigma_p                [1e-06, 0.1] m
release.sigma_v                [1e-06, 10] m/s
release.sigma_deg              [0.0001, 30] deg
release.sigma_omega            [1e-06, 100] rad/s
seed                           0 ... 2^63 - 1          an integer
=============================  ======================  ====================================

Step budgets: a toss integrates at most ``ceil(toss.max_duration * toss.control_rate) *
toss.substeps`` steps, which must not exceed :data:`MAX_TOSS_STEPS` (100,000; the default is
1,000), and a catch runs at most ``ceil(catch.max_flight_time * catch.control_rate)`` control
periods, at most :data:`MAX_CATCH_STEPS` (100,000; the default is 2,000, and the log takes
about 0.4 kB per period). A run beyond either is refused before it starts, naming the key
that was changed from its default.

Initial arm configuration ``q0``: the arm of :func:`~tosscatch.robots.rodyman_right_arm`
palm up (tool z-axis vertical) with the tool origin at ``[0.33, -0.25, 1.40]`` m, found by
damped least squares from the robot's home configuration; the toss lifts the hand by about
0.2 m, so the dough is released near ``[0.33, -0.25, 1.63]`` m, close to where the paper
catches it (``p_d(t_f) = [0.313, -0.263, 1.679]`` m).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeVar

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.bodies.aero import DiscAerodynamics
from tosscatch.bodies.dough import Dough
from tosscatch.bodies.shape import SpinStretchShape
from tosscatch.config import changed_key, check_sections, get_key
from tosscatch.errors import ConfigError
from tosscatch.planning.toss import BRAKE_MARGIN
from tosscatch.robots import CATALOGUE, Robot
from tosscatch.scenarios.pizza.arm import RODYMAN_Q0, build_arm, check_fingertips, toss_start

__all__ = [
    "DEFAULT_Q0",
    "MAX_CATCH_STEPS",
    "MAX_TOSS_STEPS",
    "PLANNED_TARGET",
    "PRESETS",
    "RANGES",
    "AeroParams",
    "CameraParams",
    "CatchParams",
    "DoughParams",
    "FingerParams",
    "PizzaConfig",
    "PizzaParams",
    "ReleaseParams",
    "RobotParams",
    "TossParams",
    "TossSetup",
    "check_pizza_ranges",
    "ensure_config",
    "make_dough",
    "paper_preset",
    "planned_toss_params",
    "preset_config",
]

#: RoDyMan's toss start (see the module docstring): tool at [0.33, -0.25, 1.40] m, z up [rad].
DEFAULT_Q0: tuple[float, ...] = RODYMAN_Q0


#: The default planned toss's target ``(h_d [m], n_d [-])``. Source: the feasibility map
#: (``tosscatch toss --map``, :func:`~tosscatch.planning.toss.toss_feasibility_map`): the
#: paper's (0.5 m, 5) is not feasible for RoDyMan under its stated limits and mu = 0.8 (its
#: release twist alone needs more than three times the joint speed limits, a bound every run
#: recomputes); from the home configuration the largest feasible h_d is 0.0459 m at n_d = 1,
#: 0.0372 m at 1.5 and none from 1.75 on; the nearest feasible target to the paper's is at the
#: boundary's corner, about (0.037 m, 1.5), and from this scenario's start ``q0`` it plans
#: and tracks with status ``ok`` (mu_required 0.79, peak velocity usage 0.98).
PLANNED_TARGET: tuple[float, float] = (0.037, 1.5)
PRESETS = ("default", "paper")


#: Valid ranges ``(lo, hi, unit)`` by dotted key (module docstring). ``int`` bounds mark
#: integer keys. Keys of ``camera`` and ``catch`` (and ``seed``) belong to
#: :class:`PizzaConfig` only, checked by :func:`check_pizza_ranges`.
RANGES: dict[str, tuple[float, float, str]] = {
    "gravity": (0.1, 100.0, "m/s^2"),
    "l_h": (1e-3, 0.5, "m"),
    "q0": (-2.0 * math.pi, 2.0 * math.pi, "rad"),
    "dough.mass": (1e-3, 10.0, "kg"),
    "dough.radius": (0.01, 1.0, "m"),
    "dough.thickness": (1e-4, 0.1, "m"),
    "dough.stretch": (0.5, 5.0, ""),
    "dough.stretch_time": (1e-3, 100.0, "s"),
    "fingers.count": (1, 12, ""),
    "fingers.phase_deg": (-360.0, 360.0, "deg"),
    "fingers.mu": (0.01, 10.0, ""),
    "fingers.torsional_friction": (1e-4, 0.1, "m"),
    "fingers.min_normal_force": (0.0, 100.0, "N"),
    "toss.h_d": (0.01, 5.0, "m"),
    "toss.n_d": (0.0, 50.0, ""),
    "toss.twist_perturbation": (-100.0, 100.0, "m/s, rad/s"),
    "toss.release_tolerance": (1e-9, 100.0, "m/s, rad/s"),
    "toss.control_rate": (100.0, 1e5, "Hz"),
    "toss.substeps": (1, 1000, ""),
    "toss.max_duration": (1e-3, 10.0, "s"),
    "toss.brake_margin": (0.01, 5.0, ""),
    "toss.finger_opening_time": (0.0, 0.5, "s"),
    "camera.rate": (1.0, 1e5, "Hz"),
    "camera.sigma_p": (1e-6, 0.1, "m"),
    "camera.sigma_deg": (1e-4, 30.0, "deg"),
    "camera.sigma_radius": (1e-6, 0.1, "m"),
    "catch.k_R": (1e-3, 1e4, "1/s"),
    "catch.k_p": (1e-3, 1e4, "1/s"),
    "catch.k_d": (1e-3, 1e4, "1/s"),
    "catch.k_n": (0.0, 1e3, "N m"),
    "catch.k_v": (0.0, 1e4, "1/s"),
    "catch.control_rate": (100.0, 1e5, "Hz"),
    "catch.gradient_period": (1e-5, 1.0, "s"),
    "catch.min_frames": (2, 1000, ""),
    "catch.replan_cutoff": (0.0, 10.0, "s"),
    "catch.replan_tolerance": (0.0, 0.1, "m"),
    "catch.max_flight_time": (0.01, 10.0, "s"),
    "catch.reach_torque_usage": (0.01, 100.0, ""),
    "catch.position_tolerance": (1e-6, 1.0, "m"),
    "catch.angle_tolerance_deg": (1e-4, 90.0, "deg"),
    "catch.approach_margin": (0.0, 0.1, "m"),
    "catch.contact_window": (0.0, 1.0, "s"),
    "catch.approach_margin_sigma": (0.0, 5.0, ""),
    "catch.landing_gap": (0.0, 0.02, "m"),
    "catch.landing_speed": (1e-3, 0.5, "m/s"),
    "catch.landing_ramp": (0.0, 0.5, "s"),
    "catch.landing_hold_sigma": (0.0, 5.0, ""),
    "catch.touch_speed_max": (0.0, 1.0, "m/s"),
    "catch.palm_radius": (0.0, 0.5, "m"),
    "catch.finger_close_time": (0.0, 0.5, "s"),
    "catch.absorb_duration": (0.01, 5.0, "s"),
    "catch.absorb_friction_safety": (1.0, 5.0, ""),
    "catch.hold_time": (0.0, 5.0, "s"),
    "catch.rest_speed": (1e-6, 1.0, "m/s, rad/s"),
    "aero.air_density": (0.0, 10.0, "kg/m^3"),
    "aero.c_d0": (0.0, 2.0, ""),
    "aero.c_d90": (0.0, 5.0, ""),
    "aero.c_l_alpha": (-10.0, 10.0, "1/rad"),
    "aero.c_m_alpha": (-5.0, 5.0, "1/rad"),
    "aero.c_m_q": (-10.0, 10.0, ""),
    "aero.c_n_r": (-10.0, 10.0, ""),
    "aero.wind": (-50.0, 50.0, "m/s"),
    "aero.coefficient_std": (0.0, 1.0, ""),
    "release.sigma_p": (1e-6, 0.1, "m"),
    "release.sigma_v": (1e-6, 10.0, "m/s"),
    "release.sigma_deg": (1e-4, 30.0, "deg"),
    "release.sigma_omega": (1e-6, 100.0, "rad/s"),
    "seed": (0, 2**63 - 1, ""),
}
_K_D_MAX = 1e4  # [1/s] largest eigenvalue of toss.K_d
#: Most integration steps of a toss: ``ceil(max_duration * control_rate) * substeps``.
MAX_TOSS_STEPS = 100_000
#: Most control periods of a catch: ``ceil(max_flight_time * control_rate)``.
MAX_CATCH_STEPS = 100_000


def _check_range(config: object, key: str) -> None:
    """``RANGES[key]`` for a number or each entry of a tuple of numbers."""
    lo, hi, unit = RANGES[key]
    value = get_key(config, key)
    if value is None:  # an optional key left to its default (q0: the arm's toss start)
        return
    integer = isinstance(lo, int) and isinstance(hi, int)
    entries = value if isinstance(value, tuple) else (value,)
    for i, x in enumerate(entries):
        field = f"{key}[{i}]" if isinstance(value, tuple) else key
        if integer:
            if isinstance(x, bool) or not isinstance(x, int):
                raise ConfigError(field, f"must be an integer, got {x!r}")
        else:
            x = v.scalar(x, field, ConfigError)
        if not lo <= x <= hi:
            span = f"{lo} ... {hi}" if integer else f"[{lo:g}, {hi:g}]"
            shown = x if integer else f"{x:g}"
            raise ConfigError(field, f"must be in {span}{' ' + unit if unit else ''}, got {shown}")


def check_pizza_ranges(config: object, prefixes: tuple[str, ...]) -> None:
    """Check the :data:`RANGES` of the keys under ``prefixes`` and the step budgets.

    Args:
        config: a :class:`PizzaParams` or a :class:`PizzaConfig`.
        prefixes: groups to check (``"dough"``, ``"camera"``, ...; ``""`` for the top-level
            keys the config has).

    Raises:
        ConfigError: naming the dotted key, its range and the value.
    """
    for key in RANGES:
        group = key.split(".")[0] if "." in key else ""
        if group in prefixes and (group or hasattr(config, key)):
            _check_range(config, key)
    if "catch" in prefixes:
        rate = float(get_key(config, "catch.control_rate"))
        t_max = float(get_key(config, "catch.max_flight_time"))
        steps = math.ceil(t_max * rate - 1e-9)
        if steps > MAX_CATCH_STEPS:
            keys = ("catch.max_flight_time", "catch.control_rate")
            raise ConfigError(
                changed_key(config, keys),
                f"a catch of up to catch.max_flight_time = {t_max:g} s at catch.control_rate = "
                f"{rate:g} Hz is {steps} control periods, more than the limit "
                f"{MAX_CATCH_STEPS}; lower one of them",
            )
    if "camera" in prefixes:
        sigma = float(get_key(config, "camera.sigma_radius"))
        radius = float(get_key(config, "dough.radius"))
        if sigma > radius / 10.0:
            raise ConfigError(
                changed_key(config, ("camera.sigma_radius", "dough.radius")),
                f"camera.sigma_radius = {sigma:g} m must be at most dough.radius / 10 = "
                f"{radius / 10.0:g} m, so that a measured radius is never negative",
            )


def _eye6(scale: float) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(scale if i == j else 0.0 for j in range(6)) for i in range(6))


@dataclass(frozen=True)
class DoughParams:
    """Dough mass and shape (module docstring table)."""

    mass: float = 0.4  # [kg]
    radius: float = 0.15  # [m]
    thickness: float = 0.01  # [m]
    shape: str = "spin_stretch"  # "spin_stretch" | "constant"
    stretch: float = 1.1  # [-] r_inf / r0
    stretch_time: float = 0.5  # [s]


@dataclass(frozen=True)
class FingerParams:
    """Finger layout under the dough and the friction model (module docstring table)."""

    count: int = 3
    radius_fraction: float = 0.6  # [-] of the dough radius
    phase_deg: float = 90.0  # [deg] angle of finger 1 from the dough x-axis
    mu: float = 0.8  # [-] Coulomb
    torsional_friction: float = 0.005  # [m] soft-finger torsion coefficient
    min_normal_force: float = 0.0  # [N] least admissible normal force per finger


@dataclass(frozen=True)
class TossParams:
    """The toss phase (Satici Sec. VI-A, VII)."""

    h_d: float = 0.5  # [m]
    n_d: float = 5.0  # [-]
    twist_perturbation: tuple[float, float, float, float, float, float] = (
        0.1,
        -0.1,
        0.0,
        0.75,
        -0.5,
        0.0,
    )  # [m/s, rad/s] body
    K_d: tuple[tuple[float, ...], ...] = field(default_factory=lambda: _eye6(95.0))  # [1/s]
    release_tolerance: float = 0.025  # [m/s, rad/s] 2-norm
    control_rate: float = 1000.0  # [Hz]
    substeps: int = 2
    max_duration: float = 0.5  # [s]
    hold_compensation: bool = True
    mode: str = "paper"  # "planned": plan_toss + track_plan; "paper": eqs. (15)-(16) from rest
    brake_margin: float = BRAKE_MARGIN  # [-] planned mode: the brake's excess over g
    finger_opening_time: float = 0.02  # [s] planned mode: the fingers open over it

    @property
    def K_d_matrix(self) -> Array:
        """``K_d`` as a (6, 6) array."""
        return np.array(self.K_d, dtype=float)


@dataclass(frozen=True)
class AeroParams:
    """Air acting on the dough in flight (module docstring table, :mod:`tosscatch.bodies.aero`)."""

    enabled: bool = True
    air_density: float = 1.225  # [kg/m^3]
    c_d0: float = 0.08  # [-] drag edge-on
    c_d90: float = 1.17  # [-] drag face-on
    c_l_alpha: float = 2.0  # [1/rad] lift slope
    c_m_alpha: float = 0.5  # [1/rad] pitching-moment slope about the centre
    c_m_q: float = -0.014  # [-] transverse-rotation damping
    c_n_r: float = -3.4e-5  # [-] spin damping
    wind: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m/s] world
    coefficient_std: float = 0.2  # [-] estimator prior, fraction of c_d0, c_d90, c_l_alpha

    def model(self) -> DiscAerodynamics:
        """The :class:`~tosscatch.bodies.aero.DiscAerodynamics` of these parameters."""
        return DiscAerodynamics(
            air_density=self.air_density,
            c_d0=self.c_d0,
            c_d90=self.c_d90,
            c_l_alpha=self.c_l_alpha,
            c_m_alpha=self.c_m_alpha,
            c_m_q=self.c_m_q,
            c_n_r=self.c_n_r,
            wind=np.array(self.wind, dtype=float),
        )


@dataclass(frozen=True)
class ReleaseParams:
    """What the arm knows about the dough's state at the release (module docstring table)."""

    sigma_p: float = 0.001  # [m] per axis
    sigma_v: float = 0.02  # [m/s] per axis
    sigma_deg: float = 0.5  # [deg] per axis
    sigma_omega: float = 0.5  # [rad/s] per axis

    def covariance(self) -> Array:
        """Covariance (12, 12) over ``[dp; dv; dtheta; domega]`` [m, m/s, rad, rad/s]."""
        std = [self.sigma_p] * 3 + [self.sigma_v] * 3
        std += [math.radians(self.sigma_deg)] * 3 + [self.sigma_omega] * 3
        return np.diag(np.square(std))


@dataclass(frozen=True)
class RobotParams:
    """The arm (:mod:`tosscatch.scenarios.pizza.arm`): ``robot = NAME | FILE.urdf`` or a table.

    ``None`` keeps the catalogue entry's choice (RoDyMan takes none of these; a bare URDF
    needs ``ee_frame``). Limits are per joint name and only for what the URDF lacks or
    replaces: ``position_limits`` ``(lower, upper)`` [rad or m], ``velocity_limits``
    [rad/s or m/s], ``torque_limits`` [N m or N].
    """

    SHORTHAND: ClassVar[str] = "name"

    name: str = "rodyman"  # rodyman | panda | ur5 | talos_left_arm | path.urdf
    ee_frame: str | None = None  # the URDF frame that carries the hand
    base_xyz: tuple[float, float, float] | None = None  # [m] base mounting, world
    base_rpy: tuple[float, float, float] | None = None  # [rad] URDF roll-pitch-yaw
    tool_xyz: tuple[float, float, float] | None = None  # [m] palm centre in ee_frame
    tool_rpy: tuple[float, float, float] | None = None  # [rad] palm normal = tool z
    fingertips: tuple[tuple[float, float, float], ...] | None = None  # [m] tool frame
    home: tuple[float, ...] | None = None  # [rad] home configuration
    position_limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    velocity_limits: Mapping[str, float] = field(default_factory=dict)
    torque_limits: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class _ArmAndToss:
    """What :class:`PizzaParams` and :class:`PizzaConfig` share: the keys of the arm, the
    dough and the toss (with the same defaults and checks), the arm itself, the toss phase's
    setup and the plain-data form."""

    gravity: float = 9.81  # [m/s^2]
    l_h: float = 0.025  # [m]
    q0: tuple[float, ...] | None = None  # [rad] None: the arm's toss start (arm.toss_start)
    robot: RobotParams = field(default_factory=RobotParams)
    dough: DoughParams = field(default_factory=DoughParams)
    fingers: FingerParams = field(default_factory=FingerParams)
    toss: TossParams = field(default_factory=TossParams)
    aero: AeroParams = field(default_factory=AeroParams)
    release: ReleaseParams = field(default_factory=ReleaseParams)

    def arm(self) -> Robot:
        """The arm of ``robot`` (:func:`~tosscatch.scenarios.pizza.arm.build_arm`)."""
        return build_arm(self.robot, self.gravity)

    def toss_setup(self) -> TossSetup:
        """What the toss phase reads of these parameters (or this configuration)."""
        q0 = toss_start(self.q0, self.arm(), self.robot.name)
        tips = self.robot.fingertips
        return TossSetup(self.gravity, self.l_h, q0, self.dough, self.fingers, self.toss, tips)

    def as_dict(self) -> dict[str, object]:
        """All parameters as plain data (for ``summary.json``)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class PizzaParams(_ArmAndToss):
    """Shared defaults of the pizza scenario; see the module docstring for every value."""

    def validate(self) -> PizzaParams:
        """Check every range and build the arm; returns ``self`` with ``q0`` resolved.

        Raises:
            ConfigError: naming the dotted field and the valid range (``robot`` for the arm).
        """
        check_sections(self)
        _check_shared(self)
        return _with_toss_start(self)


@dataclass(frozen=True)
class CameraParams:
    """The simulated camera (assumed: a 200 Hz tracker, 2 mm / 1 degree noise)."""

    rate: float = 200.0  # [Hz]
    sigma_p: float = 0.002  # [m] per axis
    sigma_deg: float = 1.0  # [deg] per axis
    sigma_radius: float = 0.002  # [m]
    noise: bool = True  # False: exact measurements (the estimator still runs)


@dataclass(frozen=True)
class CatchParams:
    """Catch planning and control (assumed values; the paper gives no gains).

    Attributes:
        k_R: rotational potential gain of the SE(3) catch controller [1/s].
        k_p: translational potential gain [1/s].
        k_d: rate at which the body-velocity error decays [1/s].
        k_n: null-space gain of the ascent on ``grad log w`` (dynamic manipulability) [N m].
        k_v: null-space damping of the joint velocities [1/s].
        self_motion: ``"rest"``: the damping pulls the self-motion to rest (the paper's);
            ``"limit_weighted"``: to the joint velocity of least squared limit usage.
        alpha: weight of the jerk in the catch cost, the time weight being ``1 - alpha`` [-].
        plan_yaw_rate: give the planner the tool's spin about its own z-axis.
        control_rate: rate of the catch controller [Hz].
        integrator: ``"rk4"`` or ``"euler"``, for the arm's dynamics.
        gradient_period: refresh period of the manipulability gradient [s].
        replan: replan from each accepted camera estimate.
        replan_from: ``"plan"``: a replan starts from the current plan's state; ``"tool"``:
            from the measured tool state.
        replan_t_f: ``"fixed"``: a replan keeps the committed catch time; ``"free"``: it
            optimises the catch time again.
        min_frames: camera frames fused before the first camera-based replan [-].
        replan_cutoff: no replanning this close to the catch time [s].
        replan_tolerance: no replan while the predicted catch point (with the normal at the
            fingertips' radius) moved less than this from the current plan's [m].
        max_flight_time: give up (timeout) this long after the release [s].
        reach_fraction: the catch point lies within this share of the arm's reach [-].
        reach: ``"joints"``: a catch time is admissible when the arm reaches the catch pose
            and twist from its joints; ``"ball"``: when the catch point is in the reach ball.
        reach_sigma_min: least smallest singular value of the body Jacobian there [-].
        reach_velocity_usage: most velocity-limit usage of the catch twist [-].
        reach_torque_usage: most torque-limit usage of the fixed-time plan to a catch time [-]
            (the window's torque edge, :class:`~tosscatch.planning.catch.JointReach`).
        position_tolerance: success: tool within this of the catch point [m].
        angle_tolerance_deg: success: tool and dough z-axes within this angle [deg].

    Every key's meaning, unit, range and source is also in
    :data:`tosscatch.scenarios.pizza.parameters.PIZZA_PARAMETERS` (``--print-config``).
    """

    k_R: float = 15.0  # [1/s] rotational potential gain
    k_p: float = 25.0  # [1/s] translational potential gain
    k_d: float = 80.0  # [1/s] velocity-error rate
    # [N m] null-space manipulability ascent (on grad log w). Off by default: on the matched
    # catch of the planned toss the ascent at 2 N m (the paper preset's) drives the self-motion
    # to 120x the joint speed limits (and, with h_d = 0.04 m, n_d = 1.5, runs away within
    # 30 ms, a non-finite torque at t = 0.19 s); without it the tracking error stays 0.02 mm
    k_n: float = 0.0
    # [1/s] null-space damping: the self-motion reaches the limit-weighted velocity (below)
    # within a 33 ms time constant, well inside the ~0.1 s approach and slower than the task
    # loop's k_d; at the paper preset's 2 1/s it would converge only after the catch (on the
    # default run joint 5 then peaked at 1.002 of its limit during the separation brake)
    k_v: float = 30.0
    # the self-motion's target: "rest" (the paper's damping to zero) or "limit_weighted" (the
    # joint velocity of least squared limit usage, control.catch: the spin on the wrist roll)
    self_motion: str = "limit_weighted"
    alpha: float = 0.01  # [-] jerk weight of the catch cost (beta = 1 - alpha)
    # give the planner the tool's spin about its own z-axis. Off: on the default run it
    # changes the spin at contact by 0.1 rad/s (-0.137 off, 0.034 on), and after the paper's
    # toss (no brake, ~70 rad/s, above the wrist roll's 60) the kept spin ends non-finite
    plan_yaw_rate: bool = False
    control_rate: float = 1000.0  # [Hz]
    integrator: str = "rk4"  # "rk4" | "euler"
    gradient_period: float = 0.01  # [s] refresh of the manipulability gradient
    replan: bool = True
    replan_from: str = "plan"  # "plan": the plan's state now; "tool": the measured tool state
    # "fixed": a replan keeps the first plan's catch time (a free re-solve hops between the
    # ripples of J(T), planning.catch.plan.replan_committed); "free": the paper's, re-optimised
    replan_t_f: str = "fixed"
    min_frames: int = 3  # camera frames fused before the first camera-based replan
    replan_cutoff: float = 0.02  # [s] no replanning this close to the catch
    # [m] skip a replan while the predicted catch point moved less than this from the current
    # plan's (0: replan at every accepted frame). At 1 mm (about the estimate's std along the
    # normal at the catch) seeds 0-9 skip 23 of RoDyMan's 50 replans and 54 of the UR5's 176
    # with every outcome kept, but a catch error grows by up to 0.32 mm: kept at 0
    replan_tolerance: float = 0.0
    max_flight_time: float = 2.0  # [s] after the release: give up (timeout)
    reach_fraction: float = 0.9  # [-] catch point within this share of the arm's reach
    # the catch window: "joints" (IK within the limits, planning.catch.joint_window) or
    # "ball" (the catch point within reach_fraction of the arm's reach; the paper preset's)
    reach: str = "joints"
    # [-] least smallest singular value of the body Jacobian at the catch pose: twice the
    # 0.05 at which the absorb's resolved rates diverged on the reach ball's edge (issue 14)
    reach_sigma_min: float = 0.1
    # [-] most velocity-limit usage of the catch twist's joint velocity: 10 % left for the
    # tracking's transient
    reach_velocity_usage: float = 0.9
    # [-] most torque-limit usage of the fixed-time plan to a catch time (resolved rates and
    # RNEA, planning.catch.plan_torques): the limits themselves; when no catch time keeps it
    # the flight plans in the window without the torque edge (FlightResult.torque_binds)
    reach_torque_usage: float = 1.0
    position_tolerance: float = 0.005  # [m] success: tool within this of the catch point
    angle_tolerance_deg: float = 1.0  # [deg] success: z-axes within this angle
    # The catch that holds the dough (assumed values, stated with their reasoning):
    mode: str = "matched"  # "matched": the palm moves with the dough at contact; "stop": Satici's
    approach_margin: float = 0.005  # [m] hand below the dough's lower face before contact
    contact_window: float = 0.05  # [s] before contact: the hand closes in (left out of the margin)
    # [-] replans keep approach_margin plus this many of the estimate's standard deviations
    # along the normal at the catch time (the first plan keeps approach_margin): the plans
    # held exactly the margin against the estimate and the UR5's executed clearance fell
    # 0.02-0.14 mm short of it on seeds 6, 8, 9; with 1, UR5 seeds 0-9 are caught (the
    # README's cell), RoDyMan's seeds 0-9 and the Panda's seed 0 are unchanged
    approach_margin_sigma: float = 1.0
    # "on": the matched plan ends landing_gap below the predicted lower face, then the hand
    # follows the predicted dough closing the gap at landing_speed until the first touch
    # (pizza.landing); "off": the plan aims at the face itself (the first touch can then come
    # before t_f, unmatched: the plan closes the gap as c (t_f - t)^3, so an estimate error
    # e along the normal moves it (e / c)^(1/3) earlier, 22 ms on the default run)
    landing: str = "on"
    # [m] about 2 x the estimator's standard deviation along the normal at the last plan of
    # the default run (0.94 mm, the prediction made 24 ms before t_f), so that a touch
    # before t_f is a ~2-sigma event (1.6 %, one-sided); 3 sigma (2.8 mm) would not fit the
    # arm's window (below)
    landing_gap: float = 0.002
    # [m/s] closing speed of the gap, the relative normal velocity at the first touch, and
    # [s] its smooth start (a quintic step); None: the arm's (ARM_DEFAULTS), resolved by
    # validate()
    landing_speed: float | None = None
    landing_ramp: float | None = None
    # [-] the catch window leaves room for the landing to close its gap plus this many of the
    # estimate's standard deviations along the normal at the catch time (forecast over the
    # camera frames until then): 2 covers a one-sided 97.7 % of the landings; 3 leaves the
    # default arm no admissible catch time, and then the expected landing (0) is kept
    landing_hold_sigma: float = 2.0
    # [m/s] a touch before the hand is matched lands (else collides) while the hand's point and
    # the dough's material point there move at most this fast relative to each other (normal
    # and slip together): the landings' own touches on rodyman seeds 0-9 came at 0.046-0.152
    # m/s there and were held (the absorb, and MuJoCo); the unmatched touches before the
    # landing existed slipped at 0.34-0.86 m/s and MuJoCo lost the dough
    touch_speed_max: float = 0.15
    palm_radius: float = 0.03  # [m] palm disc checked by the approach (a 6 cm palm, assumed)
    finger_close_time: float = 0.05  # [s] fingers close after contact (as the toss's opening)
    # [s] the translation's deceleration to rest on the hand, and the least of the spin's (the
    # spin-down is planned: the least duration within mu / absorb_friction_safety and the limits)
    absorb_duration: float = 0.3
    # [-] the absorb is planned to mu / this: ours (the planned toss at 0.99 mu slipped 9 deg
    # in MuJoCo, issue 13's closing note)
    absorb_friction_safety: float = 1.25
    hold_time: float = 0.2  # [s] held at rest after the absorb before the run ends
    rest_speed: float = 0.01  # [m/s, rad/s] "at rest": |V_dough| below this at the end


@dataclass(frozen=True)
class TossSetup:
    """What the toss phase reads: the arm's start, the dough in the hand, the fingers, the law.

    Built by :meth:`PizzaParams.toss_setup` or :meth:`PizzaConfig.toss_setup` from a
    validated configuration; the phase does not validate it again.
    """

    gravity: float  # [m/s^2]
    l_h: float  # [m] palm to the dough's centre along the tool z-axis
    q0: tuple[float, ...]  # [rad] the arm at the start of the toss
    dough: DoughParams
    fingers: FingerParams
    toss: TossParams
    #: [m] tool frame: ``[robot] fingertips``, the grasp's contacts when given (arm.py)
    fingertips_tool: tuple[tuple[float, float, float], ...] | None = None


def planned_toss_params() -> TossParams:
    """The default toss of a pizza run: planned, to :data:`PLANNED_TARGET`."""
    return TossParams(mode="planned", h_d=PLANNED_TARGET[0], n_d=PLANNED_TARGET[1], substeps=1)


@dataclass(frozen=True)
class PizzaConfig(_ArmAndToss):
    """All parameters of a pizza run: the toss's, the flight's, the camera's and the catch's.

    TOML files override any subset by the same names, e.g. ``seed = 3``, ``[camera]``
    ``rate = 100``, ``[catch]`` ``k_p = 30``, ``[toss]`` ``h_d = 0.6``. The keys shared
    with :class:`PizzaParams` (the toss scenario's) have the same defaults and checks.
    """

    toss: TossParams = field(default_factory=planned_toss_params)  # the planned default
    camera: CameraParams = field(default_factory=CameraParams)
    catch: CatchParams = field(default_factory=CatchParams)
    seed: int = 0
    preset: str = "default"  # "paper": the paper's idealised toss (:func:`paper_preset`)

    def validate(self) -> PizzaConfig:
        """Check every range and build the arm; returns ``self`` with ``q0`` and the arm's
        defaults (:data:`ARM_DEFAULT_KEYS`) resolved.

        Raises:
            ConfigError: naming the dotted field and the valid range (``robot`` for the arm).
        """
        check_sections(self)
        _check_shared(self)
        c = _with_arm_defaults(self)
        _check_camera(c.camera)
        _check_catch(c.catch, c.camera)
        if isinstance(c.seed, bool) or not isinstance(c.seed, int) or c.seed < 0:
            raise ConfigError("seed", f"must be an integer >= 0, got {c.seed!r}")
        if c.preset not in PRESETS:
            raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}, got {c.preset!r}")
        check_pizza_ranges(c, ("camera", "catch"))  # ranges and step budget
        return _with_toss_start(c)


_Config = TypeVar("_Config", PizzaParams, PizzaConfig)

#: The keys a catalogue arm may give its own default (``CatalogueArm.scenario``), and their
#: defaults for every other arm:
#:
#: - ``catch.landing_speed`` 0.05 m/s: the default arm's window (its joint-velocity edge)
#:   ends 170 ms after the release; the room for the landing (the gap plus
#:   ``landing_hold_sigma`` forecast standard deviations, 76 ms at 0.05 m/s) leaves the
#:   matched plan the 46 ms from the brake's end (48 ms) to 94 ms;
#: - ``catch.landing_ramp`` 0.01 s: assumed.
ARM_DEFAULTS: dict[str, float] = {"catch.landing_speed": 0.05, "catch.landing_ramp": 0.01}
ARM_DEFAULT_KEYS = tuple(ARM_DEFAULTS)


def _with_arm_defaults(config: PizzaConfig) -> PizzaConfig:
    """``config`` with every key of :data:`ARM_DEFAULT_KEYS` left at None set to its arm's
    default (the catalogue entry's ``scenario``, else :data:`ARM_DEFAULTS`)."""
    name = config.robot.name
    entry = CATALOGUE.get(name) if isinstance(name, str) else None
    arm = {} if entry is None else entry.scenario
    changes: dict[str, Any] = {
        key.split(".")[1]: float(arm.get(key, default))
        for key, default in ARM_DEFAULTS.items()
        if get_key(config, key) is None
    }
    if not changes:
        return config
    return dataclasses.replace(config, catch=dataclasses.replace(config.catch, **changes))


def _with_toss_start(config: _Config) -> _Config:
    """``config`` with ``q0`` the arm's toss start, checked against that arm, and ``l_h``
    the one ``[robot] fingertips`` set (:func:`~tosscatch.scenarios.pizza.arm.check_fingertips`).

    Raises:
        ConfigError: ``robot`` (the arm cannot be built), ``q0`` (length, limits), or
            ``robot.fingertips`` and the keys they replace.
    """
    q0 = toss_start(config.q0, config.arm(), config.robot.name)
    l_h = check_fingertips(config)
    if l_h is not None and l_h != config.l_h:
        config = dataclasses.replace(config, l_h=l_h)
    return config if q0 == config.q0 else dataclasses.replace(config, q0=q0)


def paper_preset() -> PizzaConfig:
    """The paper's idealised toss (``--preset paper``, TOML ``preset = "paper"``): its law
    from rest (eqs. (15)-(16)), bilateral contacts, no limits enforced, h_d = 0.5 m, n_d = 5;
    the paper's ``stop`` catch (the tool at rest at t_f) with the null-space ascent 2 N m
    and damping 2 1/s, its catch time optimised again at every replan, in the reach ball."""
    catch = CatchParams(
        mode="stop",
        k_n=2.0,
        k_v=2.0,
        replan_t_f="free",
        self_motion="rest",
        reach="ball",
    )
    return PizzaConfig(preset="paper", toss=TossParams(), catch=catch)


def preset_config(name: object) -> PizzaConfig:
    """The defaults of preset ``name`` (:data:`PRESETS`).

    Raises:
        ConfigError: an unknown preset (field ``preset``).
    """
    if name not in PRESETS:
        raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}, got {name!r}")
    return paper_preset() if name == "paper" else PizzaConfig()


def ensure_config(config: object) -> PizzaConfig:
    """The boundary check of :func:`~tosscatch.scenarios.pizza.run_pizza`: a validated config.

    ``None`` gives the defaults. Anything but a :class:`PizzaConfig` is refused with a
    message that names what was passed (a :class:`PizzaParams` holds only the toss's keys).

    Raises:
        ConfigError: ``config`` of the wrong type, or a value out of range.
    """
    if config is None:
        return PizzaConfig().validate()
    if not isinstance(config, PizzaConfig):
        hint = (
            "; PizzaParams holds only the toss scenario's keys (use PizzaConfig, or run_toss)"
            if isinstance(config, PizzaParams)
            else ""
        )
        raise ConfigError("config", f"must be a PizzaConfig, got {type(config).__name__}{hint}")
    return config.validate()


def _check_camera(c: CameraParams) -> None:
    v.positive(c.rate, "camera.rate", ConfigError)
    v.positive(c.sigma_p, "camera.sigma_p", ConfigError)
    v.positive(c.sigma_deg, "camera.sigma_deg", ConfigError)
    v.positive(c.sigma_radius, "camera.sigma_radius", ConfigError)


def _check_catch(k: CatchParams, camera: CameraParams) -> None:
    for name in ("k_R", "k_p", "k_d"):
        v.positive(getattr(k, name), f"catch.{name}", ConfigError)
    v.nonnegative(k.k_n, "catch.k_n", ConfigError)
    v.nonnegative(k.k_v, "catch.k_v", ConfigError)
    alpha = v.scalar(k.alpha, "catch.alpha", ConfigError)
    if not 0.0 < alpha < 1.0:
        raise ConfigError("catch.alpha", f"must be in (0, 1), got {alpha}")
    rate = v.positive(k.control_rate, "catch.control_rate", ConfigError)
    if rate < 100.0:
        raise ConfigError("catch.control_rate", f"must be >= 100 Hz, got {rate}")
    if camera.rate > rate:
        raise ConfigError(
            "camera.rate", f"must not exceed catch.control_rate ({rate} Hz), got {camera.rate}"
        )
    if k.replan_from not in ("plan", "tool"):
        raise ConfigError("catch.replan_from", f"must be 'plan' or 'tool', got {k.replan_from!r}")
    if k.reach not in ("joints", "ball"):
        raise ConfigError("catch.reach", f"must be 'joints' or 'ball', got {k.reach!r}")
    v.nonnegative(k.reach_sigma_min, "catch.reach_sigma_min", ConfigError)
    usage = v.positive(k.reach_velocity_usage, "catch.reach_velocity_usage", ConfigError)
    if usage > 1.0:
        raise ConfigError("catch.reach_velocity_usage", f"must be in (0, 1], got {usage}")
    if k.self_motion not in ("rest", "limit_weighted"):
        raise ConfigError(
            "catch.self_motion", f"must be 'rest' or 'limit_weighted', got {k.self_motion!r}"
        )
    if k.replan_t_f not in ("fixed", "free"):
        raise ConfigError("catch.replan_t_f", f"must be 'fixed' or 'free', got {k.replan_t_f!r}")
    if k.integrator not in ("rk4", "euler"):
        raise ConfigError("catch.integrator", f"must be 'rk4' or 'euler', got {k.integrator!r}")
    v.positive(k.gradient_period, "catch.gradient_period", ConfigError)
    if isinstance(k.min_frames, bool) or not isinstance(k.min_frames, int) or k.min_frames < 2:
        raise ConfigError("catch.min_frames", f"must be an integer >= 2, got {k.min_frames!r}")
    v.nonnegative(k.replan_cutoff, "catch.replan_cutoff", ConfigError)
    v.positive(k.max_flight_time, "catch.max_flight_time", ConfigError)
    reach = v.scalar(k.reach_fraction, "catch.reach_fraction", ConfigError)
    if not 0.0 < reach <= 1.0:
        raise ConfigError("catch.reach_fraction", f"must be in (0, 1], got {reach}")
    v.positive(k.position_tolerance, "catch.position_tolerance", ConfigError)
    v.positive(k.angle_tolerance_deg, "catch.angle_tolerance_deg", ConfigError)
    if k.mode not in ("matched", "stop"):
        raise ConfigError("catch.mode", f"must be 'matched' or 'stop', got {k.mode!r}")
    if k.landing not in ("on", "off"):
        raise ConfigError("catch.landing", f"must be 'on' or 'off', got {k.landing!r}")


def make_dough(params: DoughParams, stretch_start: float | None = None) -> Dough:
    """The :class:`~tosscatch.bodies.dough.Dough` of ``params``.

    Args:
        params: dough parameters.
        stretch_start: scenario time [s] from which the ``"spin_stretch"`` law acts (the
            release); ``None`` or ``shape == "constant"`` gives a constant shape (the dough
            held in the hand).
    """
    if params.shape == "constant" or stretch_start is None:
        return Dough(mass=params.mass, radius=params.radius, thickness=params.thickness)
    shape = SpinStretchShape(
        r0=params.radius,
        h0=params.thickness,
        r_inf=params.stretch * params.radius,
        tau=params.stretch_time,
        t0=stretch_start,
    )
    return Dough(mass=params.mass, shape=shape)


def _check_shared(config: PizzaParams | PizzaConfig) -> None:
    """The checks of the keys :class:`PizzaParams` and :class:`PizzaConfig` share.

    Raises:
        ConfigError: naming the dotted field and the valid range.
    """
    v.positive(config.gravity, "gravity", ConfigError)
    v.positive(config.l_h, "l_h", ConfigError)
    check_pizza_ranges(config, ("", "dough", "fingers", "toss", "aero", "release"))
    d = config.dough
    v.positive(d.mass, "dough.mass", ConfigError)
    v.positive(d.radius, "dough.radius", ConfigError)
    v.positive(d.thickness, "dough.thickness", ConfigError)
    if d.shape not in ("spin_stretch", "constant"):
        raise ConfigError("dough.shape", f"must be 'spin_stretch' or 'constant', got {d.shape!r}")
    v.positive(d.stretch, "dough.stretch", ConfigError)
    v.positive(d.stretch_time, "dough.stretch_time", ConfigError)
    f = config.fingers
    if isinstance(f.count, bool) or not isinstance(f.count, int) or f.count < 1:
        raise ConfigError("fingers.count", f"must be an integer >= 1, got {f.count!r}")
    rho = v.scalar(f.radius_fraction, "fingers.radius_fraction", ConfigError)
    if rho <= 0.0:
        raise ConfigError("fingers.radius_fraction", f"must be > 0, got {rho}")
    if rho > 1.0:
        raise ConfigError(
            "fingers.radius_fraction",
            f"must be <= 1: fingers at {rho} x the radius lie outside the dough",
        )
    v.scalar(f.phase_deg, "fingers.phase_deg", ConfigError)
    v.positive(f.mu, "fingers.mu", ConfigError)
    v.positive(f.torsional_friction, "fingers.torsional_friction", ConfigError)
    v.nonnegative(f.min_normal_force, "fingers.min_normal_force", ConfigError)
    t = config.toss
    if not (isinstance(t.h_d, (int, float)) and math.isfinite(t.h_d) and t.h_d > 0.0):
        raise ConfigError("toss.h_d", f"must be > 0 [m], got {t.h_d}")
    if not (isinstance(t.n_d, (int, float)) and math.isfinite(t.n_d) and t.n_d >= 0.0):
        raise ConfigError("toss.n_d", f"must be >= 0, got {t.n_d}")
    v.vector(t.twist_perturbation, 6, "toss.twist_perturbation", ConfigError)
    K = v.matrix(t.K_d, (6, 6), "toss.K_d", ConfigError)
    v.spd(K, "toss.K_d", ConfigError)
    v.positive(t.release_tolerance, "toss.release_tolerance", ConfigError)
    v.positive(t.control_rate, "toss.control_rate", ConfigError)
    if isinstance(t.substeps, bool) or not isinstance(t.substeps, int) or t.substeps < 1:
        raise ConfigError("toss.substeps", f"must be an integer >= 1, got {t.substeps!r}")
    v.positive(t.max_duration, "toss.max_duration", ConfigError)
    if t.mode not in ("planned", "paper"):
        raise ConfigError("toss.mode", f"must be 'planned' or 'paper', got {t.mode!r}")
    a = config.aero
    if not isinstance(a.enabled, bool):
        raise ConfigError("aero.enabled", f"must be true or false, got {a.enabled!r}")
    for name in ("air_density", "c_d0", "c_d90", "coefficient_std"):
        v.nonnegative(getattr(a, name), f"aero.{name}", ConfigError)
    for name in ("c_l_alpha", "c_m_alpha", "c_m_q", "c_n_r"):
        v.scalar(getattr(a, name), f"aero.{name}", ConfigError)
    if a.c_d90 < a.c_d0:
        raise ConfigError("aero.c_d90", f"must be >= aero.c_d0 = {a.c_d0}, got {a.c_d90}")
    v.vector(a.wind, 3, "aero.wind", ConfigError)
    r = config.release
    for name in ("sigma_p", "sigma_v", "sigma_deg", "sigma_omega"):
        v.positive(getattr(r, name), f"release.{name}", ConfigError)
    if d.thickness > d.radius:
        raise ConfigError(
            changed_key(config, ("dough.thickness", "dough.radius")),
            f"dough.thickness = {d.thickness:g} m must not exceed dough.radius = "
            f"{d.radius:g} m (a disc)",
        )
    k_max = float(np.linalg.eigvalsh(K).max())
    if k_max > _K_D_MAX:
        raise ConfigError("toss.K_d", f"eigenvalues must be <= {_K_D_MAX:g} 1/s, got {k_max:g}")
    ticks = math.ceil(t.max_duration * t.control_rate - 1e-9)
    if ticks * t.substeps > MAX_TOSS_STEPS:
        raise ConfigError(
            changed_key(config, ("toss.max_duration", "toss.control_rate", "toss.substeps")),
            f"a toss of up to toss.max_duration = {t.max_duration:g} s at toss.control_rate "
            f"= {t.control_rate:g} Hz with toss.substeps = {t.substeps} is "
            f"{ticks * t.substeps} integration steps, more than the limit {MAX_TOSS_STEPS}; "
            "lower one of them",
        )
