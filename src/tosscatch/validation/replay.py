"""Each phase of a run replayed in MuJoCo, separately, from the run's own record.

- **Toss** (:func:`replay_toss`): the dough rests on the fingertips of the still hand for
  ``settle_time``, then the hand follows the recorded tool motion (interpolated,
  :class:`~tosscatch.validation.motion.ToolMotion`) from the toss start to the release
  sample; the fingers open at the release (the contacts end there), so the dough's twist at
  that instant is MuJoCo's release twist. Finger forces are averaged over each control
  period of the run (issue 15: per-step forces spike at the samples).
- **Flight** (:func:`replay_flight`): the dough alone from a release state (ours, or MuJoCo's
  from the toss) to the contact time, on MuJoCo's RK4 (without contacts nothing needs the
  semi-implicit Euler of the contact phases, whose first-order error alone would put the
  centre ``g h t / 2``, about 0.4 mm, off after 0.45 s). In air the wrench is ours
  (:func:`tosscatch.bodies.aero_wrench` with the run's radius law) applied to MuJoCo's state
  each step, so the flight compares the rigid-body integration and MuJoCo's constant
  inertia against our stretching dough, not two air models.
- **Catch** (:func:`replay_catch`): restarted from the recorded dough state at least
  ``catch_lead`` before the recorded contact, where the record's fingertips are still at
  least ``start_clearance`` below the dough (:func:`.gap.catch_start_index`: the run models
  no contact before its contact sample, and its hand may reach the dough earlier), with the
  dough's radius, thickness and inertia at the contact; MuJoCo's fingertip distances at the
  restart are checked against the record's gaps, and the record's own first touch
  (:func:`.gap.first_touch`) is reported beside MuJoCo's first contact. The hand follows
  the record to the contact, then the run's absorb (its logged tool poses, body twists by
  central differences: :func:`~tosscatch.validation.motion.body_twists_from_poses`) to its
  end, and is then held still for the rest of ``hold_time`` after the contact (without an
  absorb, as in ``stop`` mode, it is held still from the contact on).

Every step checks the state for NaN/Inf and counts MuJoCo's warnings; a replay reports them
instead of raising.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.bodies import Dough, aero_wrench
from tosscatch.validation.frames import (
    body_twist_from_free_qvel,
    free_qpos_from_pose,
    free_qvel_from_body_twist,
    pose_from_free_qpos,
)
from tosscatch.validation.gap import (
    FirstTouch,
    catch_start_index,
    first_touch,
    mujoco_gaps,
    record_gaps,
)
from tosscatch.validation.motion import ToolMotion, body_twists_from_poses
from tosscatch.validation.record import RunRecord
from tosscatch.validation.scene import MujocoParams, Scene, SceneSpec, build_scene, import_mujoco

__all__ = [
    "CatchReplay",
    "FlightReplay",
    "TossReplay",
    "replay_catch",
    "replay_flight",
    "replay_toss",
]


@dataclass(frozen=True)
class TossReplay:
    """MuJoCo's toss (module docstring); forces are averages over control periods.

    Attributes:
        mu: the Coulomb coefficient of the replay [-].
        release_time: [s]; release_twist_ours, release_twist_mujoco: body ``[v; w]`` (6,)
            [m/s, rad/s] of the dough at the release.
        relative_error: ``max |V_mujoco - V_ours| / max |V_ours|`` (the entry norm of the
            run's own ``release_twist_error_relative``) [-].
        yaw_slip_deg: rotation of the dough relative to the hand about the tool z-axis from
            the toss start to the release [deg]; in_plane_slip: its displacement in the
            tool's xy-plane [m]; slip_speed_at_release: speed of the dough's centre relative
            to the hand's point under it, in that plane [m/s]; max_slip_speed: the
            largest in-plane speed of the dough over a fingertip relative to it, at the end
            of each control period [m/s].
        min_normal_force: smallest period-averaged normal force of any finger [N].
        peak_friction_demand: largest ``|f_t| / f_n`` of any pushing finger and period [-]
            (a sliding finger sits at mu); peak_torsion_demand: largest ``|m_z| / f_n`` [m].
        contact_lost: some finger's period-averaged normal force was zero before the
            release; contact_lost_at: the first such period's start [s] (or ``None``).
        max_penetration: deepest contact [m]; warnings: MuJoCo warnings raised;
        finite: the state stayed finite.
    """

    mu: float
    release_time: float
    release_twist_ours: Array
    release_twist_mujoco: Array
    relative_error: float
    yaw_slip_deg: float
    in_plane_slip: float
    slip_speed_at_release: float
    max_slip_speed: float
    min_normal_force: float
    peak_friction_demand: float
    peak_torsion_demand: float
    contact_lost: bool
    contact_lost_at: float | None
    max_penetration: float
    warnings: int
    finite: bool
    release_pose_mujoco: Array  # (4, 4) the dough at the release in MuJoCo


@dataclass(frozen=True)
class FlightReplay:
    """MuJoCo's flight against ours at the contact time (module docstring).

    Attributes:
        start: ``"ours"`` (our release state) or ``"mujoco"`` (MuJoCo's toss).
        duration: release to contact [s]; air: the air's wrench was applied.
        position_ours, position_mujoco: the dough's centre at the contact (3,) [m], world.
        position_deviation: their distance [m]; normal_angle_deg: between the normals [deg].
        spin_ours, spin_mujoco: ``w_z`` at the contact [rad/s] (body axes).
        inertia_ratio: our ``I_zz`` at the release over ours at the contact [-]; MuJoCo's
            inertia is constant, so ``spin_mujoco * inertia_ratio`` is the spin our
            stretching dough has if angular momentum about the normal is conserved:
            spin_mujoco_stretched.
        warnings: MuJoCo warnings; finite: the state stayed finite.
    """

    start: str
    duration: float
    air: bool
    position_ours: Array
    position_mujoco: Array
    position_deviation: float
    normal_angle_deg: float
    spin_ours: float
    spin_mujoco: float
    inertia_ratio: float
    spin_mujoco_stretched: float
    warnings: int
    finite: bool


@dataclass(frozen=True)
class CatchReplay:
    """MuJoCo's catch and hold (module docstring); heights and drift in the tool frame.

    Attributes:
        mu: [-]; start_time: the replay's start [s]; contact_time: the recorded contact [s];
        hold_time: replayed after the contact [s].
        first_contact_time: MuJoCo's first contact [s] (``None``: never touched).
        slip_speed_at_contact: largest tangential speed of the dough relative to the hand
            at a contact point at the first contact [m/s]; impact_speed: the approach speed
            along the tool z-axis then [m/s].
        bounce_height: highest rise of the dough's centre above its resting height after
            the first contact [m]; time_airborne: time without contact after it [s].
        drift: in-plane displacement of the centre on the hand, first contact to end [m].
        tilt_deg: dough normal to tool z-axis at the end [deg].
        spin_left: dough spin about its normal relative to the hand at the end [rad/s].
        height_at_end: the centre above its resting height at the end [m].
        contact_share_end: share of the last 20 ms in contact [-].
        inside_support: the centre lies over the hull of the fingertips and palm at the end.
        max_penetration: [m]; warnings: MuJoCo warnings; finite: stayed finite.
        start_gap_ours, start_gap_mujoco: the least fingertip gap below the dough at the
            restart [m], the record's and MuJoCo's distance (:mod:`.gap`).
        touch_ours: where the record's hand first reaches the dough before the contact.
    """

    mu: float
    start_time: float
    contact_time: float
    hold_time: float
    first_contact_time: float | None
    slip_speed_at_contact: float
    impact_speed: float
    bounce_height: float
    time_airborne: float
    drift: float
    tilt_deg: float
    spin_left: float
    height_at_end: float
    contact_share_end: float
    inside_support: bool
    max_penetration: float
    warnings: int
    finite: bool
    start_gap_ours: float
    start_gap_mujoco: float
    touch_ours: FirstTouch


# -- shared helpers ---------------------------------------------------------------------


def _scene_spec(record: RunRecord, mu: float, index: int) -> SceneSpec:
    """The scene of ``record`` with the dough's shape at sample ``index`` (MuJoCo keeps it)."""
    radius, thickness = float(record.dough_radius[index]), float(record.dough_thickness[index])
    return SceneSpec(
        mass=record.mass,
        inertia=_inertia(record.mass, radius, thickness),
        radius=radius,
        thickness=thickness,
        finger_points_tool=record.finger_points_tool,
        palm_centre_tool=record.palm_centre_tool,
        mu=mu,
        torsional_friction=record.torsional_friction,
        gravity=record.gravity,
    )


def _inertia(mass: float, radius: float, thickness: float) -> tuple[float, float, float]:
    a, c = Dough(mass=mass, radius=radius, thickness=thickness).principal_inertia()
    return a, a, c


def _step_size(record: RunRecord, params: MujocoParams) -> tuple[float, int]:
    """The MuJoCo step [s] and steps per control period of the run."""
    period = float(np.median(np.diff(record.t[: record.release_index + 1])))
    n = max(1, round(period / params.timestep))
    return period / n, n


def _tool_track(motion: ToolMotion, t0: float, h: float, steps: int) -> tuple[Array, Array]:
    """Free-joint ``qpos`` at each step start and ``qvel`` at its midpoint, (steps, 7/6)."""
    qpos, qvel = np.empty((steps, 7)), np.empty((steps, 6))
    for i in range(steps):
        T, _ = motion.at(t0 + i * h)
        T_mid, V_mid = motion.at(t0 + (i + 0.5) * h)
        qpos[i] = free_qpos_from_pose(T)
        qvel[i] = free_qvel_from_body_twist(T_mid[:3, :3], V_mid)
    return qpos, qvel


def _set_body(scene: Scene, which: str, T: Array, V_body: Array) -> None:
    d = scene.data
    qs, vs = (
        (scene.dough_qpos, scene.dough_qvel)
        if which == "dough"
        else (scene.tool_qpos, scene.tool_qvel)
    )
    d.qpos[qs] = free_qpos_from_pose(T)
    d.qvel[vs] = free_qvel_from_body_twist(T[:3, :3], V_body)


def _dough(scene: Scene) -> tuple[Array, Array]:
    """The dough's pose (4, 4) and body twist (6,) now."""
    T = pose_from_free_qpos(scene.data.qpos[scene.dough_qpos])
    return T, body_twist_from_free_qvel(T[:3, :3], scene.data.qvel[scene.dough_qvel])


def _hand_wrenches(mujoco: Any, scene: Scene, out: Array) -> float:
    """Add each hand geom's force on the dough (world, [N]) and torque about the contact
    normal (world, [N m]) into ``out`` (geoms, 6); returns the deepest penetration [m]."""
    m, d = scene.model, scene.data
    deepest = 0.0
    f6 = np.empty(6)
    index = {g: i for i, g in enumerate(scene.hand_geoms)}
    for c in range(d.ncon):
        con = d.contact[c]
        g1, g2 = int(con.geom[0]), int(con.geom[1])
        other = g2 if g1 == scene.dough_geom else g1
        if other not in index:
            continue
        mujoco.mj_contactForce(m, d, c, f6)
        frame = np.asarray(con.frame).reshape(3, 3)  # rows: normal (geom1 -> geom2), t1, t2
        sign = -1.0 if g1 == scene.dough_geom else 1.0  # the force on the dough
        out[index[other], :3] += sign * (frame.T @ f6[:3])
        out[index[other], 3:] += sign * f6[3] * frame[0]
        deepest = max(deepest, -float(con.dist))
    return deepest


def _warnings(scene: Scene) -> int:
    return int(sum(int(w.number) for w in scene.data.warning))


def _finite(scene: Scene) -> bool:
    d = scene.data
    return bool(np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)))


