"""The planned toss: from rest in the grasp to the release twist within friction and limits.

- :mod:`.profile`: the dough's twist (yaw spin-up, launch) with free durations;
- :mod:`.joint_motion`: weighted resolved rates and RNEA with the dough's load (each RK4
  stage's algebra compiled in :mod:`._kernels`, with the launch's Magnus rotation);
- :mod:`.release`: the brake after the release, the fingers opening, the clearance;
- :mod:`.plan`: the duration search and the :class:`TossPlan`;
- :mod:`.tracking`: the plan tracked on the arm + grasp DAE at 1 kHz;
- :mod:`.feasibility_map`: what an arm can toss over height and revolutions;
- :mod:`.series`: limit and friction use per sample (Fig. 2a's new panels).
"""

from tosscatch.planning.toss.feasibility_map import MapRow as MapRow
from tosscatch.planning.toss.feasibility_map import toss_feasibility_map as toss_feasibility_map
from tosscatch.planning.toss.joint_motion import JointMotion as JointMotion
from tosscatch.planning.toss.joint_motion import resolve_motion as resolve_motion
from tosscatch.planning.toss.plan import CONSTRAINTS as CONSTRAINTS
from tosscatch.planning.toss.plan import STATUSES as STATUSES
from tosscatch.planning.toss.plan import TossPlan as TossPlan
from tosscatch.planning.toss.plan import plan_toss as plan_toss
from tosscatch.planning.toss.problem import TossProblem as TossProblem
from tosscatch.planning.toss.profile import TwistProfile as TwistProfile
from tosscatch.planning.toss.release import BRAKE_MARGIN as BRAKE_MARGIN
from tosscatch.planning.toss.release import FINGER_OPENING_TIME as FINGER_OPENING_TIME
from tosscatch.planning.toss.release import Release as Release
from tosscatch.planning.toss.series import friction_use_over_time as friction_use_over_time
from tosscatch.planning.toss.series import limit_usage_over_time as limit_usage_over_time
from tosscatch.planning.toss.tracking import ExecutedToss as ExecutedToss
from tosscatch.planning.toss.tracking import track_motion as track_motion
from tosscatch.planning.toss.tracking import track_plan as track_plan

__all__ = [
    "BRAKE_MARGIN",
    "CONSTRAINTS",
    "FINGER_OPENING_TIME",
    "STATUSES",
    "ExecutedToss",
    "JointMotion",
    "MapRow",
    "Release",
    "TossPlan",
    "TossProblem",
    "TwistProfile",
    "friction_use_over_time",
    "limit_usage_over_time",
    "plan_toss",
    "resolve_motion",
    "toss_feasibility_map",
    "track_motion",
    "track_plan",
]
