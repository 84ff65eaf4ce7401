"""06 — The whole pizza scenario from Python: toss, estimated flight, replanning, catch.

The same run as ``tosscatch pizza``, without writing a run folder: change parameters with
``dataclasses.replace`` (here a slower camera), run, and read the numbers.

    python examples/06_pizza_scenario.py
"""

import dataclasses

from tosscatch.scenarios import PizzaConfig, run_pizza

config = PizzaConfig()
config = dataclasses.replace(config, camera=dataclasses.replace(config.camera, rate=100.0))
result = run_pizza(config)
print("status:", result.status, "-", result.reason)
# each phase's result is a frozen dataclass: toss, flight, catch
toss = result.toss.report
print(f"toss status: {toss.status}, release after {toss.release_time:.3f} s")
catch = result.catch
if catch is not None:
    print(f"catch status: {catch.status}")
    print(f"catch at t_f = {catch.t_f:.4f} s (paper 0.729 s), {catch.replans} replans")
    print(
        f"z-axis angle {catch.z_axis_angle_deg:.3f} deg, position error "
        f"{1e3 * catch.position_error_m:.2f} mm"
    )
print(f"real-time factor {result.timing.real_time_factor:.2f}")
for note in result.differences:
    print("-", note)