def _finger_slip(scene: Scene, points_tool: Array) -> float:
    """Largest in-plane speed of the dough's material points at the fingertips relative to
    the hand's [m/s] (the plane of the hand, tool xy), from the current state."""
    d = scene.data
    T_t = pose_from_free_qpos(d.qpos[scene.tool_qpos])
    T_d = pose_from_free_qpos(d.qpos[scene.dough_qpos])
    v_t, v_d = d.qvel[scene.tool_qvel], d.qvel[scene.dough_qvel]
    w_t, w_d = T_t[:3, :3] @ v_t[3:], T_d[:3, :3] @ v_d[3:]
    x = T_t[:3, 3] + points_tool @ T_t[:3, :3].T  # fingertip points, world
    rel = (v_d[:3] + np.cross(w_d, x - T_d[:3, 3])) - (v_t[:3] + np.cross(w_t, x - T_t[:3, 3]))
    z = T_t[:3, 2]
    return float(np.max(np.linalg.norm(rel - np.outer(rel @ z, z), axis=1)))


# -- toss -------------------------------------------------------------------------------


def replay_toss(
    record: RunRecord, params: MujocoParams | None = None, mu: float | None = None
) -> TossReplay:
    """Replay the toss from rest in the grasp to the release (module docstring).

    Args:
        record: the run.
        params: MuJoCo settings (default :class:`MujocoParams()`).
        mu: Coulomb coefficient (default: the run's).
    """
    params = params if params is not None else MujocoParams()
    mujoco = import_mujoco()
    mu = record.mu if mu is None else float(mu)
    ri = record.release_index
    h, per_period = _step_size(record, params)
    scene = build_scene(_scene_spec(record, mu, 0), params, h)
    m, d = scene.model, scene.data
    k = scene.fingers
    t0, t_r = float(record.t[0]), float(record.t[ri])
    motion = ToolMotion(
        record.t[: ri + 1], record.T_world_tool[: ri + 1], record.V_tool_body[: ri + 1]
    )
    _set_body(scene, "tool", record.T_world_tool[0], np.zeros(6))
    _set_body(scene, "dough", record.T_world_dough[0], record.V_dough_body[0])
    mujoco.mj_forward(m, d)
    for _ in range(round(params.settle_time / h)):  # rest in the still hand
        _set_body(scene, "tool", record.T_world_tool[0], np.zeros(6))
        mujoco.mj_step(m, d)
    rel0 = np.linalg.inv(record.T_world_tool[0]) @ _dough(scene)[0]
    steps = round((t_r - t0) / h)
    qpos, qvel = _tool_track(motion, t0, h, steps)
    acc = np.zeros((k + 1, 6))
    min_normal, demand, torsion, deepest = math.inf, 0.0, 0.0, 0.0
    lost_at: float | None = None
    slip_max = 0.0
    finite = True
    for i in range(steps):
        d.qpos[scene.tool_qpos] = qpos[i]
        d.qvel[scene.tool_qvel] = qvel[i]
        mujoco.mj_step(m, d)
        deepest = max(deepest, _hand_wrenches(mujoco, scene, acc))
        if not _finite(scene):
            finite = False
            break
        if (i + 1) % per_period == 0:
            mean = acc / per_period
            z = pose_from_free_qpos(qpos[i])[:3, 2]  # the hand's normal, world
            slip_max = max(slip_max, _finger_slip(scene, record.finger_points_tool))
            f_n = mean[:k, :3] @ z
            f_t = np.linalg.norm(mean[:k, :3] - np.outer(f_n, z), axis=1)
            m_z = np.abs(mean[:k, 3:] @ z)
            min_normal = min(min_normal, float(np.min(f_n)))
            if np.min(f_n) <= 0.0 and lost_at is None:
                lost_at = t0 + (i + 1 - per_period) * h
            safe = np.maximum(f_n, 1e-12)
            demand = max(demand, float(np.max(np.where(f_n > 0.0, f_t / safe, 0.0))))
            torsion = max(torsion, float(np.max(np.where(f_n > 0.0, m_z / safe, 0.0))))
            acc[:] = 0.0
    T_d, V_d = _dough(scene)
    # Euler's velocities are staggered (the one after a step moved the pose over it, i.e.
    # the mid-step velocity); the twist at the release instant adds half a step's qacc.
    V_d += 0.5 * h * body_twist_from_free_qvel(T_d[:3, :3], d.qacc[scene.dough_qvel])
    V_ours = record.V_dough_body[ri]
    T_tool = record.T_world_tool[ri]
    rel = np.linalg.inv(T_tool) @ T_d
    R_slip = rel0[:3, :3].T @ rel[:3, :3]
    # the hand's velocity at the dough's centre, in the tool frame
    V_t = record.V_tool_body[ri]
    r_rel = rel[:3, 3]
    v_hand = V_t[:3] + np.cross(V_t[3:], r_rel)
    v_dough = T_tool[:3, :3].T @ (T_d[:3, :3] @ V_d[:3])
    slip_v = (v_dough - v_hand)[:2]
    return TossReplay(
        mu=mu,
        release_time=t_r,
        release_twist_ours=V_ours.copy(),
        release_twist_mujoco=V_d,
        relative_error=float(np.max(np.abs(V_d - V_ours)) / np.max(np.abs(V_ours))),
        yaw_slip_deg=math.degrees(math.atan2(R_slip[1, 0], R_slip[0, 0])),
        in_plane_slip=float(np.linalg.norm((rel[:3, 3] - rel0[:3, 3])[:2])),
        slip_speed_at_release=float(np.linalg.norm(slip_v)),
        max_slip_speed=slip_max,
        min_normal_force=min_normal,
        peak_friction_demand=demand,
        peak_torsion_demand=torsion,
        contact_lost=lost_at is not None,
        contact_lost_at=lost_at,
        max_penetration=deepest,
        warnings=_warnings(scene),
        finite=finite,
        release_pose_mujoco=T_d,
    )


