"""The one serialiser of a pizza run: ``summary.json``, ``trajectories.npz``, figures, table.

Everything a run folder holds is written from the phases' frozen results
(:class:`~tosscatch.scenarios.pizza.result.PizzaResult`): the summary's ``"toss"`` and
``"catch"`` objects are those results' fields (:func:`~tosscatch.scenarios.pizza.plain.plain`),
the trajectories are the run-folder contract (``docs/architecture.md``), and the printed
table (:func:`table_rows`) and the figures (:func:`write_figures`) read the summary and the
series. The animation reads ``trajectories.npz``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from tosscatch._validate import Array
from tosscatch.scenarios.pizza.paper import PAPER, differences
from tosscatch.scenarios.pizza.plain import plain
from tosscatch.scenarios.pizza.samples import after_release, fingers_in_tool

if TYPE_CHECKING:
    from tosscatch.scenarios.pizza.result import PizzaResult

__all__ = [
    "differences_of",
    "figure_names",
    "series_of",
    "summary_of",
    "table_rows",
    "trajectories_of",
    "write_figures",
]


def _t_min_manipulability(result: PizzaResult) -> float | None:
    s = result.series
    if not s["manipulability"].size:
        return None
    return float(s["t"][int(np.argmin(s["manipulability"]))])


def differences_of(result: PizzaResult) -> list[str]:
    """``summary.json``'s ``"differences_from_paper"``."""
    t_min = _t_min_manipulability(result)
    return differences(result.config, result.toss.report, result.catch, t_min)


def summary_of(result: PizzaResult) -> dict[str, Any]:
    """The ``summary.json`` content (without the fields the run-folder writer adds)."""
    return {
        "status": result.status,
        "reason": result.reason,
        "toss": result.toss.summary(),
        "catch": {} if result.catch is None else plain(result.catch),
        "params": result.config.as_dict(),
        "seed": result.config.seed,
        "paper": PAPER,
        "differences_from_paper": differences_of(result),
        "timing": plain(result.timing),
    }


def _catch_phases(result: PizzaResult, n: int) -> npt.NDArray[np.int8]:
    ph = np.ones(n, dtype=np.int8)
    if result.catch is not None and n:
        ph[-1] = 2  # the catch sample (caught or missed)
    return ph


def _replay_arrays(result: PizzaResult, fingers_tool: Array, phases: Array) -> dict[str, Array]:
    """What a replay in another contact simulator needs (:mod:`tosscatch.validation`).

    ``V_tool_body`` and ``V_dough_body`` (n, 6): body twists ``[v; w]`` [m/s, rad/s] of the
    tool and the dough at every sample; ``release_index``: the sample of the release (the
    toss's last); ``contact_index``: the sample where the dough reaches the hand (the
    catch time t_f, phase 2), -1 when the run ended before; ``finger_points_tool`` (k, 3) [m]:
    the fingertips' contact points in the tool frame (contact normal the tool z-axis);
    ``palm_centre_tool`` (3,) [m]: the palm, the tool origin (its plane is the tool's
    xy-plane, ``l_h`` below the dough's centre).
    """
    toss, flight, robot = result.toss, result.flight, result.robot
    from tosscatch.scenarios.pizza.arm_samples import tool_twists_along

    V_tool = [tool_twists_along(robot, toss.q, toss.qdot)]
    V_dough = [np.asarray(toss.V_so, dtype=float)]
    if flight is not None and len(flight.arm.V_tool) > 1:
        V_tool.append(flight.arm.V_tool[1:])
        d = flight.dough_true
        v_body = np.einsum("nji,nj->ni", d.R[1:], d.v[1:])
        V_dough.append(np.concatenate((v_body, d.omega[1:]), axis=1))
    contact = np.flatnonzero(phases == 2)
    return {
        "V_tool_body": np.concatenate(V_tool),
        "V_dough_body": np.concatenate(V_dough),
        "release_index": np.array(len(toss.t) - 1),
        "contact_index": np.array(int(contact[0]) if contact.size else -1),
        "finger_points_tool": np.asarray(fingers_tool, dtype=float),
        "palm_centre_tool": np.zeros(3),
    }


def _planned_paths(result: PizzaResult) -> dict[str, Array]:
    flight = result.flight
    if flight is None or flight.plan is None or flight.prediction is None:
        return {}
    plan = flight.plan
    ts = np.linspace(0.0, float(plan.t_f), 60)
    return {
        "tool_path_planned": np.array(
            [np.asarray(plan.sample(float(s)).T_world_tool)[:3, 3] for s in ts]
        ),
        "dough_path_predicted": flight.prediction.p_many(ts),
        "T_world_tool_catch": np.asarray(plan.tool_pose_f),
    }


