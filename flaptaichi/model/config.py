"""Configuration: TOML -> validated, frozen dataclasses.

The shipped file `configs/flap_mechanism.toml` holds every parameter. A user file is a layer over it: any key it
sets replaces the shipped value, so a file of two lines is enough to change mu and the wear. This module is the
one place that validates; every problem raises `ConfigError` with one line naming the key, the value and what is
allowed.
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from flaptaichi.display import shown, shown_path
from flaptaichi.model import constraints
from flaptaichi.model.cost_model import DESIGNABLE, LAWS, CostLaw, Design, check_cost_law
from flaptaichi.model.layout import HINGES, INTEGRATORS, STROKES

UNSIMULATED = ("fail", "exclude")  # limits.unsimulated


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


@dataclass(frozen=True)
class Distribution:
    """A normal parameter: mean `nominal`, standard deviation `tolerance / 3` (paper, Table 1)."""

    nominal: float
    tolerance: float

    @property
    def sigma(self) -> float:
        return self.tolerance / 3.0


@dataclass(frozen=True)
class Mechanism:
    l1: Distribution
    l2: Distribution
    l3: Distribution
    l4: Distribution
    l5: Distribution
    w1: Distribution
    w2: Distribution
    w3: Distribution
    alpha_deg: Distribution
    aero_load: Distribution
    masses: tuple[float, float, float, float, float]
    theta_c_deg: float
    theta_k_deg: float
    gravity: float
    centroid_fraction: float
    rc3: float
    flap_inertia: float

    RANDOM = ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg", "aero_load")


@dataclass(frozen=True)
class Clearance:
    hinges: tuple[str, ...]
    tolerance: float

    @property
    def sigma(self) -> float:
        return self.tolerance / 3.0


@dataclass(frozen=True)
class BranchSeed:
    crank_deg: float
    th2_deg: float
    th3_deg: float
    th5_deg: float
    s: float


@dataclass(frozen=True)
class Motion:
    kind: str
    stroke_time: float
    retracted_crank_deg: float
    takeoff_deflection_deg: float
    full_deflection_deg: float
    branch_seed: BranchSeed
    assembly_increment_deg: float
    stroke: str


@dataclass(frozen=True)
class TimeGrid:
    steps: int


@dataclass(frozen=True)
class Numerics:
    newton_tol: float
    newton_max_iter: int
    locate_tol: float
    velocity_deadband: float
    pivot_tol: float
    project: bool
    integrator: str


@dataclass(frozen=True)
class Friction:
    """Track friction: mu is the mean; with mu_cov > 0 each sample draws mu ~ N(mu, (mu_cov mu)^2)."""

    mu: float
    mu_cov: float = 0.0

    @property
    def sigma(self) -> float:
        return self.mu_cov * self.mu


@dataclass(frozen=True)
class Wear:
    delta: float


@dataclass(frozen=True)
class LogNormal:
    """A lognormal wear coefficient: `median` (m^2/N) and coefficient of variation `cov` (std / mean)."""

    median: float
    cov: float

    @property
    def sigma_log(self) -> float:
        """Standard deviation of ln K."""
        return math.sqrt(math.log1p(self.cov * self.cov))

    @property
    def mean(self) -> float:
        """E[K] = median exp(sigma_log^2 / 2) = median sqrt(1 + cov^2)."""
        return self.median * math.sqrt(1.0 + self.cov * self.cov)


@dataclass(frozen=True)
class WearLife:
    """Archard wear of the hinges and the track over flights (docs/model.md, "Wear life")."""

    hinge_coefficient: dict[str, LogNormal]   # K_h per hinge (m^2/N); a hinge with median 0 does not wear
    bushing_length: dict[str, float]          # b_h per hinge, m
    track_coefficient: LogNormal              # K_t, m^2/N
    track_contact_area: float                 # A_t, m^2
    strokes_per_flight: dict[str, int]        # per stroke ("extension", "retraction")
    service_goal_flights: int                 # the flights at which the default K give 12 mm mean projected wear
    block_flights: int                        # flights between updates of the wear rates
    rate_steps: int                           # time steps of the full-stroke passes that give the wear rates
    rate_assembly_increment_deg: float        # crank step of those passes' assembly continuation, deg


@dataclass(frozen=True)
class Limits:
    deflection_error_deg: float
    seizure_torque: float
    seizure_window_deg: tuple[float, float]
    confidence: float
    unsimulated: str = "fail"  # a sample that did not simulate: a failure ("fail") or left out of R ("exclude")


@dataclass(frozen=True)
class Config:
    mechanism: Mechanism
    clearance: Clearance
    motion: Motion
    time: TimeGrid
    numerics: Numerics
    friction: Friction
    wear: Wear
    limits: Limits
    wear_life: WearLife
    design: Design
    toml_text: str = dataclasses.field(default="", compare=False, repr=False)

    def with_values(self, *, mu: float | None = None, wear: float | None = None,
                    steps: int | None = None, stroke: str | None = None) -> Config:
        """A copy with friction mu, wear delta (m), time steps or the stroke replaced, validated like the file."""
        raw = _to_raw(self)
        if stroke is not None:
            raw["motion"]["stroke"] = stroke
        if mu is not None:
            raw["friction"]["mu"] = mu
        if wear is not None:
            raw["wear"]["delta"] = wear
        if steps is not None:
            raw["time"]["steps"] = steps
        config = parse_config(raw)
        return dataclasses.replace(config, toml_text=to_toml(config))


# ----------------------------------------------------------------------------------------------- checks
Check = Callable[[Any], str | None]


def _positive(v: float) -> str | None:
    return None if v > 0 else "must be > 0"


def _non_negative(v: float) -> str | None:
    return None if v >= 0 else "must be >= 0"


def _in_range(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Check:
    text = f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"

    def check(v: float) -> str | None:
        ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        return None if ok else f"must be in {text}"
    check.allowed = text  # type: ignore[attr-defined]  # (read by allowed_text)
    return check


def _within(allowed: constraints.Range) -> Check:
    def check(v: float) -> str | None:
        return None if allowed.contains(v) else f"must be in {allowed.text()}"
    check.allowed = allowed.text()  # type: ignore[attr-defined]
    return check


def _one_of(values: tuple[str, ...]) -> Check:
    allowed = f"one of {', '.join(values)}" if len(values) > 1 else repr(values[0])

    def check(v: str) -> str | None:
        return None if v in values else f"must be {allowed}"
    check.allowed = allowed  # type: ignore[attr-defined]
    return check


def _any(v: Any) -> str | None:
    return None


def allowed_text(check: Check | None) -> str:
    """What a schema check allows, in words (config show, the config reference)."""
    return {_positive: "> 0", _non_negative: ">= 0", _any: "any", None: ""}.get(check) or getattr(check, "allowed", "")


def _dist(positive_nominal: bool) -> dict[str, tuple[type, Check]]:
    return {"nominal": (float, _positive if positive_nominal else _any), "tolerance": (float, _non_negative)}


SCHEMA: dict[str, Any] = {
    "mechanism": {
        **{name: _dist(True) for name in ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3")},
        "alpha_deg": {"nominal": (float, _in_range(-89.0, 89.0)), "tolerance": (float, _non_negative)},
        "aero_load": {"nominal": (float, _any), "tolerance": (float, _non_negative)},
        "masses": (list, None),
        "theta_c_deg": (float, _in_range(-360.0, 360.0)),
        "theta_k_deg": (float, _in_range(-360.0, 360.0)),
        "gravity": (float, _non_negative),
        "centroid_fraction": (float, _in_range(0.0, 1.0)),
        "rc3": (float, _non_negative),
        "flap_inertia": (float, _positive),
    },
    "clearance": {"hinges": (list, None), "tolerance": (float, _non_negative)},
    "motion": {
        "kind": (str, _one_of(("cycloidal",))),
        "stroke_time": (float, _positive),
        "retracted_crank_deg": (float, _in_range(-360.0, 360.0)),
        "takeoff_deflection_deg": (float, _positive),
        "full_deflection_deg": (float, _positive),
        "branch_seed": {
            "crank_deg": (float, _in_range(-360.0, 360.0)),
            "th2_deg": (float, _in_range(-360.0, 360.0)),
            "th3_deg": (float, _in_range(-360.0, 360.0)),
            "th5_deg": (float, _in_range(-360.0, 360.0)),
            "s": (float, _any),
        },
        "assembly_increment_deg": (float, _in_range(0.0, 10.0, lo_open=True)),
        "stroke": (str, _one_of(STROKES)),
    },
    "time": {"steps": (int, _within(constraints.STEPS))},
    "numerics": {
        "newton_tol": (float, _in_range(0.0, 1e-6, lo_open=True)),
        "newton_max_iter": (int, _in_range(1, 1000)),
        "locate_tol": (float, _in_range(0.0, 1e-4, lo_open=True)),
        "velocity_deadband": (float, _non_negative),
        "pivot_tol": (float, _non_negative),
        "project": (bool, _any),
        "integrator": (str, _one_of(INTEGRATORS)),
    },
    "friction": {"mu": (float, _within(constraints.MU)), "mu_cov": (float, _in_range(0.0, 0.2))},
    "wear": {"delta": (float, _within(constraints.WEAR))},
    "wear_life": {
        "hinge_coefficient": {h: {"median": (float, _non_negative), "cov": (float, _in_range(0.0, 10.0))}
                              for h in HINGES},
        "bushing_length": {h: (float, _positive) for h in HINGES},
        "track_coefficient": {"median": (float, _non_negative), "cov": (float, _in_range(0.0, 10.0))},
        "track_contact_area": (float, _positive),
        "strokes_per_flight": {stroke: (int, _in_range(0, 100)) for stroke in STROKES},
        "service_goal_flights": (int, _in_range(1, 10**7)),
        "block_flights": (int, _in_range(1, 10**7)),
        "rate_steps": (int, _within(constraints.STEPS)),
        "rate_assembly_increment_deg": (float, _in_range(0.0, 10.0, lo_open=True)),
    },
    "design": {
        "variables": (list, None),
        "confidence": (float, _in_range(0.5, 1.0, hi_open=True)),
        "samples": (int, _in_range(100, 10**8)),
        "ess_fraction": (float, _in_range(0.0, 1.0, lo_open=True, hi_open=True)),
        "max_step": (float, _in_range(1.0, math.sqrt(2.0), lo_open=True, hi_open=True)),
        "verify_cov": (float, _in_range(0.0, 1.0, lo_open=True)),
        "verify_max_evaluations": (int, _in_range(100, 10**10)),
        "cost": {name: {"law": (str, lambda v: None if v in LAWS else f"must be one of {', '.join(LAWS)}"),
                        "a": (float, _non_negative), "b": (float, _positive), "exponent": (float, _positive),
                        "lower": (float, _positive), "upper": (float, _positive)} for name in DESIGNABLE},
    },
    "limits": {
        "deflection_error_deg": (float, _positive),
        "seizure_torque": (float, _positive),
        "seizure_window_deg": (list, None),
        "confidence": (float, _in_range(0.0, 1.0, lo_open=True, hi_open=True)),
        "unsimulated": (str, _one_of(UNSIMULATED)),
    },
}


def _fail(key: str, value: Any, allowed: str) -> ConfigError:
    return ConfigError(f"config: {key} = {shown(value)}: {allowed}")


def _scalar(key: str, value: Any, kind: type, check: Check | None) -> Any:
    if kind is bool:
        if not isinstance(value, bool):
            raise _fail(key, value, "must be true or false")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(key, value, "must be an integer")
    elif kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(key, value, "must be a number")
        value = float(value)
        if not math.isfinite(value):
            raise _fail(key, value, "must be a finite number")
    elif kind is str and not isinstance(value, str):
        raise _fail(key, value, "must be a string")
    elif kind is list and not isinstance(value, list):
        raise _fail(key, value, "must be a list")
    if check is not None:
        problem = check(value)
        if problem:
            raise _fail(key, value, problem)
    return value


def _validate(raw: Any, schema: dict[str, Any], prefix: str) -> dict[str, Any]:
    if not isinstance(raw, dict):
        raise _fail(prefix.rstrip("."), raw, "must be a table")
    for key in raw:
        if key not in schema:
            raise _fail(prefix + key, raw[key], f"unknown key; allowed: {', '.join(schema)}")
    out: dict[str, Any] = {}
    for key, spec in schema.items():
        if key not in raw:
            raise ConfigError(f"config: {prefix}{key} is missing: it is required")
        out[key] = (_validate(raw[key], spec, f"{prefix}{key}.") if isinstance(spec, dict)
                    else _scalar(prefix + key, raw[key], *spec))
    return out


def _numbers(key: str, values: list, count: int, check: Check) -> tuple[float, ...]:
    if len(values) != count:
        raise _fail(key, values, f"must hold {count} numbers")
    return tuple(_scalar(f"{key}[{i}]", v, float, check) for i, v in enumerate(values))


def parse_config(raw: dict[str, Any], toml_text: str = "") -> Config:
    """Validate a complete configuration mapping and build the frozen `Config`."""
    v = _validate(raw, SCHEMA, "")
    m = v["mechanism"]
    masses = _numbers("mechanism.masses", m["masses"], 5, _positive)
    hinges = v["clearance"]["hinges"]
    for h in hinges:
        if h not in HINGES or hinges.count(h) > 1:
            raise _fail("clearance.hinges", hinges, f"must be distinct names from {', '.join(HINGES)}")
    lo, hi = _numbers("limits.seizure_window_deg", v["limits"]["seizure_window_deg"], 2, _non_negative)
    mo = v["motion"]
    if not lo < hi:
        raise _fail("limits.seizure_window_deg", [lo, hi], "must be [low, high] with low < high")
    if not hi < mo["full_deflection_deg"]:
        raise _fail("limits.seizure_window_deg", [lo, hi], "must end below motion.full_deflection_deg")
    if not mo["takeoff_deflection_deg"] < mo["full_deflection_deg"]:
        raise _fail("motion.takeoff_deflection_deg", mo["takeoff_deflection_deg"],
                    "must be below motion.full_deflection_deg")
    if not v["wear"]["delta"] < m["w3"]["nominal"]:
        raise _fail("wear.delta", v["wear"]["delta"], "must be below mechanism.w3.nominal")
    mechanism = Mechanism(
        **{name: Distribution(**m[name]) for name in Mechanism.RANDOM},
        masses=masses,  # type: ignore[arg-type]
        **{k: m[k] for k in ("theta_c_deg", "theta_k_deg", "gravity", "centroid_fraction", "rc3", "flap_inertia")},
    )
    limits = v["limits"]
    life = v["wear_life"]
    if sum(life["strokes_per_flight"].values()) == 0:
        raise _fail("wear_life.strokes_per_flight", life["strokes_per_flight"], "must hold at least one stroke")
    wear_life = WearLife(
        hinge_coefficient={h: LogNormal(**life["hinge_coefficient"][h]) for h in HINGES},
        bushing_length=dict(life["bushing_length"]),
        track_coefficient=LogNormal(**life["track_coefficient"]),
        track_contact_area=life["track_contact_area"],
        strokes_per_flight=dict(life["strokes_per_flight"]),
        service_goal_flights=life["service_goal_flights"], block_flights=life["block_flights"],
        rate_steps=life["rate_steps"], rate_assembly_increment_deg=life["rate_assembly_increment_deg"])
    design = _design(v["design"])
    return Config(
        mechanism=mechanism,
        clearance=Clearance(hinges=tuple(hinges), tolerance=v["clearance"]["tolerance"]),
        motion=Motion(**{**mo, "branch_seed": BranchSeed(**mo["branch_seed"])}),
        time=TimeGrid(**v["time"]),
        numerics=Numerics(**v["numerics"]),
        friction=Friction(**v["friction"]),
        wear=Wear(**v["wear"]),
        limits=Limits(deflection_error_deg=limits["deflection_error_deg"], seizure_torque=limits["seizure_torque"],
                      seizure_window_deg=(lo, hi), confidence=limits["confidence"],
                      unsimulated=limits["unsimulated"]),
        wear_life=wear_life,
        design=design,
        toml_text=toml_text,
    )


def _design(d: dict[str, Any]) -> Design:
    """The validated [design] section (variables distinct names of DESIGNABLE, every law usable)."""
    variables = d["variables"]
    if not variables or any(v not in DESIGNABLE or variables.count(v) > 1 for v in variables):
        raise _fail("design.variables", variables, f"must be distinct names from {', '.join(DESIGNABLE)}")
    cost = {name: CostLaw(**law) for name, law in d["cost"].items()}
    for name, law in cost.items():
        problem = check_cost_law(f"design.cost.{name}", law)
        if problem:
            raise ConfigError(f"config: {problem}")
    return Design(variables=tuple(variables), cost=cost, **{k: d[k] for k in (
        "confidence", "samples", "ess_fraction", "max_step", "verify_cov", "verify_max_evaluations")})


def _merge(base: dict[str, Any], layer: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in layer.items():
        out[key] = _merge(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return out


def _to_raw(config: Config) -> dict[str, Any]:
    raw = dataclasses.asdict(config)
    raw.pop("toml_text")
    raw["mechanism"]["masses"] = list(raw["mechanism"]["masses"])
    raw["clearance"]["hinges"] = list(raw["clearance"]["hinges"])
    raw["limits"]["seizure_window_deg"] = list(raw["limits"]["seizure_window_deg"])
    raw["design"]["variables"] = list(raw["design"]["variables"])
    return raw


def toml_value(value: Any) -> str:
    """A TOML literal for a scalar, list or (inline) table value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"