# -- flight -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _AirState:
    R: Array
    v: Array
    omega: Array


def _air_wrench(record: RunRecord) -> Any:
    """Our air's body wrench ``f(t, state)`` of the run, or ``None`` in a vacuum."""
    from tosscatch.scenarios.pizza.config import AeroParams, DoughParams, make_dough

    p = record.params
    air = dict(p.get("aero", {}))
    if not air.get("enabled", False):
        return None
    if "wind" in air:
        air["wind"] = tuple(air["wind"])
    aero = AeroParams(**air)
    dough = make_dough(
        DoughParams(**p.get("dough", {})), stretch_start=float(record.t[record.release_index])
    )
    return aero_wrench(aero.model(), dough.shape)


def replay_flight(
    record: RunRecord,
    params: MujocoParams | None = None,
    start: tuple[Array, Array] | None = None,
) -> FlightReplay:
    """Fly the dough from the release to the recorded contact (module docstring).

    Args:
        record: the run (it must have a contact, ``contact_index >= 0``).
        params: MuJoCo settings.
        start: the release state ``(T_world_dough, V_body)``; default: ours.
    """
    params = params if params is not None else MujocoParams()
    mujoco = import_mujoco()
    ri, ci = record.release_index, record.contact_index
    h, _ = _step_size(record, params)
    r0, h0 = float(record.dough_radius[ri]), float(record.dough_thickness[ri])
    I0 = _inertia(record.mass, r0, h0)
    spec = SceneSpec(
        record.mass, I0, r0, h0, None, record.palm_centre_tool, 0.0, 0.0, record.gravity
    )
    scene = build_scene(spec, params, h, integrator="RK4")
    m, d = scene.model, scene.data
    T0, V0 = (record.T_world_dough[ri], record.V_dough_body[ri]) if start is None else start
    _set_body(scene, "dough", T0, V0)
    mujoco.mj_forward(m, d)
    wrench = _air_wrench(record)
    t_r, t_c = float(record.t[ri]), float(record.t[ci])
    steps = math.floor((t_c - t_r) / h + 1e-9)
    rest = (t_c - t_r) - steps * h
    finite = True
    for i in range(steps + (1 if rest > 1e-12 else 0)):
        if i == steps:
            m.opt.timestep = rest
        if wrench is not None:
            T, V = _dough(scene)
            R = T[:3, :3]
            F = wrench(t_r + i * h, _AirState(R, R @ V[:3], V[3:]))
            d.xfrc_applied[scene.dough_body, :3] = R @ F[:3]
            d.xfrc_applied[scene.dough_body, 3:] = R @ F[3:]
        mujoco.mj_step(m, d)
        if not _finite(scene):
            finite = False
            break
    m.opt.timestep = h
    T_mj, V_mj = _dough(scene)
    T_ours, V_ours = record.T_world_dough[ci], record.V_dough_body[ci]
    I_c = _inertia(record.mass, float(record.dough_radius[ci]), float(record.dough_thickness[ci]))
    ratio = I0[2] / I_c[2]
    cos_n = float(np.clip(T_mj[:3, 2] @ T_ours[:3, 2], -1.0, 1.0))
    return FlightReplay(
        start="ours" if start is None else "mujoco",
        duration=t_c - t_r,
        air=wrench is not None,
        position_ours=T_ours[:3, 3].copy(),
        position_mujoco=T_mj[:3, 3].copy(),
        position_deviation=float(np.linalg.norm(T_mj[:3, 3] - T_ours[:3, 3])),
        normal_angle_deg=math.degrees(math.acos(cos_n)),
        spin_ours=float(V_ours[5]),
        spin_mujoco=float(V_mj[5]),
        inertia_ratio=ratio,
        spin_mujoco_stretched=float(V_mj[5]) * ratio,
        warnings=_warnings(scene),
        finite=finite,
    )


