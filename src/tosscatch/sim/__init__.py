"""Simulation parts: arm integration, the simulated camera, wall-clock accounting."""

from tosscatch.sim.arm import step_euler as step_euler
from tosscatch.sim.arm import step_rk4 as step_rk4
from tosscatch.sim.camera import Camera as Camera
from tosscatch.sim.camera import CameraMeasurement as CameraMeasurement
from tosscatch.sim.profiling import SectionClock as SectionClock