def to_toml(config: Config) -> str:
    """The effective configuration as a complete TOML document (loadable with load_config)."""
    lines = ["# flaptaichi effective configuration"]
    for section, table in _to_raw(config).items():
        lines.append(f"\n[{section}]")
        lines.extend(f"{key} = {toml_value(value)}" for key, value in table.items())
    return "\n".join(lines) + "\n"


def default_config_path() -> Path:
    """The shipped configuration file."""
    return Path(str(resources.files("flaptaichi.configs").joinpath("flap_mechanism.toml")))


def _parse_toml(text: str, where: str) -> dict[str, Any]:
    """The TOML `text` as a mapping (ConfigError, one line, if it is not valid or nests too deeply)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config: {where}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ConfigError(f"config: {where}: nests arrays or tables too deeply to be a configuration") from None


def _read_toml(path: Path) -> tuple[dict[str, Any], str]:
    if path.exists() and not path.is_dir() and not path.is_file():
        raise ConfigError(f"config: file {shown_path(path)}: is not a regular file (a FIFO, device or socket)")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"config: file {str(path)!r}: does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"config: file {str(path)!r}: cannot be read ({exc.__class__.__name__})") from None
    return _parse_toml(text, f"file {shown_path(path)}"), text


def config_from_toml(text: str) -> Config:
    """The configuration recorded as TOML text (a result file's config_toml). Keys that a newer version added
    take their shipped values, so files written before the addition still open."""
    raw = _parse_toml(text, "recorded TOML")
    base, _ = _read_toml(default_config_path())
    return dataclasses.replace(parse_config(_merge(base, raw)), toml_text=text)


def read_layer(path: str | Path) -> dict[str, Any]:
    """The keys a user's TOML file sets (not merged with the shipped file); ConfigError if unreadable."""
    return _read_toml(Path(path))[0]


def check_sections(layer: dict[str, Any]) -> None:
    """ConfigError naming the first top-level key of a layer that is not a section."""
    for key in layer:
        if key not in SCHEMA:
            raise _fail(key, layer[key], f"unknown section; allowed: {', '.join(SCHEMA)}")


def load_config(path: str | Path | None = None) -> Config:
    """The shipped configuration, with the user's TOML file at `path` (if any) layered over it."""
    base, base_text = _read_toml(default_config_path())
    if path is None:
        return parse_config(base, toml_text=base_text)
    layer, text = _read_toml(Path(path))
    check_sections(layer)
    config = parse_config(_merge(base, layer))
    return dataclasses.replace(config, toml_text=to_toml(config))


def config_digest(config: Config) -> str:
    """SHA-256 of the configuration's values (not of its comments)."""
    return hashlib.sha256(repr(config).encode()).hexdigest()
