"""``tosscatch info``: version, dependencies and the built-in models."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import json
import platform

HELP = "models, dependency versions and where things are"

_DEPENDENCIES = ("numpy", "scipy", "pinocchio", "matplotlib", "meshcat")

#: Units of the built-in models' parameters by name (``robots.rodyman``, ``robots.planar``).
_UNITS = {
    "gravity": "m/s^2",
    "g": "m/s^2",
    "wrist_roll_speed_limit": "rad/s",
    "q3_max": "m (virtual joint range)",
    "virtual_joint": "(true: the paddle has the virtual prismatic joint)",
    "plane": "(the motion's plane in world axes)",
}
#: Otherwise by prefix: lengths and radii, masses, fractions of a link length, inertias.
_PREFIX_UNITS = (
    ("com_", "- (fraction of the link length)"),
    ("rho_", "- (radius of gyration / link length)"),
    ("r_", "m"),
    ("m", "kg"),
    ("l", "m"),
    ("a", "m"),
    ("I", "kg m^2"),
)


def parameter_unit(name: str) -> str:
    """The unit of a built-in model parameter (``"?"`` for a name no rule covers)."""
    if name in _UNITS:
        return _UNITS[name]
    return next((unit for prefix, unit in _PREFIX_UNITS if name.startswith(prefix)), "?")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print machine-readable JSON")


def _version(module: str) -> str:
    try:
        mod = importlib.import_module(module)
    except ImportError:
        return "not installed"
    version = getattr(mod, "__version__", None)
    if version is None:
        try:
            version = importlib.metadata.version(module)
        except importlib.metadata.PackageNotFoundError:
            version = "unknown"
    return str(version)


def run(args: argparse.Namespace) -> int:
    import tosscatch

    info: dict[str, object] = {
        "tosscatch": tosscatch.__version__,
        "python": platform.python_version(),
        "dependencies": {name: _version(name) for name in _DEPENDENCIES},
    }
    try:
        from tosscatch.robots import planar_2r, rodyman_right_arm

        arm = rodyman_right_arm()
        paddle = planar_2r()
        info["models"] = {
            name: {
                "joints": robot.n,
                "params": dict(robot.params),
                "units": {key: parameter_unit(key) for key in robot.params},
            }
            for name, robot in (("rodyman_right_arm", arm), ("planar_2r", paddle))
        }
    except ImportError as err:
        info["models"] = f"unavailable: {err}"
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    print(f"tosscatch {info['tosscatch']} (Python {info['python']})")
    for name, version in info["dependencies"].items():  # type: ignore[attr-defined]
        print(f"  {name:<11} {version}")
    models = info["models"]
    if isinstance(models, dict):
        for name, model in models.items():
            print(f"model {name}: {model['joints']} joints")
            for key, value in model["params"].items():
                print(f"  {key:<24} {value!s:<10} {model['units'][key]}")
    else:
        print(f"models {models}")
    print("scenario parameters, each with meaning, unit, range and source:")
    print("  tosscatch pizza --print-config (likewise toss, paddle)")
    return 0
