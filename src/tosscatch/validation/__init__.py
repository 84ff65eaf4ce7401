"""An independent second opinion on a finished run: its phases replayed in MuJoCo.

The top room of the architecture (it may import ``scenarios``, never the reverse). MuJoCo
is an optional dependency (``pip install 'tosscatch[mujoco]'``), imported only when a scene
is built.

- :mod:`~tosscatch.validation.record`: a pizza run folder read back and checked;
- :mod:`~tosscatch.validation.frames`: MuJoCo's poses and velocities against ours;
- :mod:`~tosscatch.validation.motion`: the tool's recorded motion, C1-interpolated;
- :mod:`~tosscatch.validation.scene`: the MuJoCo scene (dough, fingertips, palm);
- :mod:`~tosscatch.validation.gap`: the fingertips' gap below the dough, ours and MuJoCo's;
- :mod:`~tosscatch.validation.replay`: the toss, the flight and the catch replayed;
- :mod:`~tosscatch.validation.report`: verdicts, the mu sweep, ``validation.json``.
"""

from tosscatch.validation.gap import FirstTouch, first_touch
from tosscatch.validation.motion import ToolMotion
from tosscatch.validation.record import RunRecord, load_run
from tosscatch.validation.replay import (
    CatchReplay,
    FlightReplay,
    TossReplay,
    replay_catch,
    replay_flight,
    replay_toss,
)
from tosscatch.validation.report import (
    MuSweep,
    PhaseVerdict,
    Thresholds,
    Validation,
    catch_verdict,
    flight_verdict,
    lowest_mu,
    overall,
    toss_verdict,
    validate_run,
    write_validation,
)
from tosscatch.validation.scene import MujocoParams, SceneSpec, build_scene

__all__ = [
    "CatchReplay",
    "FirstTouch",
    "FlightReplay",
    "MuSweep",
    "MujocoParams",
    "PhaseVerdict",
    "RunRecord",
    "SceneSpec",
    "Thresholds",
    "ToolMotion",
    "TossReplay",
    "Validation",
    "build_scene",
    "catch_verdict",
    "first_touch",
    "flight_verdict",
    "load_run",
    "lowest_mu",
    "overall",
    "replay_catch",
    "replay_flight",
    "replay_toss",
    "toss_verdict",
    "validate_run",
    "write_validation",
]
