"""The tossing hand on the flange: its fingertips in the tool frame.

The tool frame ``t`` sits at the palm's centre with its z-axis along the palm's normal (out of
the flange). The dough rests on the fingertips, so a grasp of a dough of thickness ``h`` puts
the dough frame at ``g_to = Trans(0, 0, z_tip + h / 2)`` and finger ``i``'s contact at
``(x_i, y_i, -h / 2)`` in the dough frame, with ``(x_i, y_i, z_tip)`` the fingertip in ``t``.

:data:`TOSSING_HAND_FINGERTIPS_TOOL` is today's RoDyMan layout in metres, read off the pizza
scenario's defaults: three fingers at 0.6 of the 0.15 m dough radius (0.09 m from the palm
centre), finger 1 on the tool's +y axis (``fingers.phase_deg = 90``), 120 degrees apart, their
tips 0.02 m above the palm (``l_h = 0.025`` m minus half the 0.01 m dough thickness).
"""

from __future__ import annotations

import math

import numpy as np

from tosscatch import _validate as v
from tosscatch._validate import Array
from tosscatch.errors import RobotError

__all__ = ["TOSSING_HAND_FINGERTIPS_TOOL", "fingertips_on_circle"]


def fingertips_on_circle(
    radius_m: float, height_m: float, *, count: int = 3, phase_rad: float = math.pi / 2.0
) -> Array:
    """Fingertips evenly spaced on a circle about the palm's normal, shape (count, 3) [m].

    Finger ``i`` is at ``(r cos a_i, r sin a_i, height)`` in the tool frame with
    ``a_i = phase + 2 pi i / count``.

    Raises:
        RobotError: a non-positive radius, a negative height or a count below 1.
    """
    r = v.positive(radius_m, "radius_m", RobotError)
    z = v.nonnegative(height_m, "height_m", RobotError)
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise RobotError("count", f"must be an integer >= 1, got {count!r}")
    phase = v.scalar(phase_rad, "phase_rad", RobotError)
    a = phase + 2.0 * math.pi * np.arange(count) / count
    return np.column_stack((r * np.cos(a), r * np.sin(a), np.full(count, z)))


#: Today's RoDyMan fingertips in the tool frame, shape (3, 3) [m] (module docstring).
TOSSING_HAND_FINGERTIPS_TOOL: Array = fingertips_on_circle(0.6 * 0.15, 0.025 - 0.5 * 0.01)
TOSSING_HAND_FINGERTIPS_TOOL.setflags(write=False)
