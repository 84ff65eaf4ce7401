"""``tosscatch info``: version, dependencies and the built-in models."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import json
import platform

HELP = "models, dependency versions and where things are"

_DEPENDENCIES = ("numpy", "scipy", "pinocchio", "matplotlib", "meshcat")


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
            "rodyman_right_arm": {"joints": arm.n, "params": dict(arm.params)},
            "planar_2r": {"joints": paddle.n, "params": dict(paddle.params)},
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
                print(f"  {key:<14} {value}")
    else:
        print(f"models {models}")
    return 0
