"""The 7-DoF S-R-S right arm of the RoDyMan humanoid (Satici et al., Sec. VII).

Kinematics (exactly as in the paper, base frame ``s`` with z up; eq. (4))::

    w1 = [0, -sin(pi/3), cos(pi/3)]    w2 = [-1, 0, 0]
    w3 = w4 = w6 = [0, -1, 0]          w5 = w7 = [0, 0, -1]
    q1 = q2 = q3 = [0, -l0y, l0z]                 (shoulder)
    q4           = [0, -l0y, l0z - l1]            (elbow)
    q5 = q6 = q7 = [0, -l0y, l0z - l1 - l2]       (wrist)
    g_st(0) = [[1, 0, 0, 0], [0, -1, 0, -l0y], [0, 0, -1, l0z - l1 - l2 - l3], [0, 0, 0, 1]]

At ``q = 0`` the arm hangs straight down and the tool z-axis points down; the tool origin
lies ``l3`` beyond the wrist along the tool z-axis.

Assumed parameters (the paper gives none of them)
-------------------------------------------------
Lengths are those of an adult of about 1.80 m, with a shoulder height on the mobile torso such
that the paper's catch pose ``p(t_f) = [0.48, -0.38, 1.46]`` m with ``R(t_f)`` of Sec. VII
and the dough position ``[0.313, -0.263, 1.679]`` m are reachable away from singularities
(checked by the tests with damped least-squares IK). Segment mass fractions, centre-of-mass
positions and radii of gyration are from D. A. Winter, *Biomechanics and Motor Control of
Human Movement*, 4th ed., Wiley 2009, Table 4.1, for an 80 kg reference body; actuator
housings at the shoulder and the wrist are assumed point-like masses.

==================  =========  ========================================================
quantity            value      source / reasoning
==================  =========  ========================================================
``l0y``             0.30 m     shoulder half-width (biacromial breadth 0.33 m / 2, rounded)
``l0z``             1.45 m     shoulder height on the torso (0.818 x 1.77 m, Winter Fig. 4.1)
``l1``              0.32 m     upper arm, shoulder to elbow (0.186 x 1.75 m, Winter)
``l2``              0.30 m     forearm, elbow to wrist (0.146 x 1.80 m = 0.26 m, lengthened
                               by 4 cm for the wrist actuators)
``l3``              0.10 m     wrist centre to the tool frame on the fingers
gravity             9.81 m/s^2 standard, base ``-z``
link 1, 2           0.5 kg     shoulder actuator housings at the shoulder point,
                               solid spheres of radius 0.05 m
link 3 (upper arm)  2.24 kg    0.028 x 80 kg; COM 0.436 l1 below the shoulder;
                               transverse radius of gyration 0.322 l1; axial inertia of a
                               cylinder of radius 0.05 m
link 4 (forearm)    1.28 kg    0.016 x 80 kg; COM 0.430 l2 below the elbow;
                               radius of gyration 0.303 l2; cylinder radius 0.04 m
link 5, 6           0.3 kg     wrist actuator housings at the wrist point, spheres r = 0.04 m
link 7 (hand)       0.48 kg    0.006 x 80 kg; COM 0.5 l3 beyond the wrist; radius of
                               gyration 0.297 l3; cylinder radius 0.03 m
joint limits        below      the paper states none
==================  =========  ========================================================

Joint limits (:data:`RODYMAN_LIMITS`; assumed, the paper states none). Joints 1-6 take the
published limits of a 7-DoF S-R-S arm of the same class, the KUKA LBR iiwa 7 R800 (data
sheet: ranges +-170, +-120, +-170, +-120, +-170, +-120 deg; speeds 98, 98, 100, 130, 140,
180 deg/s; torques 176, 176, 110, 110, 110, 40 N m); its links (0.40 m + 0.40 m) are longer
than ours, so these bound a real arm of this size rather than describe RoDyMan. Joint 7 is
the wrist roll that gives the dough most of its spin (49 rad/s in the paper's toss): it is
taken as a continuous (unlimited) roll with its speed limit an explicit parameter,
``wrist_roll_speed_limit`` = 60 rad/s (assumed: a dedicated spinning wrist of about 570
rpm), and the iiwa's 40 N m torque.

The home configuration :func:`rodyman_home_configuration` holds the dough palm-up: upper arm
hanging, elbow at 90 degrees (forearm pointing forward, +x), wrist pitched by 90 degrees so that
the tool z-axis points straight up; the dough rests on the fingers above the tool origin.
"""

