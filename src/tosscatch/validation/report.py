"""Verdicts of a MuJoCo replay against the run, the ``--sweep-mu`` search, ``validation.json``.

A phase's status says whether MuJoCo agrees with what our model claims for that phase:

- **toss** -- ours claims success when its friction check passed at the replay's mu
  (every finger pushes, ``max |f_t| / f_n <= mu``, ``max |m_z| / f_n <= gamma``, from the
  run's own numbers); MuJoCo's toss succeeds when its release twist is within
  ``twist_relative`` of ours and no finger lost contact before the release. ``agrees`` when
  both say the same or mu is within ``mu_band`` of what ours needs, ``disagrees``
  otherwise, ``unreliable`` when MuJoCo's state went
  non-finite, it raised warnings, or a contact sank deeper than ``penetration``.
- **flight** -- from our release state: ``agrees`` when the centres at the contact are within
  ``flight_position`` and the normals within ``flight_normal_deg`` plus twice the angle of
  the angular momentum from the normal at the release (MuJoCo's constant inertia changes the
  normal's precession rate, so within that cone the phase of the precession is not
  comparable); ``unreliable`` on non-finite states or warnings.
- **catch** -- ours claims the dough is caught when the run's status is ``"caught"``; MuJoCo's
  dough stays when, at the end of the hold, it touched the hand for at least
  ``contact_share`` of the last 20 ms, its centre is over the hull of the fingertips and
  palm, its normal is within ``catch_tilt_deg`` of the tool's z-axis and its centre within
  ``catch_height`` of its resting height. ``unreliable`` when the slip speed at the first
  contact exceeds ``catch_slip_speed``: a disc sliding fast on still contacts lifts off and
  hovers in MuJoCo (its convex, complementarity-free contact model lets a sliding contact
  separate at a normal speed that grows with mu times the slip speed). Measured on the
  constructed flat drop of the tests (0.94 m/s onto the still hand, mu = 2): with a slip
  of 0.45 m/s (spin) or 1 m/s (slide) it settles at once; at 1.8 m/s it rises 2 mm; at
  4 m/s it rises 88 mm spinning, 34 mm sliding (and slides off); with mu = 0.01 the 4 m/s
  spinning drop still hovers 2.5 mm above the fingertips. Also unreliable on non-finite
  states, warnings or deep penetration.

The verdict: ``agrees`` when every replayed phase agrees, ``disagrees`` when any disagrees,
otherwise ``unreliable``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from tosscatch._validate import Array
from tosscatch.validation.record import RunRecord, load_run
from tosscatch.validation.replay import (
    CatchReplay,
    FlightReplay,
    TossReplay,
    replay_catch,
    replay_flight,
    replay_toss,
)
from tosscatch.validation.scene import MujocoParams, import_mujoco

logger = logging.getLogger(__name__)

__all__ = [
    "MuSweep",
    "PhaseVerdict",
    "Status",
    "Thresholds",
    "Validation",
    "catch_verdict",
    "flight_verdict",
    "lowest_mu",
    "overall",
    "toss_verdict",
    "validate_run",
    "write_validation",
]

Status = Literal["agrees", "disagrees", "unreliable"]


@dataclass(frozen=True)
class Thresholds:
    """The limits of the verdicts (module docstring); SI units.

    Attributes:
        twist_relative: MuJoCo's release twist within this relative error of ours [-]
            (issue 15's target, 1 %).
        mu_band: within this share of the mu our toss needs, either outcome agrees [-]
            (the two wrenches and force shares differ slightly: at the default toss's peak,
            t = 0.767 s at mu = 2, MuJoCo's fingers need 0.8445 for its wrench, our
            distribution 0.8445 for the same wrench and 0.8411 for ours; both are above
            the exact 0.790 of ``mu_required``, which adds each finger's full torsional
            friction ``gamma f_n`` to its full tangential friction: our soft-finger cones
            are separate, MuJoCo's elliptic cone ``(f_t / mu)^2 + (m_z / gamma)^2 <=
            f_n^2`` couples them, and its least mu for that wrench is 0.843).
        penetration: deeper contacts make a replay unreliable [m] (a tenth of a 1 cm dough).
        flight_position: centres at the contact within this [m].
        flight_normal_deg: normals within this beyond the precession cone [deg].
        catch_slip_speed: a faster slip at the first contact makes the catch unreliable
            [m/s] (at 0.4 m/s the default dough settles, at 4 m/s it hovers; module
            docstring).
        catch_tilt_deg: a dough that stays lies within this of the hand's plane [deg].
        catch_height: ... with its centre within this of its resting height [m].
        contact_share: ... touching the hand for this share of the last 20 ms [-].
    """

    twist_relative: float = 0.01
    mu_band: float = 0.05
    penetration: float = 0.001
    flight_position: float = 0.002
    flight_normal_deg: float = 0.5
    catch_slip_speed: float = 0.5
    catch_tilt_deg: float = 20.0
    catch_height: float = 0.005
    contact_share: float = 0.5


@dataclass(frozen=True)
class PhaseVerdict:
    """One phase's status and the sentence that explains it.

    Attributes:
        status: ``agrees | disagrees | unreliable``.
        reason: why, with the numbers.
        ours: what our model claims (``"succeeds"``, ``"fails"``, ...).
        mujoco: what MuJoCo says.
    """

    status: Status
    reason: str
    ours: str
    mujoco: str


def toss_succeeds(toss: TossReplay, thresholds: Thresholds) -> bool:
    """MuJoCo's toss reaches our release twist without losing a finger's contact."""
    return toss.relative_error <= thresholds.twist_relative and not toss.contact_lost


def toss_verdict(toss: TossReplay, record: RunRecord, thresholds: Thresholds) -> PhaseVerdict:
    """The toss's status (module docstring)."""
    s = record.summary.get("toss", {})
    ratio = float(s.get("max_tangential_to_normal_ratio", math.nan))
    torsion = float(s.get("max_torsion_to_normal_ratio", math.nan))
    min_normal = float(s.get("min_normal_force", math.nan))
    ours_ok = min_normal > 0.0 and ratio <= toss.mu and torsion <= record.torsional_friction
    mj_ok = toss_succeeds(toss, thresholds)
    ours = "succeeds" if ours_ok else "fails"
    mj = "succeeds" if mj_ok else "fails"
    if not toss.finite or toss.warnings or toss.max_penetration > thresholds.penetration:
        return PhaseVerdict(
            "unreliable",
            f"MuJoCo's toss is not trustworthy: finite {toss.finite}, {toss.warnings} "
            f"warnings, deepest contact {1e3 * toss.max_penetration:.3f} mm (limit "
            f"{1e3 * thresholds.penetration:g} mm)",
            ours,
            mj,
        )
    lost = "kept" if toss.contact_lost_at is None else f"lost at t = {toss.contact_lost_at:.4f} s"
    facts = (
        f"at mu = {toss.mu:g} ours needs mu >= {ratio:.3f}; MuJoCo's release twist is "
        f"{100 * toss.relative_error:.3g} % from ours (limit {100 * thresholds.twist_relative:g}"
        f" %), contact {lost}"
    )
    if ours_ok != mj_ok and abs(toss.mu - ratio) <= thresholds.mu_band * ratio:
        return PhaseVerdict(
            "agrees",
            f"ours {ours}, MuJoCo's {mj}, with mu within {100 * thresholds.mu_band:g} % of what "
            f"ours needs, where the two friction distributions decide: {facts}",
            ours,
            mj,
        )
    if toss.max_slip_speed > thresholds.catch_slip_speed:
        facts += (
            f"; the fingers slip at up to {toss.max_slip_speed:.2f} m/s, where MuJoCo's sliding "
            "contacts lift off, so its numbers after the slip are not physical"
        )
    status: Status = "agrees" if ours_ok == mj_ok else "disagrees"
    return PhaseVerdict(status, f"ours {ours}, MuJoCo's {mj}: {facts}", ours, mj)


def precession_cone_deg(V_body: Array, inertia: tuple[float, float, float]) -> float:
    """Angle between the angular momentum and the disc's normal [deg] (body axes)."""
    L = np.asarray(inertia) * np.asarray(V_body[3:])
    n = float(np.linalg.norm(L))
    return 0.0 if n == 0.0 else math.degrees(math.acos(min(1.0, abs(L[2]) / n)))


def flight_verdict(flight: FlightReplay, cone_deg: float, thresholds: Thresholds) -> PhaseVerdict:
    """The flight's status (module docstring)."""
    if not flight.finite or flight.warnings:
        return PhaseVerdict(
            "unreliable",
            f"MuJoCo's flight: finite {flight.finite}, {flight.warnings} warnings",
            "flies",
            "-",
        )
    limit = thresholds.flight_normal_deg + 2.0 * cone_deg
    ok = (
        flight.position_deviation <= thresholds.flight_position and flight.normal_angle_deg <= limit
    )
    reason = (
        f"at the contact the centres are {1e3 * flight.position_deviation:.3f} mm apart "
        f"(limit {1e3 * thresholds.flight_position:g} mm), the normals "
        f"{flight.normal_angle_deg:.3f} deg (limit {limit:.3f} deg: "
        f"{thresholds.flight_normal_deg:g} + twice the {cone_deg:.3f} deg precession cone); "
        f"spin ours {flight.spin_ours:.3f} rad/s, MuJoCo's {flight.spin_mujoco:.3f} rad/s with "
        f"its constant inertia, {flight.spin_mujoco_stretched:.3f} rad/s scaled by our inertia "
        f"ratio {flight.inertia_ratio:.4f}"
    )
    return PhaseVerdict("agrees" if ok else "disagrees", reason, "flies", "flies")


def catch_stays(catch: CatchReplay, thresholds: Thresholds) -> bool:
    """MuJoCo's dough is still on the hand at the end of the hold."""
    return (
        catch.finite
        and catch.first_contact_time is not None
        and catch.contact_share_end >= thresholds.contact_share
        and catch.inside_support
        and catch.tilt_deg <= thresholds.catch_tilt_deg
        and abs(catch.height_at_end) <= thresholds.catch_height
    )


def _early_touch(catch: CatchReplay) -> str:
    """The record's own touch before its contact sample, beside MuJoCo's first contact."""
    touch = catch.touch_ours
    if touch.time is None:
        return ""
    first = catch.first_contact_time
    mj = (
        "MuJoCo never touches"
        if first is None
        else f"MuJoCo's first contact is {1e3 * (catch.contact_time - first):.1f} ms before it"
    )
    return (
        f"; the run's fingertips reach the dough {1e3 * touch.lead:.1f} ms before its contact "
        f"sample (its flight has no contact there; up to {1e3 * touch.overlap:.2f} mm inside "
        f"the dough), approaching at {touch.normal_speed:.3f} m/s and slipping at "
        f"{touch.slip_speed:.2f} m/s; {mj}"
    )


def catch_verdict(catch: CatchReplay, run_status: str, thresholds: Thresholds) -> PhaseVerdict:
    """The catch's status (module docstring)."""
    ours_ok = run_status == "caught"
    stays = catch_stays(catch, thresholds)
    ours = "caught" if ours_ok else f"not caught ({run_status})"
    mj = "stays" if stays else "does not stay"
    facts = (
        f"after {catch.hold_time:g} s: bounce {1e3 * catch.bounce_height:.1f} mm, airborne "
        f"{catch.time_airborne:.3f} s, drift {1e3 * catch.drift:.1f} mm, tilt "
        f"{catch.tilt_deg:.1f} deg, spin left {catch.spin_left:.2f} rad/s; slip speed at the "
        f"first contact {catch.slip_speed_at_contact:.2f} m/s"
    ) + _early_touch(catch)
    if not catch.finite or catch.warnings or catch.max_penetration > thresholds.penetration:
        return PhaseVerdict(
            "unreliable",
            f"MuJoCo's catch is not trustworthy (finite {catch.finite}, {catch.warnings} "
            f"warnings, deepest contact {1e3 * catch.max_penetration:.3f} mm); {facts}",
            ours,
            mj,
        )
    if catch.slip_speed_at_contact > thresholds.catch_slip_speed:
        return PhaseVerdict(
            "unreliable",
            f"the dough lands sliding at {catch.slip_speed_at_contact:.2f} m/s (limit "
            f"{thresholds.catch_slip_speed:g} m/s), where MuJoCo's sliding contacts lift off; "
            f"MuJoCo's dough {mj}: {facts}",
            ours,
            mj,
        )
    status: Status = "agrees" if ours_ok == stays else "disagrees"
    return PhaseVerdict(status, f"ours {ours}, MuJoCo's dough {mj}: {facts}", ours, mj)


def overall(statuses: list[Status]) -> Status:
    """``agrees`` if all agree, ``disagrees`` if any disagrees, else ``unreliable``."""
    if statuses and all(s == "agrees" for s in statuses):
        return "agrees"
    if any(s == "disagrees" for s in statuses):
        return "disagrees"
    return "unreliable"


@dataclass(frozen=True)
class MuSweep:
    """The lowest mu at which a phase succeeds in MuJoCo.

    Attributes:
        lowest: the lowest mu found [-] (``None``: no success on the grid); it is the grid's
            first value when that already succeeds (a bound, ``at_grid_floor``).
        grid: the scanned values; outcomes: success at each.
        tolerance: the bisection's final bracket width [-].
        at_grid_floor: ``lowest`` is the grid's first value.
    """

    lowest: float | None
    grid: list[float]
    outcomes: list[bool]
    tolerance: float
    at_grid_floor: bool


def lowest_mu(
    succeeds: Callable[[float], bool],
    grid: list[float],
    tolerance: float = 0.01,
) -> MuSweep:
    """Scan ``grid`` (ascending) and bisect the last failure below the first value from which
    every grid value succeeds, to ``tolerance``."""
    outcomes = [bool(succeeds(mu)) for mu in grid]
    idx = len(grid)
    while idx > 0 and outcomes[idx - 1]:
        idx -= 1
    if idx == len(grid):
        return MuSweep(None, grid, outcomes, tolerance, False)
    if idx == 0:
        return MuSweep(grid[0], grid, outcomes, tolerance, True)
    lo, hi = grid[idx - 1], grid[idx]
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if succeeds(mid):
            hi = mid
        else:
            lo = mid
    return MuSweep(hi, grid, outcomes, hi - lo, False)


#: The sweep's grid [-]: 0.25 to 4 in steps of 0.25.
SWEEP_GRID: tuple[float, ...] = tuple(0.25 * i for i in range(1, 17))


@dataclass(frozen=True)
class Validation:
    """Everything ``validation.json`` holds (SI units).

    Attributes:
        verdict: the overall status; phases: each replayed phase's verdict.
        mu: the Coulomb coefficient of the replay [-]; mu_run: the run's.
        toss, flight, flight_from_mujoco_release, catch: the replays (``None``: not
            replayed, e.g. a run without a catch).
        sweep_toss, sweep_catch: with ``sweep_mu``.
        ours_toss: our toss's friction numbers from ``summary.json``
            (``friction_mu_lower_bound``, a controller-independent bound;
            ``mu_required``, the least mu of any finger forces (exact, fingers that choose
            their forces, each with separate tangential and torsional cones);
            ``max_tangential_to_normal_ratio``, what our distribution of the forces uses,
            the comparison for MuJoCo's passive contacts;
            ``max_torsion_to_normal_ratio`` [m]; ``min_normal_force`` [N]).
        run: which run was validated (its ``status``, ``seed``, ``created_utc``,
            ``package_version``).
        params, thresholds: the settings; mujoco_version.
    """

    verdict: Status
    phases: dict[str, PhaseVerdict]
    mu: float
    mu_run: float
    toss: TossReplay
    flight: FlightReplay | None
    flight_from_mujoco_release: FlightReplay | None
    catch: CatchReplay | None
    params: MujocoParams
    thresholds: Thresholds
    mujoco_version: str
    sweep_toss: MuSweep | None = None
    sweep_catch: MuSweep | None = None
    ours_toss: dict[str, float] = field(default_factory=dict)
    run: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Plain data for ``validation.json``."""
        out = dataclasses.asdict(self)
        if self.toss is not None:
            out["toss"].pop("release_pose_mujoco", None)
        return out

    def summary_line(self) -> str:
        """One line for the printed table."""
        parts = ", ".join(f"{k} {v.status}" for k, v in self.phases.items())
        return f"{self.verdict} ({parts}; mu = {self.mu:g})"


def validate_run(
    run_dir: str | Path,
    *,
    mu: float | None = None,
    sweep_mu: bool = False,
    params: MujocoParams | None = None,
    thresholds: Thresholds | None = None,
    progress: Callable[[str], None] | None = None,
) -> Validation:
    """Replay a pizza run folder in MuJoCo phase by phase and judge each phase.

    Args:
        run_dir: a finished pizza run folder.
        mu: Coulomb coefficient of the replay (default: the run's ``fingers.mu``).
        sweep_mu: also search the lowest mu at which the toss and the catch succeed.
        params: MuJoCo settings; thresholds: the verdicts' limits.
        progress: called with the name of each replay as it starts.

    Raises:
        ValidationError: not a pizza run folder, data missing, mu out of range, or MuJoCo
            not installed.
    """
    from tosscatch.errors import ValidationError

    mujoco = import_mujoco()
    params = params if params is not None else MujocoParams()
    thresholds = thresholds if thresholds is not None else Thresholds()
    record = load_run(run_dir)
    if mu is not None and not (math.isfinite(mu) and 0.0 < mu <= 10.0):
        raise ValidationError("--mu", f"must be in (0, 10], got {mu}")
    mu_used = record.mu if mu is None else float(mu)
    note = progress if progress is not None else (lambda name: None)
    note("toss")
    toss = replay_toss(record, params, mu_used)
    phases = {"toss": toss_verdict(toss, record, thresholds)}
    flight = chained = catch = None
    if record.contact_index >= 0:
        note("flight")
        flight = replay_flight(record, params)
        chained = replay_flight(
            record, params, start=(toss.release_pose_mujoco, toss.release_twist_mujoco)
        )
        ri = record.release_index
        from tosscatch.bodies import Dough

        a, c = Dough(
            mass=record.mass,
            radius=float(record.dough_radius[ri]),
            thickness=float(record.dough_thickness[ri]),
        ).principal_inertia()
        cone = precession_cone_deg(record.V_dough_body[ri], (a, a, c))
        phases["flight"] = flight_verdict(flight, cone, thresholds)
        note("catch")
        catch = replay_catch(record, params, mu_used)
        # the geometric catch of ours (catch.status); the headline may name a failed toss
        catch_status = (record.summary.get("catch") or {}).get(
            "status", record.summary.get("status")
        )
        phases["catch"] = catch_verdict(catch, str(catch_status), thresholds)
    sweep_toss = sweep_catch = None
    if sweep_mu:
        note("sweep (toss)")
        sweep_toss = lowest_mu(
            lambda m: toss_succeeds(replay_toss(record, params, m), thresholds), list(SWEEP_GRID)
        )
        if record.contact_index >= 0:
            note("sweep (catch)")
            sweep_catch = lowest_mu(
                lambda m: catch_stays(replay_catch(record, params, m), thresholds),
                list(SWEEP_GRID),
            )
    s = record.summary.get("toss", {})
    ours_toss = {
        k: float(s[k])
        for k in (
            "friction_mu_lower_bound",
            "mu_required",
            "max_tangential_to_normal_ratio",
            "max_torsion_to_normal_ratio",
            "min_normal_force",
        )
        if isinstance(s.get(k), (int, float))
    }
    return Validation(
        verdict=overall([v.status for v in phases.values()]),
        phases=phases,
        mu=mu_used,
        mu_run=record.mu,
        toss=toss,
        flight=flight,
        flight_from_mujoco_release=chained,
        catch=catch,
        params=params,
        thresholds=thresholds,
        mujoco_version=str(mujoco.__version__),
        sweep_toss=sweep_toss,
        sweep_catch=sweep_catch,
        ours_toss=ours_toss,
        run={
            k: record.summary.get(k) for k in ("status", "seed", "created_utc", "package_version")
        },
    )


def write_validation(run_dir: str | Path, validation: Validation) -> Path:
    """Write ``validation.json`` beside ``summary.json`` atomically; returns its path.

    Raises:
        OutputError: the folder cannot be written.
    """
    from tosscatch.errors import OutputError
    from tosscatch.io.run_folder import to_jsonable

    folder = Path(run_dir).expanduser()
    target = folder / "validation.json"
    text = json.dumps(to_jsonable(validation.as_dict()), indent=2) + "\n"
    try:
        fd, tmp = tempfile.mkstemp(prefix=".validation.", suffix=".part", dir=folder)
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError as err:
        raise OutputError("RUN_DIR", f"cannot write {target}: {err}") from err
    logger.info("wrote %s (verdict %s)", target, validation.verdict)
    return target