def trajectories_of(result: PizzaResult) -> dict[str, Array]:
    """The run folder's ``trajectories.npz`` (contract: ``docs/architecture.md``)."""
    toss, flight, config = result.toss, result.flight, result.config
    n_toss = len(toss.t)
    fingers_tool = fingers_in_tool(toss)
    parts: dict[str, list[npt.NDArray[np.generic]]] = {
        "t": [toss.t],
        "q": [toss.q],
        "T_world_tool": [toss.g_st],
        "T_world_dough": [toss.g_so],
        "dough_radius": [np.full(n_toss, config.dough.radius)],
        "dough_thickness": [np.full(n_toss, config.dough.thickness)],
        "finger_points_world": [toss.finger_points_world],
        "phase": [np.zeros(n_toss, dtype=np.int8)],
    }
    optional: dict[str, Array] = {}
    if flight is not None and flight.arm.t.size > 0:
        s = after_release(flight, fingers_tool)
        for key, value in (
            ("t", s.t), ("q", flight.arm.q[1:]), ("T_world_tool", s.T_tool),
            ("T_world_dough", s.T_dough), ("dough_radius", s.radius),
            ("dough_thickness", s.thickness), ("finger_points_world", s.fingers),
            ("phase", _catch_phases(result, s.t.size)),
        ):  # fmt: skip
            parts[key].append(value)
        optional = _planned_paths(result)
    out = {key: np.concatenate(value) for key, value in parts.items()}
    from tosscatch.scenarios.pizza.arm_samples import joint_origins_along

    out["arm_points_world"] = joint_origins_along(result.robot, out["q"])
    out.update(optional)
    out.update(_replay_arrays(result, fingers_tool, out["phase"]))
    out.update(_toss_joint_arrays(result))
    out.update(_absorb_arrays(result, fingers_tool, out["arm_points_world"].shape[1]))
    return out


def _absorb_arrays(result: PizzaResult, fingers_tool: Array, joints: int) -> dict[str, Array]:
    """The absorb's executed ticks (``io.contract.PIZZA_ABSORB_KEYS``; empty without one)."""
    a, n, k = result.absorb, result.robot.n, len(fingers_tool)
    if a is None:
        return {
            "absorb_t": np.zeros(0), "absorb_q": np.zeros((0, n)),
            "absorb_qdot": np.zeros((0, n)), "absorb_tau": np.zeros((0, n)),
            "absorb_T_world_tool": np.zeros((0, 4, 4)),
            "absorb_T_world_tool_planned": np.zeros((0, 4, 4)),
            "absorb_T_world_dough": np.zeros((0, 4, 4)),
            "absorb_arm_points_world": np.zeros((0, joints, 3)),
            "absorb_finger_points_world": np.zeros((0, k, 3)),
        }  # fmt: skip
    from tosscatch.scenarios.pizza.arm_samples import joint_origins_along

    R, p = a.g_st[:, :3, :3], a.g_st[:, :3, 3]
    return {
        "absorb_t": a.t, "absorb_q": a.q, "absorb_qdot": a.qdot, "absorb_tau": a.tau,
        "absorb_T_world_tool": a.g_st, "absorb_T_world_tool_planned": a.g_st_planned,
        "absorb_T_world_dough": a.g_so,
        "absorb_arm_points_world": joint_origins_along(result.robot, a.q),
        "absorb_finger_points_world": p[:, None, :] + np.einsum("nij,kj->nki", R, fingers_tool),
    }  # fmt: skip


def _toss_joint_arrays(result: PizzaResult) -> dict[str, Array]:
    """The executed toss's and brake's joint motion (``io.contract.PIZZA_TOSS_KEYS``)."""
    toss, n = result.toss, result.robot.n
    out: dict[str, Array] = {
        "toss_t": toss.t, "toss_q": toss.q, "toss_qdot": toss.qdot, "toss_tau": toss.tau,
    }  # fmt: skip
    b = toss.brake
    if b is None:
        empty = np.zeros((0, n))
        out.update(brake_t=np.zeros(0), brake_q=empty, brake_qdot=empty, brake_tau=empty,
                   brake_T_world_tool=np.zeros((0, 4, 4)))  # fmt: skip
    else:
        t = b.t - b.t[0] + float(toss.t[-1])  # the scenario clock
        out.update(brake_t=t, brake_q=b.q, brake_qdot=b.qdot, brake_tau=b.tau,
                   brake_T_world_tool=b.g_st)  # fmt: skip
    return out


