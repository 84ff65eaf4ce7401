"""The documentation table of the pizza scenario's configuration: one row per key.

Every key of :class:`~tosscatch.scenarios.pizza.config.PizzaConfig` has a row here (its
meaning, unit, source, and its range when :data:`~tosscatch.scenarios.pizza.config.RANGES`
does not hold it); ``tosscatch pizza --print-config`` prints the defaults with these
comments, and a test fails when a key has no row. The reasoning behind each assumed value is
in the module docstring of :mod:`tosscatch.scenarios.pizza.config`.
"""

from __future__ import annotations

from tosscatch.config import KeyDoc

__all__ = ["PIZZA_PARAMETERS"]

_CFG = "see tosscatch.scenarios.pizza.config"

#: One row per dotted key of :class:`PizzaConfig` (and so of :class:`PizzaParams`).
PIZZA_PARAMETERS: dict[str, KeyDoc] = {
    "gravity": KeyDoc(
        "gravitational acceleration, along -z of the world", "m/s^2", "Satici eq. (7), gamma ~ 9.81"
    ),
    "l_h": KeyDoc(
        "tool origin (palm) to the dough's centre of mass along the tool z-axis; "
        "the catch point is l_h below the dough",
        "m",
        "assumed: fingertips 0.02 m above the palm plus half the dough thickness",
    ),
    "q0": KeyDoc(
        "the arm's joint angles at the start of the toss (one per joint); left out: "
        "RoDyMan's toss start, or another arm's home configuration",
        "rad",
        "assumed: palm up with the tool at [0.33, -0.25, 1.40] m, by damped least "
        "squares from the home configuration",
        "inside the arm's position limits",
    ),
    "robot.name": KeyDoc(
        "the arm: rodyman, a catalogue arm (panda, ur5, talos_left_arm) or a URDF file; "
        "`robot = NAME` is short for this key",
        "",
        "assumed: RoDyMan's geometry from the paper's screws (tosscatch.robots.rodyman); "
        "catalogue arms from example-robot-data (tosscatch.robots.catalogue)",
        "a catalogue name or an existing .urdf path",
    ),
    "robot.ee_frame": KeyDoc(
        "the URDF frame that carries the hand (left out: the catalogue entry's)",
        "",
        "the URDF",
        "a frame of the URDF; needed for a bare URDF",
    ),
    "robot.base_xyz": KeyDoc(
        "the arm's base mounting position in the world (left out: the catalogue's)",
        "m",
        "assumed: catalogue bases put the home palm where RoDyMan's toss starts",
    ),
    "robot.base_rpy": KeyDoc(
        "the base mounting orientation, URDF roll-pitch-yaw (left out: upright)", "rad", "assumed"
    ),
    "robot.tool_xyz": KeyDoc(
        "the palm's centre in ee_frame (left out: the catalogue's)",
        "m",
        "assumed: the hand's palm face (tosscatch.robots.catalogue)",
    ),
    "robot.tool_rpy": KeyDoc(
        "the tool frame's orientation in ee_frame, roll-pitch-yaw; the tool z-axis is the "
        "palm normal",
        "rad",
        "assumed (tosscatch.robots.catalogue)",
    ),
    "robot.fingertips": KeyDoc(
        "fingertip positions in the tool frame, all at one height; given, they are the "
        "grasp's contacts and set l_h (left out: the [fingers] layout and l_h)",
        "m",
        "assumed: RoDyMan's three-finger layout (tosscatch.robots.hand)",
    ),
    "robot.home": KeyDoc(
        "the arm's home configuration (left out: the catalogue's, palm up at the toss start)",
        "rad",
        "assumed: by inverse kinematics (tosscatch.robots.catalogue)",
    ),
    "robot.position_limits": KeyDoc(
        "joint position limits [lower, upper] by joint name, for what the URDF lacks or replaces",
        "rad or m",
        "the URDF, else the user",
    ),
    "robot.velocity_limits": KeyDoc(
        "joint speed limits by joint name, for what the URDF lacks or replaces",
        "rad/s or m/s",
        "the URDF, else the user",
        "> 0",
    ),
    "robot.torque_limits": KeyDoc(
        "joint torque limits by joint name, for what the URDF lacks or replaces",
        "N m or N",
        "the URDF, else the user",
        "> 0",
    ),
    "dough.mass": KeyDoc("dough mass", "kg", "assumed: a pizza dough ball (~400 g)"),
    "dough.radius": KeyDoc("dough radius at the release", "m", "assumed: a 30 cm pizza"),
    "dough.thickness": KeyDoc(
        "dough thickness at the release", "m", "assumed: a 1 cm disc", "and at most dough.radius"
    ),
    "dough.shape": KeyDoc(
        "shape law in flight: the spin-stretch law from the release on, or a constant disc",
        "",
        "assumed: tosscatch.bodies.shape",
        '"spin_stretch" or "constant"',
    ),
    "dough.stretch": KeyDoc("r_inf / r0 of the spin-stretch law", "-", "assumed"),
    "dough.stretch_time": KeyDoc("time constant of the spin-stretch law", "s", "assumed"),
    "fingers.count": KeyDoc("number of fingers under the dough", "-", "Satici Sec. VII: k = 3"),
    "fingers.radius_fraction": KeyDoc(
        "finger contacts' distance from the dough's centre, as a fraction of its radius",
        "-",
        "assumed: 0.6 r",
        "(0, 1]",
    ),
    "fingers.phase_deg": KeyDoc(
        "angle of finger 1 from the dough's x-axis",
        "deg",
        "assumed: finger 1 on the dough's +y axis",
    ),
    "fingers.mu": KeyDoc(
        "Coulomb friction coefficient, dough on a finger",
        "-",
        "assumed: floury dough on skin is 0.5-1",
    ),
    "fingers.torsional_friction": KeyDoc(
        "soft-finger torsional friction coefficient",
        "m",
        "assumed: (2/3) mu a for a contact patch a ~ 1 cm",
    ),
    "fingers.min_normal_force": KeyDoc(
        "least normal force a finger may apply (the cones' apex)", "N", "assumed: 0"
    ),
    "toss.h_d": KeyDoc("desired apex height of the toss above the release", "m", "Satici Sec. VII"),
    "toss.n_d": KeyDoc(
        "desired number of revolutions of the dough in flight", "-", "Satici Sec. VII"
    ),
    "toss.twist_perturbation": KeyDoc(
        "added to the desired release twist (body, [v; w])", "m/s, rad/s", "Satici Sec. VII"
    ),
    "toss.K_d": KeyDoc(
        "gain of the toss law on the twist error (6 x 6, symmetric positive "
        "definite; a number means that number times I6)",
        "1/s",
        "assumed: 95 I6 makes the toss last 0.080 s as in Satici Sec. VII",
        "SPD, eigenvalues <= 10000",
    ),
    "toss.mode": KeyDoc(
        "the toss phase: planned (a spin-up and launch planned under the friction cones and "
        "the joint limits, tracked with eqs. (15)-(16) and its feed-forward, then a brake) or "
        "paper (the paper's law from rest)",
        "",
        "planned: tosscatch.planning.toss; paper: Satici eqs. (15)-(16)",
        '"planned" or "paper"',
    ),
    "toss.brake_margin": KeyDoc(
        "planned mode: after the release the hand accelerates along the dough's normal at "
        "-(1 + brake_margin) g, so that the dough leaves it",
        "-",
        "assumed: 0.5 (tosscatch.planning.toss.release: the separation leaves the catch the "
        "time its landing needs)",
    ),
    "toss.finger_opening_time": KeyDoc(
        "planned mode: the fingers open over this time after the release",
        "s",
        "assumed: 0.02 s (tosscatch.planning.toss.release)",
    ),
    "toss.release_tolerance": KeyDoc(
        "release when the 2-norm of the twist error is below this",
        "m/s, rad/s",
        "assumed: 0.05 % of the largest entry, 49.2 rad/s",
    ),
    "toss.control_rate": KeyDoc(
        "rate of the toss controller", "Hz", "assumed: a typical 1 kHz torque loop"
    ),
    "toss.substeps": KeyDoc(
        "RKMK4 integration steps per control period",
        "-",
        "numerics: keeps the drift of one step below 1e-8",
    ),
    "toss.max_duration": KeyDoc(
        "give up the toss (status not_released) after this", "s", "assumed"
    ),
    "toss.hold_compensation": KeyDoc(
        "evaluate Satici eq. (16) at the state predicted half a control period ahead",
        "",
        f"numerics: {_CFG}",
        "true or false",
    ),
    "aero.enabled": KeyDoc(
        "the true flight in air (false: the paper's vacuum)",
        "",
        "assumed: air; Satici Sec. V-B flies in a vacuum",
        "true or false",
    ),
    "aero.air_density": KeyDoc("air density", "kg/m^3", "assumed: ISA sea level, 15 C"),
    "aero.c_d0": KeyDoc(
        "drag coefficient edge-on",
        "-",
        "assumed: Hummel and Hubbard (2002), Potts and Crowther (2002)",
    ),
    "aero.c_d90": KeyDoc(
        "drag coefficient face-on",
        "-",
        "assumed: Hoerner (1965), Fluid-Dynamic Drag, ch. 3",
        "[0, 5] and at least aero.c_d0",
    ),
    "aero.c_l_alpha": KeyDoc("lift slope", "1/rad", "assumed: pi AR / 2; Hummel (2003)"),
    "aero.c_m_alpha": KeyDoc(
        "pitching-moment slope about the centre",
        "1/rad",
        "assumed: quarter-chord centre of pressure; Hummel (2003)",
    ),
    "aero.c_m_q": KeyDoc(
        "transverse-rotation damping coefficient", "-", "assumed: order of Hummel (2003)"
    ),
    "aero.c_n_r": KeyDoc("spin damping coefficient", "-", "assumed: order of Hummel (2003)"),
    "aero.wind": KeyDoc("steady wind velocity, world frame", "m/s", "assumed: still air"),
    "aero.coefficient_std": KeyDoc(
        "the estimator's prior std of c_d0, c_d90 and c_l_alpha, as a fraction of their values",
        "-",
        "assumed: a floppy dough is no wind-tunnel plate",
    ),
    "release.sigma_p": KeyDoc(
        "std per axis of the dough's known release position",
        "m",
        "assumed: joint encoders and kinematics",
    ),
    "release.sigma_v": KeyDoc(
        "std per axis of the dough's known release velocity", "m/s", "assumed"
    ),
    "release.sigma_deg": KeyDoc(
        "std per axis of the dough's known release orientation", "deg", "assumed"
    ),
    "release.sigma_omega": KeyDoc(
        "std per axis of the dough's known release angular velocity", "rad/s", "assumed"
    ),
    "camera.rate": KeyDoc(
        "camera frame rate",
        "Hz",
        "assumed: a 200 Hz tracker",
        "[1, 100000] and at most catch.control_rate",
    ),
    "camera.sigma_p": KeyDoc("std per axis of a measured dough position", "m", "assumed: 2 mm"),
    "camera.sigma_deg": KeyDoc(
        "std per axis of a measured dough orientation", "deg", "assumed: 1 degree"
    ),
    "camera.sigma_radius": KeyDoc(
        "std of a measured dough radius",
        "m",
        "assumed: 2 mm",
        "[1e-06, 0.1] and at most dough.radius / 10",
    ),
    "camera.noise": KeyDoc(
        "add the noise to the measurements (false: exact measurements; the estimator still runs)",
        "",
        "assumed",
        "true or false",
    ),
    "catch.k_R": KeyDoc(
        "rotational potential gain of the SE(3) catch controller",
        "1/s",
        "assumed: the paper gives no gains",
    ),
    "catch.mode": KeyDoc(
        "catch end conditions: matched (at contact the palm moves with the dough: its "
        "velocity, acceleration and spin about the normal) or stop (Satici's: the tool at rest "
        "at the catch point)",
        "",
        "matched: issue 14 (tosscatch.planning.catch); stop: Satici Sec. V",
        '"matched" or "stop"',
    ),
    "catch.approach_margin": KeyDoc(
        "the hand (palm and fingertips) stays this far below the dough's lower face, along its "
        "normal, from the release until the contact window",
        "m",
        "assumed: 5 mm",
    ),
    "catch.approach_margin_sigma": KeyDoc(
        "replans keep the approach margin plus this many standard deviations of the estimate "
        "along the dough's normal at the catch time (the first plan keeps the margin itself)",
        "-",
        "assumed: 1, measured: the UR5 at h_d 0.1 m, n_d 0.1 (seeds 0-9) is caught on all ten "
        "(7 with 0: the executed clearance 0.02-0.14 mm short of the 5 mm on seeds 6, 8, 9); "
        "RoDyMan's seeds 0-9 and the Panda's seed 0 unchanged",
    ),
    "catch.contact_window": KeyDoc(
        "the last part of the approach, before contact, left out of the margin (the hand closes "
        "in)",
        "s",
        "assumed",
    ),
    "catch.landing": KeyDoc(
        "matched mode: on, the plan ends matched with the fingertips catch.landing_gap below "
        "the predicted lower face, then the hand follows the predicted dough closing the gap "
        "at catch.landing_speed until the first touch against the dough; off, the plan aims "
        "at the lower face itself",
        "",
        "assumed: the standard co-moving catch (issue 14's landing)",
        '"on" or "off"',
    ),
    "catch.landing_gap": KeyDoc(
        "the fingertips below the predicted lower face when the plan ends matched (t_f)",
        "m",
        "assumed: about 2 x the estimator's 0.94 mm standard deviation along the normal at "
        "the last plan of the default run (3 x does not fit the arm's catch window)",
    ),
    "catch.landing_speed": KeyDoc(
        "the speed at which the landing closes the gap (the relative normal velocity at the "
        "first touch)",
        "m/s",
        "assumed: the landing's room (its gap plus two forecast standard deviations, 76 ms at "
        "0.05 m/s) fits the default arm's catch window (its joint-velocity edge 170 ms after "
        "the release); issue 14's target at contact is 0.05. talos_left_arm: 0.1, the landing "
        "sized to its 31.4 ms between the torque and speed edges of its window (its catalogue "
        "entry's scenario defaults)",
    ),
    "catch.landing_ramp": KeyDoc(
        "the landing's closing speed rises from 0 along a quintic smooth step over this time",
        "s",
        "assumed: 0.01; talos_left_arm: 0.02, so that the ramp's peak closing acceleration "
        "(1.875 speed / ramp, 9.4 m/s^2) stays below g and the hand keeps falling (its "
        "catalogue entry)",
    ),
    "catch.landing_hold_sigma": KeyDoc(
        "the catch window admits a catch time only when the arm still reaches the matched pose "
        "after the landing has closed its gap plus this many standard deviations of the "
        "estimate along the normal (forecast at the catch time); 0 or no such time: the "
        "landing's expected duration",
        "-",
        "assumed: 2, a one-sided 97.7 % of the landings (3 leaves the default arm no catch time)",
    ),
    "catch.touch_speed_max": KeyDoc(
        "a first touch before the hand is matched is a landing (the absorb then decides) "
        "while the touching point moves at most this fast relative to the dough's material "
        "point there, normal and slip together; faster, the catch collided",
        "m/s",
        "assumed: the fastest landing touch of rodyman seeds 0-9 at default noise (0.046-0.152 "
        "m/s, seed 9: 0.097 normal, 0.117 slip), all held by the absorb and in MuJoCo, rounded "
        "down; unmatched touches without the landing slipped at 0.34-0.86 m/s and MuJoCo lost "
        "the dough",
    ),
    "catch.palm_radius": KeyDoc(
        "radius of the palm disc checked by the approach", "m", "assumed: a 6 cm palm"
    ),
    "catch.finger_close_time": KeyDoc(
        "the fingers close over this time after contact",
        "s",
        "assumed: as the toss's opening (Namiki et al., ICRA 2003)",
    ),
    "catch.absorb_duration": KeyDoc(
        "the dough's linear velocity falls to zero over this time after the fingers close; the "
        "spin's deceleration is planned (the least duration within friction and limits), at "
        "least this long",
        "s",
        "assumed",
    ),
    "catch.absorb_friction_safety": KeyDoc(
        "the absorb is planned so that its wrenches need at most mu over this factor",
        "-",
        "assumed: the planned toss at 0.99 of mu slipped in MuJoCo (issue 13)",
    ),
    "catch.hold_time": KeyDoc("held at rest after the absorb before the run ends", "s", "assumed"),
    "catch.rest_speed": KeyDoc(
        "the dough is at rest when its speed and angular speed are below this at the end",
        "m/s, rad/s",
        "assumed",
    ),
    "catch.k_p": KeyDoc(
        "translational potential gain of the catch controller",
        "1/s",
        "assumed: the paper gives no gains",
    ),
    "catch.k_d": KeyDoc(
        "rate at which the body-velocity error decays", "1/s", "assumed: the paper gives no gains"
    ),
    "catch.k_n": KeyDoc(
        "null-space gain of the ascent on grad log w (manipulability); 0 by default: on the "
        "matched catch the ascent drove the self-motion to 120 times the joint speed limits "
        "(the paper preset keeps 2 N m)",
        "N m",
        "assumed: the paper gives no gains",
    ),
    "catch.k_v": KeyDoc(
        "null-space damping of the joint velocities",
        "1/s",
        "assumed (the paper gives no gains): 30, a 33 ms convergence of the self-motion inside "
        "the approach; the paper preset: 2",
    ),
    "catch.reach": KeyDoc(
        "the catch window: from the joints (IK, limits, manipulability) or the reach ball",
        "",
        "assumed: joints (tosscatch.planning.catch.joint_window); the paper preset: ball",
        '"joints" or "ball"',
    ),
    "catch.reach_sigma_min": KeyDoc(
        "least smallest singular value of the body Jacobian at the catch pose",
        "-",
        "assumed: twice the 0.05 at which the absorb diverged on the reach ball's edge",
    ),
    "catch.reach_velocity_usage": KeyDoc(
        "most velocity-limit usage of the catch twist's joint velocity",
        "-",
        "assumed: 0.9 (10 % left for the tracking's transient)",
        "(0, 1]",
    ),
    "catch.reach_torque_usage": KeyDoc(
        "most torque-limit usage of the fixed-time plan to a catch time (resolved rates from "
        "the arm now, RNEA): the catch window's torque edge; when it leaves no catch time the "
        "flight plans in the window without it and says so (catch.reach_torque_binds)",
        "-",
        "assumed: 1, the limits themselves (the URDF's effort limits); the executed torques "
        "are judged along the run",
    ),
    "catch.self_motion": KeyDoc(
        "target of the null-space damping: rest, or the joint velocity of least squared "
        "limit usage",
        "",
        "assumed: limit_weighted (tosscatch.control.catch); the paper preset: rest",
        '"rest" or "limit_weighted"',
    ),
    "catch.alpha": KeyDoc(
        "weight of the jerk in the catch cost (the time weight is beta = 1 - alpha)",
        "-",
        "assumed: Satici eq. (27) leaves it free",
    ),
    "catch.plan_yaw_rate": KeyDoc(
        "give the planner the tool's spin about its own z-axis",
        "",
        "assumed: off (on: a spin above the wrist roll's limit is kept, e.g. the paper toss's)",
        "true or false",
    ),
    "catch.control_rate": KeyDoc(
        "rate of the catch controller", "Hz", "assumed: a typical 1 kHz torque loop"
    ),
    "catch.integrator": KeyDoc(
        "integrator of the arm's dynamics in the catch", "", "numerics", '"rk4" or "euler"'
    ),
    "catch.gradient_period": KeyDoc(
        "period of the manipulability-gradient refresh", "s", "numerics"
    ),
    "catch.replan": KeyDoc(
        "replan the catch from each new estimate", "", "assumed: on", "true or false"
    ),
    "catch.replan_from": KeyDoc(
        "state a replan starts from: the plan's state now, or the measured tool state",
        "",
        "assumed: the plan's",
        '"plan" or "tool"',
    ),
    "catch.replan_t_f": KeyDoc(
        "catch time of a replan: the first plan's kept, or optimised again",
        "",
        "assumed: fixed (planning.catch.plan.replan_committed); the paper preset: free",
        '"fixed" or "free"',
    ),
    "catch.min_frames": KeyDoc(
        "camera frames fused before the first camera-based replan", "-", "assumed"
    ),
    "catch.replan_cutoff": KeyDoc("no replanning this close to the catch time", "s", "assumed"),
    "catch.replan_tolerance": KeyDoc(
        "skip a replan while the predicted catch point at the committed catch time moved less "
        "than this from the current plan's (|dc| + fingertip radius |dn|); 0: every frame",
        "m",
        "assumed: 0 (every frame). Measured at 1 mm (half the 2 mm catch.landing_gap, about "
        "the estimate's 0.8-1.0 mm std along the normal at the catch), seeds 0-9: RoDyMan "
        "23 of 50 replans skipped, the UR5 (h_d 0.1 m, n_d 0.1) 54 of 176, every outcome "
        "unchanged, but the catch errors grow on some seeds (UR5 seed 8: +0.32 mm, seed 4: "
        "+0.12 deg); at 0.5 mm 15 of 226 skipped, +0.13 mm, +0.10 deg (UR5 seed 3)",
    ),
    "catch.max_flight_time": KeyDoc(
        "give up (timeout) this long after the release", "s", "assumed"
    ),
    "catch.reach_fraction": KeyDoc(
        "the catch point must lie within this share of the arm's reach (keeps the elbow bent)",
        "-",
        "assumed: 0.9 leaves the elbow bent by ~50 deg",
    ),
    "catch.position_tolerance": KeyDoc(
        "success: tool within this distance of the catch point", "m", "assumed: 5 mm"
    ),
    "catch.angle_tolerance_deg": KeyDoc(
        "success: tool and dough z-axes within this angle", "deg", "assumed: 1 degree"
    ),
    "seed": KeyDoc("seed of the camera noise", "-", "assumed"),
    "preset": KeyDoc(
        "the defaults this configuration starts from: default (the planned toss at the "
        "nearest feasible target) or paper (the paper's idealised toss: its law from rest, "
        "bilateral contacts, no limits, h_d 0.5 m, n_d 5)",
        "",
        "tosscatch.scenarios.pizza.config (presets)",
        '"default" or "paper"',
    ),
}