from __future__ import annotations

import math

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError
from tosscatch.robots.hand import TOSSING_HAND_FINGERTIPS_TOOL
from tosscatch.robots.robot import LinkInertia, Robot

__all__ = ["RODYMAN_LIMITS", "RODYMAN_PARAMS", "rodyman_home_configuration", "rodyman_right_arm"]

#: The assumed RoDyMan right-arm parameters (SI units); see the module docstring for sources.
RODYMAN_PARAMS: dict[str, float] = {
    "l0y": 0.30,  # [m]
    "l0z": 1.45,  # [m]
    "l1": 0.32,  # [m]
    "l2": 0.30,  # [m]
    "l3": 0.10,  # [m]
    "gravity": 9.81,  # [m/s^2]
    "m_shoulder": 0.5,  # [kg] each of links 1 and 2
    "r_shoulder": 0.05,  # [m]
    "m_upper_arm": 2.24,  # [kg] link 3
    "com_upper_arm": 0.436,  # [-] fraction of l1 from the shoulder
    "rho_upper_arm": 0.322,  # [-] radius of gyration / l1
    "r_upper_arm": 0.05,  # [m] cylinder radius for the axial inertia
    "m_forearm": 1.28,  # [kg] link 4
    "com_forearm": 0.430,  # [-] fraction of l2 from the elbow
    "rho_forearm": 0.303,  # [-]
    "r_forearm": 0.04,  # [m]
    "m_wrist": 0.3,  # [kg] each of links 5 and 6
    "r_wrist": 0.04,  # [m]
    "m_hand": 0.48,  # [kg] link 7
    "com_hand": 0.5,  # [-] fraction of l3 from the wrist
    "rho_hand": 0.297,  # [-]
    "r_hand": 0.03,  # [m]
    "wrist_roll_speed_limit": 60.0,  # [rad/s] joint 7 (see "Joint limits")
}

_DEG = math.pi / 180.0
#: Assumed joint limits of joints 1-6 (module docstring, "Joint limits"); joint 7 is
#: continuous with speed ``wrist_roll_speed_limit``.
RODYMAN_LIMITS: dict[str, tuple[float, ...]] = {
    "position": tuple(x * _DEG for x in (170.0, 120.0, 170.0, 120.0, 170.0, 120.0)),  # [rad] +-
    "velocity": tuple(x * _DEG for x in (98.0, 98.0, 100.0, 130.0, 140.0, 180.0)),  # [rad/s]
    "torque": (176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0),  # [N m], joints 1-7
}


def _sphere(mass: float, radius: float, centre: Array) -> LinkInertia:
    return LinkInertia(mass, centre, np.eye(3) * (0.4 * mass * radius**2))


def _rod_down(
    mass: float, length: float, com_fraction: float, rho: float, radius: float, top: Array
) -> LinkInertia:
    """A segment hanging along ``-z`` from ``top`` (base axes at q = 0)."""
    transverse = mass * (rho * length) ** 2  # [kg m^2]
    axial = 0.5 * mass * radius**2  # [kg m^2]
    com = top - np.array([0.0, 0.0, com_fraction * length])
    return LinkInertia(mass, com, np.diag([transverse, transverse, axial]))


#: Valid range of each parameter, ``(lo, hi, lo_open)`` (``lo_open``: ``lo`` excluded).
_RANGES: dict[str, tuple[float, float, bool]] = {
    "l0y": (-math.inf, math.inf, False),  # [m] either side of the torso
    "l0z": (-math.inf, math.inf, False),  # [m]
    "com_upper_arm": (0.0, 1.0, False),  # [-] fractions of a segment
    "com_forearm": (0.0, 1.0, False),
    "com_hand": (0.0, 1.0, False),
    "gravity": (0.0, math.inf, False),  # [m/s^2] 0: no gravity
}
_POSITIVE = (0.0, math.inf, True)  # lengths, masses, radii, radii of gyration, speed


def _validated_params(overrides: dict[str, float]) -> dict[str, float]:
    """:data:`RODYMAN_PARAMS` with ``overrides``, each checked under the name the caller used.

    Raises:
        RobotError: unknown key, a value that is not a real number, or out of its range.
    """
    p = dict(RODYMAN_PARAMS)
    for key, value in overrides.items():
        if key not in p:
            raise RobotError(key, f"unknown RoDyMan parameter; valid keys: {sorted(p)}")
        x = v.scalar(value, key, RobotError)  # rejects strings and bools, NaN and inf
        lo, hi, lo_open = _RANGES.get(key, _POSITIVE)
        if lo_open and x <= lo:
            raise RobotError(key, f"must be > {lo:g}, got {x:g}")
        if x < lo or x > hi:
            bounds = f">= {lo:g}" if math.isinf(hi) else f"in [{lo:g}, {hi:g}]"
            raise RobotError(key, f"must be {bounds}, got {x:g}")
        p[key] = x
    return p