def _fig2a(result: PizzaResult) -> dict[str, Array]:
    """Satici Fig. 2a: the dough's vertical motion and yaw over the toss and the flight."""
    toss, flight = result.toss, result.flight
    v_world_toss = np.einsum("nij,nj->ni", toss.g_so[:, :3, :3], toss.V_so[:, :3])
    t, v_z, z, w_z = [toss.t], [v_world_toss[:, 2]], [toss.g_so[:, 2, 3]], [toss.V_so[:, 5]]
    if flight is not None and len(flight.dough_true.t) > 1:
        d = flight.dough_true
        t.append(d.t[1:])
        v_z.append(d.v[1:, 2])
        z.append(d.p[1:, 2])
        w_z.append(d.omega[1:, 2])
    yaw_t, yaw_rate = np.concatenate(t), np.concatenate(w_z)
    yaw = np.concatenate(([0.0], np.cumsum(0.5 * (yaw_rate[1:] + yaw_rate[:-1]) * np.diff(yaw_t))))
    return {
        "fig2a_t": yaw_t,
        "fig2a_v_z": np.concatenate(v_z),
        "fig2a_z": np.concatenate(z),
        "fig2a_yaw_rate": yaw_rate,
        "fig2a_yaw_angle": yaw,
        **_fig2a_usage(result),
    }


def _fig2a_usage(result: PizzaResult) -> dict[str, Array]:
    """Fig. 2a's new panels: friction use of the distributed forces (per tick, over mu) and
    the largest limit usage of each kind over the toss (and the brake) ticks."""
    from tosscatch.planning.toss import limit_usage_over_time

    toss, mu = result.toss, result.config.fingers.mu
    lam = np.asarray(toss.finger_forces, dtype=float)[:-1]  # the release row is zeros
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.hypot(lam[..., 0], lam[..., 1]) / lam[..., 2]
    friction = np.where(lam[..., 2] > 0.0, ratio, np.inf).max(axis=1) / mu
    t, q, qd, tau = [toss.t], [toss.q], [toss.qdot], [toss.tau]
    if toss.brake is not None:
        b = toss.brake
        t.append(b.t[1:] - b.t[0] + float(toss.t[-1]))
        q.append(b.q[1:])
        qd.append(b.qdot[1:])
        tau.append(b.tau[1:])
    cat = [np.concatenate(x) for x in (t, q, qd, tau)]
    usage = limit_usage_over_time(result.robot, cat[1], cat[2], cat[3])
    return {
        "fig2a_friction_t": np.asarray(toss.t[:-1], dtype=float),
        "fig2a_friction_use": friction,
        "fig2a_usage_t": cat[0],
        **{f"fig2a_usage_{k}": usage[k] for k in ("position", "velocity", "torque")},
    }


def series_of(result: PizzaResult) -> dict[str, Array]:
    """The figures' series: Fig. 2a's (``fig2a_*``) and Fig. 2b's errors, torque, manipulability
    over the toss (``phase`` 0), the catch (1, against the current plan) and the absorb (2,
    against the absorb's plan)."""
    toss, flight, robot = result.toss, result.flight, result.robot
    from tosscatch.robots.manipulability import dynamic_manipulability_along

    n = len(toss.t)
    t, rot, pos = [toss.t], [np.full(n, np.nan)], [np.full(n, np.nan)]
    torque = [np.linalg.norm(toss.tau, axis=1)]
    manip = [dynamic_manipulability_along(robot, toss.q)]
    phase = [np.zeros(n, dtype=np.int8)]
    if flight is not None and flight.arm.t.size > 0:
        a = flight.arm
        R, R_ref = a.T_tool[:, :3, :3], a.T_ref[:, :3, :3]
        z_err = np.array([0.0, 0.0, 1.0]) - np.einsum("nji,nj->ni", R_ref, R[:, :, 2])
        t.append(a.t)
        rot.append(np.linalg.norm(z_err, axis=1))  # |(I - R*^T R) e3|
        pos.append(np.linalg.norm(a.T_tool[:, :3, 3] - a.T_ref[:, :3, 3], axis=1))
        torque.append(np.linalg.norm(a.tau, axis=1))
        manip.append(a.w)
        phase.append(np.ones(a.t.size, dtype=np.int8))
    if result.absorb is not None and len(result.absorb.t) > 1:
        ab = result.absorb
        R, R_ref = ab.g_st[1:, :3, :3], ab.g_st_planned[1:, :3, :3]
        z_err = np.array([0.0, 0.0, 1.0]) - np.einsum("nji,nj->ni", R_ref, R[:, :, 2])
        t.append(ab.t[1:])  # the first tick is the contact, the catch's last sample
        rot.append(np.linalg.norm(z_err, axis=1))
        pos.append(np.linalg.norm(ab.g_st[1:, :3, 3] - ab.g_st_planned[1:, :3, 3], axis=1))
        torque.append(np.linalg.norm(ab.tau[1:], axis=1))
        manip.append(dynamic_manipulability_along(robot, ab.q[1:]))
        phase.append(np.full(len(ab.t) - 1, 2, dtype=np.int8))
    return {
        **_fig2a(result),
        "t": np.concatenate(t),
        "rotation_error": np.concatenate(rot),
        "position_error": np.concatenate(pos),
        "torque_norm": np.concatenate(torque),
        "manipulability": np.concatenate(manip),
        "phase": np.concatenate(phase),
    }


