"""A campaign specification: the scenario, the number of runs, a seed and the distributions.

A spec is a TOML file::

    scenario = "pizza"          # the only scenario so far
    runs = 200                  # 1 .. 1,000,000
    seed = 2026                 # campaign seed, integer >= 0
    retries = 2                 # re-runs of a run whose worker died (0 .. 10)
    description = "..."         # optional

    [config]                    # fixed overrides of the scenario's defaults, as in a
    catch.max_flight_time = 1.0 # ``tosscatch pizza --config`` file

    [parameters."dough.mass"]   # keys are the scenario's parameter keys
    distribution = "normal"     # normal | uniform | choice | fixed
    mean = 0.4                  # optional for normal: the base configuration's value
    sigma = 0.04                # > 0
    low = 0.2                   # optional truncation of the normal
    [parameters."toss.twist_perturbation[3]"]  # one entry of a list parameter
    distribution = "uniform"
    low = 0.5
    high = 1.0
    [parameters."camera.rate"]
    distribution = "choice"
    values = [100.0, 200.0]     # optional: weights = [1, 3]

Parameter keys are those of the scenario's configuration as printed under ``"params"`` in
``summary.json`` (dotted, ``[i]`` for an entry of a list). Every field is checked when the
spec is loaded, and every run's sampled configuration is checked by the scenario's own
validation (the one ``tosscatch pizza --config`` applies) before any run starts, so an
invalid draw is a spec error naming the parameter, never a crashed run.

Seeds: run ``i`` owns the ``i``-th child of ``numpy.random.SeedSequence(seed)``
(``.spawn(runs)``); that child spawns two: the first draws the run's parameters (in the
order the spec lists them), the second gives the run's scenario seed (a 32-bit integer, the
pizza's ``seed``). Run ``i`` therefore depends only on the campaign seed, ``i`` and the
spec's distributions, not on ``runs``, the worker count or the order runs finish in.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
import tomllib
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy.special import ndtr, ndtri

from tosscatch.config import apply_overrides
from tosscatch.errors import CampaignError, InputError

__all__ = [
    "MAX_RETRIES",
    "MAX_RUNS",
    "CampaignSpec",
    "Choice",
    "Fixed",
    "Normal",
    "Parameter",
    "RunTask",
    "Uniform",
    "load_spec",
    "parse_spec",
    "run_tasks",
    "to_toml",
]

#: Upper bound on ``runs`` (bounds the table and the campaign's time before it starts).
MAX_RUNS = 1_000_000
#: Upper bound on ``retries``.
MAX_RETRIES = 10

Kind = Literal["float", "int", "bool", "str"]


@dataclass(frozen=True)
class Normal:
    """``N(mean, sigma^2)``, optionally truncated to ``[low, high]`` (inverse-CDF draw)."""

    mean: float
    sigma: float
    low: float | None = None
    high: float | None = None

    def sample(self, rng: np.random.Generator) -> float:
        # One uniform draw through the inverse CDF: truncation costs no rejection loop and
        # keeps exactly one draw per run, whatever the bounds.
        lo = 0.0 if self.low is None else float(ndtr((self.low - self.mean) / self.sigma))
        hi = 1.0 if self.high is None else float(ndtr((self.high - self.mean) / self.sigma))
        u = lo + (hi - lo) * rng.random()
        if u <= 0.0 or u >= 1.0:  # only at an untruncated end; rng.random() < 1 always
            u = min(max(u, 1e-300), 1.0 - 1e-16)
        x = self.mean + self.sigma * float(ndtri(u))
        if self.low is not None:
            x = max(x, self.low)
        if self.high is not None:
            x = min(x, self.high)
        return x

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"distribution": "normal", "mean": self.mean, "sigma": self.sigma}
        d.update({k: getattr(self, k) for k in ("low", "high") if getattr(self, k) is not None})
        return d


@dataclass(frozen=True)
class Uniform:
    """``U(low, high)``."""

    low: float
    high: float

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def as_dict(self) -> dict[str, Any]:
        return {"distribution": "uniform", "low": self.low, "high": self.high}


@dataclass(frozen=True)
class Choice:
    """One of ``values``, with probabilities proportional to ``weights`` (default equal)."""

    values: tuple[Any, ...]
    weights: tuple[float, ...] | None = None

    def sample(self, rng: np.random.Generator) -> Any:
        p = None
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            p = w / w.sum()
        return self.values[int(rng.choice(len(self.values), p=p))]

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"distribution": "choice", "values": list(self.values)}
        if self.weights is not None:
            d["weights"] = list(self.weights)
        return d


@dataclass(frozen=True)
class Fixed:
    """Always ``value`` (draws nothing)."""

    value: Any

    def sample(self, rng: np.random.Generator) -> Any:
        return self.value

    def as_dict(self) -> dict[str, Any]:
        return {"distribution": "fixed", "value": self.value}


Distribution = Normal | Uniform | Choice | Fixed

_DISTRIBUTION_FIELDS: dict[str, tuple[set[str], set[str]]] = {
    # name: (required, optional) keys besides "distribution"
    "normal": ({"sigma"}, {"mean", "low", "high"}),
    "uniform": ({"low", "high"}, set()),
    "choice": ({"values"}, {"weights"}),
    "fixed": ({"value"}, set()),
}


@dataclass(frozen=True)
class Parameter:
    """One varied parameter.

    Attributes:
        key: the scenario's parameter key (``"dough.mass"``, ``"toss.twist_perturbation[3]"``).
        distribution: what it is drawn from.
        kind: the type of its values, from the configuration's annotation.
    """

    key: str
    distribution: Distribution
    kind: Kind

    @property
    def varied(self) -> bool:
        """False for ``fixed`` and for a ``choice`` of a single value."""
        d = self.distribution
        if isinstance(d, Fixed):
            return False
        return not (isinstance(d, Choice) and len(set(map(repr, d.values))) == 1)


@dataclass(frozen=True)
class RunTask:
    """Everything one run needs; small and picklable (sent to a worker).

    Attributes:
        index: row of the run in the campaign table (0-based).
        seed: the scenario's seed of this run.
        values: the sampled parameter values by key (spec order).
        overrides: the scenario configuration's overrides (the spec's ``[config]`` with the
            sampled values written in), nested as in a TOML file; with ``seed`` it is the
            run's whole configuration.
        scenario: scenario name.
        attempt: 1 for the first execution, 2 for the first retry, ...
    """

    index: int
    seed: int
    values: dict[str, Any]
    overrides: dict[str, Any]
    scenario: str = "pizza"
    attempt: int = 1


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign specification (module docstring)."""

    scenario: str
    runs: int
    seed: int
    parameters: tuple[Parameter, ...]
    config: dict[str, Any] = field(default_factory=dict)
    retries: int = 2
    description: str = ""

    def as_dict(self) -> dict[str, Any]:
        """Plain data (for ``summary.json`` and to recognise the same spec on ``--resume``)."""
        return {
            "scenario": self.scenario,
            "runs": self.runs,
            "seed": self.seed,
            "retries": self.retries,
            "description": self.description,
            "config": copy.deepcopy(self.config),
            "parameters": {p.key: p.distribution.as_dict() for p in self.parameters},
        }

    def fingerprint(self) -> str:
        """Canonical JSON of everything that decides the table (not ``runs`` or ``retries``).

        Two specs with the same fingerprint give the same row ``i``; ``runs`` only decides
        how many rows there are.
        """
        d = self.as_dict()
        for k in ("runs", "retries", "description"):
            d.pop(k)
        return json.dumps(d, sort_keys=True)

    @property
    def varied(self) -> tuple[Parameter, ...]:
        """The parameters that take more than one value."""
        return tuple(p for p in self.parameters if p.varied)