# -- catch ------------------------------------------------------------------------------


def _inside(point: Array, polygon: Array) -> bool:
    """Whether a 2D point lies in the convex hull of ``polygon`` (n, 2)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(polygon)
    # hull.equations: rows [a, b, c] with a x + b y + c <= 0 inside
    return bool(np.all(hull.equations[:, :2] @ point + hull.equations[:, 2] <= 1e-12))


def _catch_motion(record: RunRecord, si: int, ci: int) -> ToolMotion:
    """The hand's motion from sample ``si`` to the contact ``ci``, then along the absorb."""
    t, T, V = (
        record.t[si : ci + 1],
        record.T_world_tool[si : ci + 1],
        record.V_tool_body[si : ci + 1],
    )
    after = record.absorb_t > t[-1] + 1e-12  # the absorb's first tick is the contact sample
    if np.count_nonzero(after) >= 2:
        t_a, T_a = record.absorb_t, record.absorb_T_world_tool
        V_a = body_twists_from_poses(t_a, T_a)[after]
        t, T, V = (np.concatenate((x, y)) for x, y in ((t, t_a[after]), (T, T_a[after]), (V, V_a)))
    return ToolMotion(t, T, V)


def replay_catch(
    record: RunRecord, params: MujocoParams | None = None, mu: float | None = None
) -> CatchReplay:
    """Replay the catch from shortly before the contact and hold (module docstring).

    Args:
        record: the run (it must have a contact, ``contact_index >= 0``).
        params: MuJoCo settings.
        mu: Coulomb coefficient (default: the run's).
    """
    params = params if params is not None else MujocoParams()
    mujoco = import_mujoco()
    mu = record.mu if mu is None else float(mu)
    ci = record.contact_index
    h, _ = _step_size(record, params)
    t_c = float(record.t[ci])
    si = catch_start_index(record, params.catch_lead, params.start_clearance)
    scene = build_scene(_scene_spec(record, mu, ci), params, h)
    m, d = scene.model, scene.data
    t0 = float(record.t[si])
    motion = _catch_motion(record, si, ci)
    end = max(t_c + params.hold_time, float(motion.t[-1]))
    steps = round((end - t0) / h)
    qpos, qvel = _tool_track(motion, t0, h, steps)
    _set_body(scene, "dough", record.T_world_dough[si], record.V_dough_body[si])
    d.qpos[scene.tool_qpos], d.qvel[scene.tool_qvel] = qpos[0], qvel[0]
    mujoco.mj_forward(m, d)
    gap_ours = float(np.min(record_gaps(record, np.array([si]))))
    gap_mujoco = float(np.min(mujoco_gaps(mujoco, scene)))
    z_rest = float(np.mean(record.finger_points_tool[:, 2])) + 0.5 * float(
        record.dough_thickness[ci]
    )  # tool frame [m]
    p_rel = np.empty((steps, 3))
    touching = np.zeros(steps, dtype=bool)
    first: int | None = None
    slip_speed = impact = 0.0
    deepest = 0.0
    scratch = np.zeros((scene.fingers + 1, 6))
    finite = True
    T_d = np.eye(4)
    for i in range(steps):
        d.qpos[scene.tool_qpos] = qpos[i]
        d.qvel[scene.tool_qvel] = qvel[i]
        before = (d.qpos.copy(), d.qvel.copy())  # the contacts are found at this state
        mujoco.mj_step(m, d)
        if not _finite(scene):
            finite = False
            p_rel, touching = p_rel[:i], touching[:i]
            break
        deepest = max(deepest, _hand_wrenches(mujoco, scene, scratch))
        touching[i] = d.ncon > 0
        T_tool = pose_from_free_qpos(d.qpos[scene.tool_qpos])
        T_d, V_d = _dough(scene)
        p_rel[i] = T_tool[:3, :3].T @ (T_d[:3, 3] - T_tool[:3, 3])
        if touching[i] and first is None:
            first = i
            T_t0 = pose_from_free_qpos(before[0][scene.tool_qpos])
            T_d0 = pose_from_free_qpos(before[0][scene.dough_qpos])
            v_tool, v_dough = before[1][scene.tool_qvel], before[1][scene.dough_qvel]
            w_tool = T_t0[:3, :3] @ v_tool[3:]
            v_d, w_d = v_dough[:3], T_d0[:3, :3] @ v_dough[3:]
            z = T_t0[:3, 2]
            for c in range(d.ncon):
                x = np.asarray(d.contact[c].pos)
                rel = (v_d + np.cross(w_d, x - T_d0[:3, 3])) - (
                    v_tool[:3] + np.cross(w_tool, x - T_t0[:3, 3])
                )
                slip_speed = max(slip_speed, float(np.linalg.norm(rel - (rel @ z) * z)))
                impact = max(impact, float(-(rel @ z)))
    n = p_rel.shape[0]
    T_tool = pose_from_free_qpos(d.qpos[scene.tool_qpos])
    T_d, V_d = _dough(scene)
    tail = max(1, round(0.02 / h))
    if first is None:
        bounce = drift = airborne = 0.0
        first_time = None
    else:
        bounce = max(0.0, float(np.max(p_rel[first:, 2]) - z_rest))
        drift = float(np.linalg.norm(p_rel[-1, :2] - p_rel[first, :2]))
        airborne = float(np.count_nonzero(~touching[first:])) * h
        first_time = t0 + (first + 1) * h
    support = np.vstack(
        (
            record.finger_points_tool[:, :2],
            record.palm_centre_tool[:2]
            + np.array([[sx, sy] for sx in (-1, 1) for sy in (-1, 1)]) * params.palm_half_size[:2],
        )
    )
    w_rel = T_d[:3, :3] @ V_d[3:] - T_tool[:3, :3] @ d.qvel[scene.tool_qvel][3:]
    cos_t = float(np.clip(T_d[:3, 2] @ T_tool[:3, 2], -1.0, 1.0))
    return CatchReplay(
        mu=mu,
        start_time=t0,
        contact_time=t_c,
        hold_time=end - t_c,
        first_contact_time=first_time,
        slip_speed_at_contact=slip_speed,
        impact_speed=impact,
        bounce_height=bounce,
        time_airborne=airborne,
        drift=drift,
        tilt_deg=math.degrees(math.acos(cos_t)),
        spin_left=float(w_rel @ T_d[:3, 2]),
        height_at_end=float(p_rel[-1, 2] - z_rest) if n else math.nan,
        contact_share_end=float(np.mean(touching[-tail:])) if n else 0.0,
        inside_support=bool(n and _inside(p_rel[-1, :2], support)),
        max_penetration=deepest,
        warnings=_warnings(scene),
        finite=finite,
        start_gap_ours=gap_ours,
        start_gap_mujoco=gap_mujoco,
        touch_ours=first_touch(record),
    )