def figure_names(result: PizzaResult) -> list[str]:
    """The figures a run folder of ``result`` holds (a run without curves draws none)."""
    s = result.series
    estimates = None if result.flight is None else result.flight.estimates
    moved = len(result.trajectories["t"]) >= 2
    drawn = (
        ("figures/fig2a_toss.png", len(s["fig2a_t"]) >= 2),
        ("figures/fig2b_catch.png", len(s["t"]) >= 2),
        ("figures/positions.png", moved),
        ("figures/paths_3d.png", moved),
        ("figures/estimator_error.png", estimates is not None and len(estimates.t) >= 2),
    )
    return [name for name, ok in drawn if ok]


def _absorb_span(result: PizzaResult) -> tuple[float, float] | None:
    """The absorb's first and last tick [s] (None: no absorb)."""
    a = result.absorb
    return None if a is None or len(a.t) < 2 else (float(a.t[0]), float(a.t[-1]))


def write_figures(result: PizzaResult, folder: Path) -> None:
    """Satici Fig. 2a and 2b of ``result``, and the tool and dough positions, their 3D paths
    and the estimator's error (:mod:`tosscatch.viz.motion_figures`) into ``folder`` (the
    names of :func:`figure_names`)."""
    from tosscatch.viz.pizza_figures import commanded_targets, fig2a_toss, fig2b_catch

    s, toss = result.series, result.toss.summary()
    names = figure_names(result)
    if "figures/fig2a_toss.png" in names:
        fig2a_toss(
            folder / "fig2a_toss.png", s["fig2a_t"], s["fig2a_v_z"], s["fig2a_z"],
            s["fig2a_yaw_rate"], s["fig2a_yaw_angle"], release_time=toss.get("release_time"),
            targets=commanded_targets(toss),
            usage={k[len("fig2a_"):]: s[k] for k in s if k.startswith(("fig2a_usage",
                   "fig2a_friction"))},
            mu_ratio=(toss["mu_required"] / toss["mu"]) if toss.get("mu_required") else None,
        )  # fmt: skip
    if "figures/fig2b_catch.png" in names:
        fig2b_catch(
            folder / "fig2b_catch.png", s["t"], s["rotation_error"], s["position_error"],
            s["torque_norm"], s["manipulability"], release_time=toss.get("release_time"),
            catch_time=None if result.catch is None else result.catch.t_f,
            catch_point_error=None if result.catch is None else result.catch.position_error_m,
            absorb_span=_absorb_span(result),
        )  # fmt: skip
    from tosscatch.viz.motion_figures import write_motion_figures

    write_motion_figures(
        folder, result.trajectories, None if result.flight is None else result.flight.estimates,
        release_time=toss.get("release_time"),
        catch_time=None if result.catch is None else result.catch.t_f,
    )  # fmt: skip


def _zaxis(R: Any) -> Any:
    return None if R is None else np.asarray(R, dtype=float)[:, 2]


def _mm(x: Any) -> Any:
    return None if x is None else 1e3 * float(x)


#: Unit of the dynamic manipulability w = sqrt(det(J M^-1 (J M^-1)^T)) of the 7-joint arm:
#: the product of the singular values of J M^-1 (torques [N m] to tool accelerations): three
#: linear rows [1/(kg m)] and three angular rows [1/(kg m^2)].
W_UNIT = "kg^-6 m^-9"
#: The real-time factor is simulated time over wall time: above 1 the run is faster than real.
RTF_UNIT = "sim s / wall s"