def rodyman_right_arm(**overrides: float) -> Robot:
    """The RoDyMan right arm of Satici Sec. VII with the assumed parameters.

    Args:
        overrides: replacements for entries of :data:`RODYMAN_PARAMS` (e.g. ``l1=0.3``);
            unknown keys raise.

    Returns:
        A 7-joint :class:`Robot` (joints ``joint1..joint7``) with frames ``shoulder``,
        ``elbow``, ``wrist`` (on links 3, 4, 7 at the joint points) and ``tool`` at
        ``g_st(0)``; ``params`` holds the parameter table.

    Raises:
        RobotError: an unknown key, or a value that is not a real number or is out of range
            (lengths ``l1, l2, l3``, masses, radii, ``rho_*`` and the roll speed limit > 0;
            ``com_*`` in [0, 1]; ``gravity`` >= 0), named as passed (``l1``, ``m_hand``).
    """
    p = _validated_params(overrides)
    l0y, l0z, l1, l2, l3 = p["l0y"], p["l0z"], p["l1"], p["l2"], p["l3"]
    s60, c60 = math.sin(math.pi / 3.0), math.cos(math.pi / 3.0)
    omegas = np.array(
        [
            [0.0, -s60, c60],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ]
    )
    shoulder = np.array([0.0, -l0y, l0z])
    elbow = np.array([0.0, -l0y, l0z - l1])
    wrist = np.array([0.0, -l0y, l0z - l1 - l2])
    points = np.array([shoulder, shoulder, shoulder, elbow, wrist, wrist, wrist])
    home = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, -l0y],
            [0.0, 0.0, -1.0, l0z - l1 - l2 - l3],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    inertias = [
        _sphere(p["m_shoulder"], p["r_shoulder"], shoulder),
        _sphere(p["m_shoulder"], p["r_shoulder"], shoulder),
        _rod_down(
            p["m_upper_arm"], l1, p["com_upper_arm"], p["rho_upper_arm"], p["r_upper_arm"], shoulder
        ),
        _rod_down(p["m_forearm"], l2, p["com_forearm"], p["rho_forearm"], p["r_forearm"], elbow),
        _sphere(p["m_wrist"], p["r_wrist"], wrist),
        _sphere(p["m_wrist"], p["r_wrist"], wrist),
        _rod_down(p["m_hand"], l3, p["com_hand"], p["rho_hand"], p["r_hand"], wrist),
    ]

    def at(point: Array) -> Array:
        T = np.eye(4)
        T[:3, 3] = point
        return T

    position = np.array([*RODYMAN_LIMITS["position"], np.inf])
    return Robot.from_screws(
        omegas,
        points,
        home,
        inertias,
        joint_limits=(-position, position),
        velocity_limits=[*RODYMAN_LIMITS["velocity"], p["wrist_roll_speed_limit"]],
        torque_limits=RODYMAN_LIMITS["torque"],
        extra_frames={
            "shoulder": (3, at(shoulder)),
            "elbow": (4, at(elbow)),
            "wrist": (7, at(wrist)),
        },
        gravity=(0.0, 0.0, -p["gravity"]),
        params=p,
        name="rodyman_right_arm",
        home_configuration=rodyman_home_configuration(),
        fingertips_tool=TOSSING_HAND_FINGERTIPS_TOOL,
    )


def rodyman_home_configuration() -> Array:
    """Initial configuration holding the dough palm-up, shape (7,) [rad].

    ``q = [0, 0, 0, pi/2, 0, pi/2, 0]``: rotating the elbow (axis ``-y``) by ``+pi/2`` turns
    the forearm from ``-z`` to ``+x``; rotating the wrist joint 6 (axis ``-y``) by ``+pi/2``
    turns the tool z-axis from ``+x`` to ``+z``. So ``R_st = diag(-1, -1, 1)`` and the tool
    origin is at ``[l2, -l0y, l0z - l1 + l3]`` (whatever the lengths).
    """
    return np.array([0.0, 0.0, 0.0, math.pi / 2.0, 0.0, math.pi / 2.0, 0.0])