# -- scenarios ------------------------------------------------------------------------------


def scenario_defaults(name: str) -> Any:
    """The default configuration (a frozen dataclass) of scenario ``name``."""
    if name == "pizza":
        from tosscatch.scenarios.pizza import PizzaConfig

        return PizzaConfig()
    raise CampaignError("scenario", f"unknown scenario {name!r}; valid: 'pizza'")


def check_scenario_config(name: str, config: Any) -> None:
    """Every check the scenario makes before it simulates (the ``--config`` checks).

    Raises:
        InputError: naming the configuration's field.
    """
    if name == "pizza":
        from tosscatch.scenarios.pizza.toss import check_toss_config

        check_toss_config(config)  # validates the whole configuration, then the grasp


# -- parameter keys -------------------------------------------------------------------------

_KEY = re.compile(r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)((?:\[\d+\])*)$")


def _resolve(config: Any, key: str, field_name: str) -> tuple[list[str], list[int], Any, Any]:
    """Dotted names, indices, leaf annotation and leaf value of ``key`` in ``config``.

    Raises:
        CampaignError: the key does not name a scalar parameter of the configuration.
    """
    m = _KEY.match(key)
    if m is None:
        raise CampaignError(
            field_name, "is not a parameter key like 'dough.mass' or 'toss.twist_perturbation[3]'"
        )
    names = m.group(1).split(".")
    indices = [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    if names == ["seed"]:
        raise CampaignError(
            field_name, "the run seed comes from the campaign seed; it is not a parameter"
        )
    node, annotation, path = config, None, ""
    for name in names:
        if not (dataclasses.is_dataclass(node) and not isinstance(node, type)):
            raise CampaignError(field_name, f"{path} is not a table of parameters")
        fields = {f.name for f in dataclasses.fields(node)}
        if name not in fields:
            where = f" in {path}" if path else ""
            raise CampaignError(
                field_name,
                f"unknown parameter {name!r}{where}; valid keys here are: "
                + ", ".join(sorted(fields)),
            )
        annotation = typing.get_type_hints(type(node))[name]
        node = getattr(node, name)
        path = f"{path}.{name}" if path else name
    if dataclasses.is_dataclass(node):
        valid = ", ".join(sorted(f.name for f in dataclasses.fields(node)))
        raise CampaignError(field_name, f"{path} is a table; name one of its keys: {valid}")
    for i in indices:
        if typing.get_origin(annotation) is not tuple or not isinstance(node, tuple):
            raise CampaignError(field_name, f"{path} is not a list; drop the index [{i}]")
        if i >= len(node):
            raise CampaignError(field_name, f"index [{i}] out of range: {path} has {len(node)}")
        args = typing.get_args(annotation)
        annotation = args[0] if len(args) == 2 and args[1] is Ellipsis else args[i]
        node = node[i]
        path = f"{path}[{i}]"
    if typing.get_origin(annotation) is tuple:
        raise CampaignError(
            field_name, f"{path} is a list of {len(node)}; vary its entries, e.g. {path}[0]"
        )
    return names, indices, annotation, node


def _kind(annotation: Any) -> Kind:
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    base = args[0] if typing.get_origin(annotation) is not None and args else annotation
    return {float: "float", int: "int", bool: "bool", str: "str"}.get(base, "str")  # type: ignore[return-value]


def _set_override(
    overrides: dict[str, Any], base: Any, names: Sequence[str], indices: Sequence[int], value: Any
) -> None:
    """Write ``value`` at ``names[indices]`` into the nested ``overrides`` (in place).

    An entry of a list parameter replaces that entry of the list already in ``overrides``
    or, failing that, of the base configuration's list.
    """
    node = overrides
    for name in names[:-1]:
        node = node.setdefault(name, {})
    last = names[-1]
    if not indices:
        node[last] = value
        return
    current = node.get(last)
    if current is None:
        current = base
        for name in names:
            current = getattr(current, name)
    container = json.loads(json.dumps(current))  # nested tuples -> nested lists, a copy
    inner = container
    for i in indices[:-1]:
        inner = inner[i]
    inner[indices[-1]] = value
    node[last] = container


def _nest(names: Sequence[str], indices: Sequence[int], value: Any, base: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    _set_override(out, base, names, indices, value)
    return out


# -- parsing --------------------------------------------------------------------------------

_TOP_KEYS = {"scenario", "runs", "seed", "retries", "description", "config", "parameters"}


def _integer(x: Any, field_name: str, lo: int, hi: int) -> int:
    if isinstance(x, bool) or not isinstance(x, int):
        raise CampaignError(field_name, f"must be an integer, got {x!r}")
    if not lo <= x <= hi:
        raise CampaignError(field_name, f"must be in [{lo}, {hi:,}], got {x}")
    return x


def _number(x: Any, field_name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise CampaignError(field_name, f"must be a number, got {x!r}")
    if not math.isfinite(x):
        raise CampaignError(field_name, f"must be finite, got {x}")
    return float(x)


def _flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Mapping[str, Any]]:
    """``{"dough": {"mass": {...}}}`` and ``{"dough.mass": {...}}`` alike -> flat keys."""
    flat: dict[str, Mapping[str, Any]] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if not isinstance(value, Mapping):
            raise CampaignError(f"parameters.{dotted}", "must be a table with a 'distribution' key")
        if "distribution" in value:
            flat[dotted] = value
        else:
            flat.update(_flatten(value, f"{dotted}."))
    return flat


def _distribution(
    d: Mapping[str, Any], field_name: str, kind: Kind, base_value: Any
) -> Distribution:
    name = d["distribution"]
    if name not in _DISTRIBUTION_FIELDS:
        valid = ", ".join(sorted(_DISTRIBUTION_FIELDS))
        raise CampaignError(
            f"{field_name}.distribution", f"unknown distribution {name!r}; valid: {valid}"
        )
    required, optional = _DISTRIBUTION_FIELDS[name]
    for key in d:
        if key != "distribution" and key not in required | optional:
            valid = ", ".join(sorted(required | optional))
            raise CampaignError(
                f"{field_name}.{key}", f"unknown key for a {name} distribution; valid: {valid}"
            )
    for key in sorted(required):
        if key not in d:
            raise CampaignError(f"{field_name}.{key}", f"missing: a {name} distribution needs it")
    if name in ("normal", "uniform") and kind != "float":
        raise CampaignError(
            f"{field_name}.distribution",
            f"a {name} distribution draws real numbers but the parameter is of type {kind}; "
            "use 'choice' or 'fixed'",
        )
    if name == "normal":
        sigma = _number(d["sigma"], f"{field_name}.sigma")
        if sigma <= 0.0:
            raise CampaignError(f"{field_name}.sigma", f"must be > 0, got {sigma}")
        mean = _number(d.get("mean", base_value), f"{field_name}.mean")
        low = None if "low" not in d else _number(d["low"], f"{field_name}.low")
        high = None if "high" not in d else _number(d["high"], f"{field_name}.high")
        if low is not None and high is not None and not low < high:
            raise CampaignError(f"{field_name}.high", f"must be > low = {low}, got {high}")
        # the truncated range must hold some probability, or the inverse CDF degenerates
        mass = float(ndtr(((high if high is not None else math.inf) - mean) / sigma)) - float(
            ndtr(((low if low is not None else -math.inf) - mean) / sigma)
        )
        if mass < 1e-12:
            raise CampaignError(
                f"{field_name}.low",
                f"[low, high] holds no probability of N({mean}, {sigma}^2); move the bounds",
            )
        return Normal(mean, sigma, low, high)
    if name == "uniform":
        low = _number(d["low"], f"{field_name}.low")
        high = _number(d["high"], f"{field_name}.high")
        if not low < high:
            raise CampaignError(f"{field_name}.high", f"must be > low = {low}, got {high}")
        return Uniform(low, high)
    if name == "choice":
        values = d["values"]
        if not isinstance(values, list) or not values:
            raise CampaignError(f"{field_name}.values", f"must be a non-empty list, got {values!r}")
        weights = d.get("weights")
        if weights is not None:
            if not isinstance(weights, list) or len(weights) != len(values):
                raise CampaignError(
                    f"{field_name}.weights", f"must be a list of {len(values)} numbers"
                )
            w = [_number(x, f"{field_name}.weights[{i}]") for i, x in enumerate(weights)]
            if min(w) < 0.0 or sum(w) <= 0.0:
                raise CampaignError(f"{field_name}.weights", "must be >= 0 with a positive sum")
            return Choice(tuple(values), tuple(w))
        return Choice(tuple(values))
    return Fixed(d["value"])


def _values(dist: Distribution) -> list[tuple[str, Any]]:
    """The explicit values of a choice/fixed distribution, with their spec fields."""
    if isinstance(dist, Choice):
        return [(f"values[{i}]", v) for i, v in enumerate(dist.values)]
    if isinstance(dist, Fixed):
        return [("value", dist.value)]
    return []


def parse_spec(data: Mapping[str, Any]) -> CampaignSpec:
    """Validate a spec (the TOML file's content) and return it.

    Raises:
        CampaignError: naming the offending field (``runs``, ``parameters.dough.mass.sigma``,
            ...) and what is valid.
    """
    for key in data:
        if key not in _TOP_KEYS:
            raise CampaignError(key, "unknown key; valid keys are: " + ", ".join(sorted(_TOP_KEYS)))
    for key in ("scenario", "runs", "seed"):
        if key not in data:
            raise CampaignError(key, "missing: a campaign spec needs scenario, runs and seed")
    scenario = data["scenario"]
    if not isinstance(scenario, str):
        raise CampaignError("scenario", f"must be a string, got {scenario!r}")
    defaults = scenario_defaults(scenario)
    runs = _integer(data["runs"], "runs", 1, MAX_RUNS)
    seed = _integer(data["seed"], "seed", 0, 2**63 - 1)
    retries = _integer(data.get("retries", 2), "retries", 0, MAX_RETRIES)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise CampaignError("description", f"must be a string, got {description!r}")
    base_overrides = data.get("config", {})
    if not isinstance(base_overrides, Mapping):
        raise CampaignError("config", "must be a table of the scenario's parameters")
    if "seed" in base_overrides:
        raise CampaignError("config.seed", "the run seed comes from the campaign seed")
    try:
        base = apply_overrides(defaults, base_overrides)
        check_scenario_config(scenario, base)
    except InputError as err:
        raise CampaignError(f"config.{err.field}", err.detail) from err
    table = data.get("parameters", {})
    if not isinstance(table, Mapping):
        raise CampaignError("parameters", "must be a table of distributions")
    parameters: list[Parameter] = []
    for key, entry in _flatten(table).items():
        field_name = f"parameters.{key}"
        names, indices, annotation, base_value = _resolve(base, key, field_name)
        if base_value is None:  # left to the scenario (an arm's default): the value it runs
            base_value = _resolve(base.validate(), key, field_name)[3]
        kind = _kind(annotation)
        dist = _distribution(entry, field_name, kind, base_value)
        for where, value in _values(dist):
            try:
                check_scenario_config(
                    scenario, apply_overrides(base, _nest(names, indices, value, base))
                )
            except InputError as err:
                raise CampaignError(f"{field_name}.{where}", err.detail) from err
        parameters.append(Parameter(key, dist, kind))
    return CampaignSpec(
        scenario=scenario,
        runs=runs,
        seed=seed,
        parameters=tuple(parameters),
        config=copy.deepcopy(dict(base_overrides)),
        retries=retries,
        description=description,
    )


def load_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a spec file.

    Raises:
        CampaignError: no such file (field ``SPEC``), invalid TOML, or an invalid field.
    """
    p = Path(path)
    if not p.is_file():
        raise CampaignError("SPEC", f"no such file: {p}")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise CampaignError("SPEC", f"{p} is not valid TOML: {err}") from err
    return parse_spec(data)


# -- sampling -------------------------------------------------------------------------------


def _coerce_sample(value: Any, kind: Kind) -> Any:
    if kind == "float":
        return float(value)
    return value


def run_tasks(
    spec: CampaignSpec, indices: Sequence[int] | None = None, *, check: bool = True
) -> list[RunTask]:
    """The tasks of runs ``indices`` (default: all), their configurations checked.

    Args:
        spec: the campaign.
        indices: which runs (each in ``[0, runs)``).
        check: apply the scenario's validation to every sampled configuration.

    Raises:
        CampaignError: a run's sampled configuration fails the scenario's validation
            (named ``parameters.<key>`` when the failing field is a varied parameter).
    """
    defaults = scenario_defaults(spec.scenario)
    base = apply_overrides(defaults, spec.config)
    children = np.random.SeedSequence(spec.seed).spawn(spec.runs)
    resolved = [(p, *_resolve(base, p.key, f"parameters.{p.key}")[:2]) for p in spec.parameters]
    tasks: list[RunTask] = []
    for i in range(spec.runs) if indices is None else indices:
        if not 0 <= i < spec.runs:
            raise CampaignError("--print-run", f"must be in [0, {spec.runs - 1}], got {i}")
        params_ss, run_ss = children[i].spawn(2)
        rng = np.random.default_rng(params_ss)
        run_seed = int(run_ss.generate_state(1, dtype=np.uint32)[0])
        overrides = copy.deepcopy(spec.config)
        values: dict[str, Any] = {}
        for p, names, idx in resolved:
            value = _coerce_sample(p.distribution.sample(rng), p.kind)
            values[p.key] = value
            _set_override(overrides, base, names, idx, value)
        task = RunTask(i, run_seed, values, overrides, spec.scenario)
        if check:
            _check_task(spec, task, defaults)
        tasks.append(task)
    return tasks


def _check_task(spec: CampaignSpec, task: RunTask, defaults: Any) -> None:
    try:
        config = dataclasses.replace(apply_overrides(defaults, task.overrides), seed=task.seed)
        check_scenario_config(spec.scenario, config)
    except InputError as err:
        failing = err.field.split("[")[0]
        key = next((k for k in task.values if k.split("[")[0] == failing), None)
        drew = "" if key is None else f" (drew {task.values[key]!r})"
        name = f"parameters.{key}" if key is not None else f"config.{err.field}"
        raise CampaignError(
            name,
            f"run {task.index}'s sampled configuration fails the scenario's check{drew}: "
            f"{err}; narrow or bound the distributions",
        ) from err


def scenario_config(task: RunTask) -> Any:
    """The scenario configuration of ``task`` (overrides applied, its seed set)."""
    defaults = scenario_defaults(task.scenario)
    return dataclasses.replace(apply_overrides(defaults, task.overrides), seed=task.seed)


# -- TOML of one run ------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise CampaignError("value", f"cannot write {value} to TOML")
        return repr(value)  # the shortest string that reads back as the same float
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise CampaignError("value", f"cannot write {type(value).__name__} to TOML")


def to_toml(data: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """A TOML document of nested tables of scalars and lists (what :func:`load_toml` reads)."""
    lines = [f"# {h}" if h else "#" for h in header]

    def table(d: Mapping[str, Any], path: str) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, Mapping)}
        tables = {k: v for k, v in d.items() if isinstance(v, Mapping)}
        if path and scalars:
            lines.append(f"[{path}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in scalars.items())
        for k, v in tables.items():
            table(v, f"{path}.{k}" if path else k)

    table(data, "")
    return "\n".join(lines) + "\n"
