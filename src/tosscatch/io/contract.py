"""The pizza run folder's trajectory contract: the keys of ``trajectories.npz``, in one place.

Written by :mod:`tosscatch.scenarios.pizza.serialise` (and the toss scenario), read by the
animation (:mod:`tosscatch.viz.scene`) and the replay (:mod:`tosscatch.validation`); the
shapes and frames of each key are in ``docs/architecture.md``.
"""

from __future__ import annotations

__all__ = [
    "PIZZA_ABSORB_KEYS",
    "PIZZA_KEYS",
    "PIZZA_OPTIONAL_KEYS",
    "PIZZA_REPLAY_KEYS",
    "PIZZA_TOSS_KEYS",
]

#: Keys every pizza (and toss) run folder has; the animation needs them (``q`` as well).
PIZZA_KEYS: tuple[str, ...] = (
    "t",
    "arm_points_world",
    "T_world_tool",
    "T_world_dough",
    "dough_radius",
    "dough_thickness",
    "finger_points_world",
    "phase",
)

#: Keys a pizza run folder has when a catch was planned.
PIZZA_OPTIONAL_KEYS: tuple[str, ...] = (
    "dough_path_predicted",
    "tool_path_planned",
    "T_world_tool_catch",
)

#: Keys a replay in another contact simulator needs (pizza runs).
PIZZA_REPLAY_KEYS: tuple[str, ...] = (
    "V_tool_body",
    "V_dough_body",
    "release_index",
    "contact_index",
    "finger_points_tool",
    "palm_centre_tool",
)

#: Keys of the executed toss's joint motion (every pizza run): ``toss_t`` (N,) [s],
#: ``toss_q``, ``toss_qdot``, ``toss_tau`` (N, n) [rad, rad/s, N m] at the toss's control
#: ticks (release last); and, after a planned toss, its brake executed on the bare arm:
#: ``brake_t`` (M,), ``brake_q``, ``brake_qdot``, ``brake_tau`` (M, n), ``brake_T_world_tool``
#: (M, 4, 4) (the release first; empty (0, ...) arrays after the paper's toss).
PIZZA_TOSS_KEYS: tuple[str, ...] = (
    "toss_t",
    "toss_q",
    "toss_qdot",
    "toss_tau",
    "brake_t",
    "brake_q",
    "brake_qdot",
    "brake_tau",
    "brake_T_world_tool",
)

#: Keys of the absorb (every pizza run; empty (0, ...) arrays when it did not run): at its
#: control ticks from the contact (the first, at the catch sample's time) to the run's end,
#: ``absorb_t`` (M,) [s], ``absorb_q``, ``absorb_qdot``, ``absorb_tau`` (M, n) [rad, rad/s,
#: N m], ``absorb_T_world_tool`` and the plan's ``absorb_T_world_tool_planned`` (M, 4, 4),
#: ``absorb_T_world_dough`` (M, 4, 4) (the dough on the hand, its shape the one at contact),
#: ``absorb_arm_points_world`` (M, j, 3) and ``absorb_finger_points_world`` (M, k, 3) [m].
PIZZA_ABSORB_KEYS: tuple[str, ...] = (
    "absorb_t",
    "absorb_q",
    "absorb_qdot",
    "absorb_tau",
    "absorb_T_world_tool",
    "absorb_T_world_tool_planned",
    "absorb_T_world_dough",
    "absorb_arm_points_world",
    "absorb_finger_points_world",
)
