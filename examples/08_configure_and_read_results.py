"""08 — Change parameters from Python and read the typed results.

The clean way to override some parameters is :func:`tosscatch.config.apply_overrides` with
the nested dict a TOML file would give: it checks every key and type, and a number where a
gain matrix is expected means that number times the identity. (``dataclasses.replace`` with
a dict in place of a section is refused with a message that says so.) Every scenario result
has ``.status`` and ``.ok``, typed phase results (``result.catch.t_f``) with their units in
the names or docstrings, and ``.write(folder)`` for a run folder.

    python examples/08_configure_and_read_results.py
"""

import dataclasses
import tempfile
from pathlib import Path

from tosscatch.config import apply_overrides
from tosscatch.errors import ConfigError
from tosscatch.scenarios import PizzaConfig, run_pizza

config = apply_overrides(
    PizzaConfig(),
    {
        "dough": {"mass": 0.35},  # [kg]
        "toss": {"K_d": 95},  # [1/s], 95 I6 (the default, as a scalar)
        "catch": {"k_p": 30.0},  # [1/s]
        "seed": 3,
    },
)
print(f"dough.mass = {config.dough.mass} kg, catch.k_p = {config.catch.k_p} 1/s")

try:  # a dict where a section belongs: a clear error, not an AttributeError
    run_pizza(dataclasses.replace(config, catch={"k_p": 30.0}))  # type: ignore[arg-type]
except ConfigError as err:
    print("refused:", err)

result = run_pizza(config)
print(f"status: {result.status} (ok: {result.ok})")
catch = result.catch
if catch is not None:
    print(f"catch.status = {catch.status}, catch.t_f = {catch.t_f:.4f} s")
    print(f"catch.position_error_m = {1e3 * catch.position_error_m:.2f} mm")
    w = catch.manipulability
    print(f"manipulability end / start = {w.end / w.start:.3f} (w in kg^-6 m^-9)")
if result.flight is not None and result.flight.estimates is not None:
    e = result.flight.estimates
    print(f"{e.t.size} camera frames; estimator error at the last one "
          f"{1e3 * abs(e.p_error_world[-1]).max():.2f} mm (3 sigma: "
          f"{3e3 * e.sigma_p_world[-1].max():.2f} mm)")  # fmt: skip

with tempfile.TemporaryDirectory() as tmp:
    folder = result.write(Path(tmp) / "run", animation=False)
    print("wrote", sorted(p.name for p in (folder / "figures").iterdir()))