def _holding_rows(catch: dict[str, Any]) -> list[tuple[str, Any, Any, str]]:
    """The catch-that-holds rows (issue 14): mode, impact at contact, clearance, absorb."""
    impact = catch.get("impact") or {}
    absorb = catch.get("absorb") or {}
    touch = catch.get("first_touch") or {}
    landing = catch.get("landing") or {}
    return [
        ("catch mode", catch.get("mode"), "stop", ""),
        ("landing after t_matched", landing.get("duration"), "-", "s"),
        ("first touch before matched", _mm(touch.get("before_t_f")), "-", "ms"),
        ("first touch normal/slip speed", _pair(touch), "-", "m/s"),
        ("relative velocity at contact", impact.get("relative_velocity"), "-", "m/s"),
        ("relative spin at contact", impact.get("relative_spin"), "-", "rad/s"),
        ("impact energy", impact.get("energy"), "-", "J"),
        ("clearance before contact", _mm(catch.get("min_clearance_before_contact")), "-", "mm"),
        ("absorb status", absorb.get("status"), "-", ""),
        ("absorb mu required", absorb.get("mu_required"), "-", ""),
        ("absorb spin-down", (absorb.get("plan") or {}).get("spin_time"), "-", "s"),
        ("absorb limit use pos/vel/torque", _peaks(absorb.get("limit_usage")), "-", ""),
    ]


def _pair(touch: dict[str, Any]) -> Any:
    if not touch:
        return None
    return [touch["normal_speed"], touch["slip_speed"]]


def _peaks(usage: Any) -> Any:
    if not usage:
        return None
    peak = usage["peak"]
    return [peak["position"], peak["velocity"], peak["torque"]]


def table_rows(summary: dict[str, Any]) -> list[tuple[str, Any, Any, str]]:
    """``(quantity, ours, paper's, unit)`` rows of the printed table, from a summary."""
    paper, toss, catch = summary["paper"], summary["toss"], summary["catch"]
    w = catch.get("manipulability", {})
    return [
        ("status", summary["status"], "-", ""),
        ("toss status", toss.get("status"), "-", ""),
        ("catch status", catch.get("status"), "-", ""),
        ("catch outcome", catch.get("outcome"), "-", ""),
        (
            "release twist (body)",
            toss.get("release_twist"),
            paper["release_twist_body"],
            "m/s, rad/s",
        ),
        ("release time", toss.get("release_time"), paper["toss_duration_s"], "s"),
        *_planned_rows(summary),
        ("t_f (from toss start)", catch.get("t_f"), paper["t_f_s"], "s"),
        ("dough p at t_f", catch.get("p_dough"), paper["p_dough_m"], "m"),
        ("dough z-axis at t_f", _zaxis(catch.get("R_dough")), _zaxis(paper["R_dough"]), ""),
        ("tool p at t_f", catch.get("p_tool"), paper["p_tool_m"], "m"),
        ("tool z-axis at t_f", _zaxis(catch.get("R_tool")), _zaxis(paper["R_tool"]), ""),
        ("z-axis angle at t_f", catch.get("z_axis_angle_deg"), "~0", "deg"),
        ("position error at t_f", _mm(catch.get("position_error_m")), "-", "mm"),
        ("revolutions at t_f", catch.get("revolutions"), paper["revolutions"], ""),
        ("max torque norm", catch.get("torque_norm_max"), "-", "N m"),
        ("manipulability w start", w.get("start"), "-", W_UNIT),
        ("manipulability w min", w.get("min"), "dips (toss)", W_UNIT),
        ("manipulability w end", w.get("end"), "> start", W_UNIT),
        *_holding_rows(catch),
        ("real-time factor", summary["timing"].get("real_time_factor"), "-", RTF_UNIT),
    ]


def _planned_rows(summary: dict[str, Any]) -> list[tuple[str, Any, Any, str]]:
    """The planned toss's rows: its target beside the paper's, friction, limits, release."""
    toss, params = summary["toss"], summary["params"]["toss"]
    bound = toss.get("paper_target")
    if toss.get("mode") != "planned" or bound is None:
        return []
    rel, peak = toss.get("release") or {}, toss["limit_usage"]["peak"]
    return [
        ("toss target h_d, n_d", [params["h_d"], params["n_d"]], [bound["h_d"], bound["n_d"]],
         "m, -"),
        ("paper target speed use", bound["min_velocity_usage_at_release_pose"], "-",
         "(>1: infeasible)"),
        ("mu required (exact)", toss.get("mu_required"), "-", f"(mu = {toss['mu']:g})"),
        ("limit use pos/vel/torque", [peak["position"], peak["velocity"], peak["torque"]],
         "-", ""),
        ("hand accel. along normal", rel.get("hand_normal_acceleration"), "-", "m/s^2"),
        ("clearance after release", _mm(rel.get("min_clearance_after_release")), "-", "mm"),
    ]  # fmt: skip
