"""The MuJoCo scene of a run: the dough as a free body, the hand as contact geoms on a tool.

The dough is a cylinder (the run's radius and thickness) on a free joint, its frame at the
centre of mass with the principal axes of our dough (z the disc's normal), with the run's
mass and inertia. The hand is a **heavy free-joint body** (``tool_mass``, gravity
compensated) carrying the fingertips (spheres whose tops are the run's contact points) and
the palm (a box whose top face is the tool's xy-plane at the tool origin); the replay
overwrites its ``qpos`` and ``qvel`` before every step with the recorded motion. A mocap body
would not do: MuJoCo's contact solver sees a mocap body as motionless, so friction never
feels the hand's motion and the dough is not spun up. Because the tool is heavy, the contact
impulses of one step change its velocity by a negligible amount.

Contacts exist only as explicit ``<pair>`` elements between the dough and each hand geom,
with ``condim`` 4 (normal, two tangential, torsion: the soft finger of Satici Sec. II) on
elliptic cones; ``friction = [mu, mu, gamma, 0, 0]`` with ``gamma`` [m] the run's torsional
coefficient (MuJoCo's torsional friction is, like ours, a length: ``|m_z| <= gamma f_n``).
Friction lags the motion by its ``solreffriction`` time constant; two time steps keep that
lag negligible (issue 15: with 4 ms a spin-up to 49 rad/s lags by several degrees).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tosscatch._validate import Array
from tosscatch.errors import ValidationError

__all__ = ["MujocoParams", "Scene", "SceneSpec", "build_scene", "import_mujoco"]


def import_mujoco() -> Any:
    """MuJoCo's Python module.

    Raises:
        ValidationError: ``mujoco`` is not installed (with the command that installs it).
    """
    try:
        import mujoco
    except ImportError as err:
        raise ValidationError(
            "mujoco",
            "not installed; install the optional extra: pip install 'tosscatch[mujoco]'",
        ) from err
    return mujoco


@dataclass(frozen=True)
class MujocoParams:
    """Settings of the MuJoCo replay (assumed values, each with its reason).

    Attributes:
        timestep: MuJoCo step [s]; rounded so that a whole number of steps fills one control
            period of the run (0.2 ms: issue 15, small against the friction time constant).
        solref_steps: the normal contact's time constant in time steps (>= 2, MuJoCo's
            floor), critically damped: as stiff as MuJoCo allows (a softer one lags the
            toss's step in acceleration at its start: with 4 ms the dough sinks 1.9 mm into
            the fingertips and the friction demand there saturates at any mu).
        solreffriction_steps: friction time constant in time steps (>= 2).
        solimp: MuJoCo's impedance ``(d0, d_width, width [m], midpoint, power)``; 0.99 at
            depth keeps the friction leak (1 - d) small.
        fingertip_radius: radius of the fingertip spheres [m] (assumed: a 1 cm fingertip).
        palm_half_size: half sizes of the palm box ``(x, y, z)`` [m] (assumed: an 8 cm palm,
            1 cm thick, its top face at the tool origin).
        tool_mass: mass of the tool body [kg] (heavy: its velocity is overwritten anyway).
        settle_time: the dough rests in the still hand before the toss starts [s], so that
            the contacts reach their static penetration first.
        catch_lead: the catch replay starts at least this long before the recorded
            contact [s] ...
        start_clearance: ... at the latest sample where every recorded fingertip is at
            least this far below the dough's lower face [m] (assumed: 1 mm, a tenth of the
            dough's thickness; the run models no contact before its contact sample, so its
            hand may already be inside the dough there, and a replay started inside it
            would be kicked out in one step: :mod:`.gap`).
        hold_time: the catch replay lasts this long after the recorded contact [s].
    """

    timestep: float = 0.0002  # [s]
    solref_steps: float = 2.0  # [-]
    solreffriction_steps: float = 2.0  # [-]
    solimp: tuple[float, float, float, float, float] = (0.95, 0.99, 0.001, 0.5, 2.0)
    fingertip_radius: float = 0.005  # [m]
    palm_half_size: tuple[float, float, float] = (0.04, 0.04, 0.005)  # [m]
    tool_mass: float = 1000.0  # [kg]
    settle_time: float = 0.02  # [s]
    catch_lead: float = 0.01  # [s]
    start_clearance: float = 0.001  # [m]
    hold_time: float = 0.5  # [s]


@dataclass(frozen=True)
class SceneSpec:
    """What one phase's scene is made of (SI units, tool and dough frames).

    Attributes:
        mass: dough mass [kg].
        inertia: principal moments ``(I_xx, I_yy, I_zz)`` [kg m^2], dough frame.
        radius, thickness: the dough cylinder [m].
        finger_points_tool: fingertip contact points (k, 3) [m], tool frame; ``None``: a
            scene without a hand (free flight).
        palm_centre_tool: centre of the palm's top face (3,) [m], tool frame.
        mu: Coulomb coefficient [-]; torsional_friction: gamma [m].
        gravity: [m/s^2] along -z of the world.
    """

    mass: float
    inertia: tuple[float, float, float]
    radius: float
    thickness: float
    finger_points_tool: Array | None
    palm_centre_tool: Array
    mu: float
    torsional_friction: float
    gravity: float


@dataclass(frozen=True)
class Scene:
    """A built MuJoCo model and data with the ids the replay needs.

    Attributes:
        model, data: ``mujoco.MjModel``, ``mujoco.MjData``.
        dough_body, tool_body: body ids (``tool_body`` -1 without a hand).
        dough_geom: geom id of the dough; hand_geoms: fingertip ids then the palm's.
        dough_qpos, dough_qvel, tool_qpos, tool_qvel: slices of ``qpos`` / ``qvel``.
        fingers: the number of fingertips (hand_geoms[:fingers]).
    """

    model: Any
    data: Any
    dough_body: int
    tool_body: int
    dough_geom: int
    hand_geoms: tuple[int, ...]
    dough_qpos: slice
    dough_qvel: slice
    tool_qpos: slice
    tool_qvel: slice
    fingers: int


def _v(x: Any) -> str:
    return " ".join(f"{float(e):.12g}" for e in np.ravel(x))


def build_scene(
    spec: SceneSpec, params: MujocoParams, timestep: float, integrator: str = "Euler"
) -> Scene:
    """The MuJoCo model and data of ``spec`` (module docstring); bodies at the origin.

    Args:
        spec: the scene.
        params: the replay's settings.
        timestep: the step [s] (the caller rounds it to the control period).
        integrator: MuJoCo's ``"Euler"`` (semi-implicit, for contacts) or ``"RK4"``.

    Raises:
        ValidationError: MuJoCo missing, or a scene MuJoCo rejects.
    """
    mujoco = import_mujoco()
    r_tip = params.fingertip_radius
    hx, hy, hz = params.palm_half_size
    tc = max(params.solreffriction_steps, 2.0) * timestep  # [s]
    tn = max(params.solref_steps, 2.0) * timestep  # [s]
    pair = (
        f'condim="4" friction="{spec.mu:.12g} {spec.mu:.12g} {spec.torsional_friction:.12g} '
        f'0 0" solref="{tn:.12g} 1" solreffriction="{tc:.12g} 1" '
        f'solimp="{_v(params.solimp)}"'
    )
    hand, pairs = "", ""
    if spec.finger_points_tool is not None:
        geoms = []
        for i, p in enumerate(np.asarray(spec.finger_points_tool, dtype=float)):
            centre = p - np.array([0.0, 0.0, r_tip])
            geoms.append(
                f'<geom name="finger{i}" type="sphere" size="{r_tip:.12g}" pos="{_v(centre)}" '
                'contype="0" conaffinity="0" rgba="0.4 0.4 0.4 1"/>'
            )
        palm = np.asarray(spec.palm_centre_tool, dtype=float) - np.array([0.0, 0.0, hz])
        geoms.append(
            f'<geom name="palm" type="box" size="{hx:.12g} {hy:.12g} {hz:.12g}" '
            f'pos="{_v(palm)}" contype="0" conaffinity="0" rgba="0.5 0.5 0.5 1"/>'
        )
        m_t = params.tool_mass
        hand = (
            f'<body name="tool" gravcomp="1"><freejoint name="tool"/>'
            f'<inertial pos="0 0 0" mass="{m_t:.12g}" diaginertia="{_v([m_t * 0.01] * 3)}"/>'
            + "".join(geoms)
            + "</body>"
        )
        names = [f"finger{i}" for i in range(len(spec.finger_points_tool))] + ["palm"]
        pairs = (
            "<contact>"
            + "".join(f'<pair geom1="dough" geom2="{n}" {pair}/>' for n in names)
            + "</contact>"
        )
    xml = f"""<mujoco model="tosscatch_replay">
  <option timestep="{timestep:.12g}" gravity="0 0 {-spec.gravity:.12g}" cone="elliptic"
          integrator="{integrator}"><flag multiccd="enable"/></option>
  <worldbody>
    <body name="dough"><freejoint name="dough"/>
      <inertial pos="0 0 0" mass="{spec.mass:.12g}" diaginertia="{_v(spec.inertia)}"/>
      <geom name="dough" type="cylinder" size="{spec.radius:.12g} {0.5 * spec.thickness:.12g}"
            contype="0" conaffinity="0" rgba="0.9 0.8 0.5 1"/>
    </body>
    {hand}
  </worldbody>
  {pairs}
</mujoco>"""
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as err:
        raise ValidationError("scene", f"MuJoCo rejected the scene: {err}") from err
    data = mujoco.MjData(model)
    dough = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "dough")
    tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "tool")
    geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "dough")
    k = 0 if spec.finger_points_tool is None else len(spec.finger_points_tool)
    hand_geoms = tuple(
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
        for n in ([f"finger{i}" for i in range(k)] + ["palm"] if k else [])
    )

    def joint_slices(name: str) -> tuple[slice, slice]:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        a, b = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        return slice(a, a + 7), slice(b, b + 6)

    dq, dv = joint_slices("dough")
    tq, tv = joint_slices("tool") if k else (slice(0, 0), slice(0, 0))
    return Scene(model, data, dough, tool, geom, hand_geoms, dq, dv, tq, tv, k)
