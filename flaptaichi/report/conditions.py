"""The conditions a result was obtained under, read from its file's stored configuration and attributes.

`conditions(attrs, ...)` gives an ordered {label: value} of the limit state and its threshold, wear Δ, μ (and its
c.o.v. when random), stroke, steps, seed, the samples or model evaluations, and whether the configuration is the
shipped one (else its digest and the keys that differ). `distinct_labels` names several results so that no two
labels coincide: the method plus the conditions that differ between them.
"""
from __future__ import annotations

import dataclasses
import textwrap
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any

from flaptaichi.model.config import Config, ConfigError, config_from_toml, load_config
from flaptaichi.model.limit_states import LIMIT_STATES
from flaptaichi.reliability.series import SERIES

COUNT_KEYS = ("samples", "evaluations")   # counts differ run to run: drawn on the axis, not in a legend
SHOWN_DIFFERENCES = 4                      # config keys listed when the config is not the shipped one
CHARS_PER_INCH = 11                        # title characters per inch of figure width at 10 pt


def stored_config(attrs: Mapping[str, Any]) -> Config | None:
    """The configuration a file records (config_toml, or a sweep's base_config_toml); None if it holds none."""
    text = attrs.get("config_toml", attrs.get("base_config_toml"))
    if text is None:
        return None
    try:
        return config_from_toml(text.decode() if isinstance(text, bytes) else str(text))
    except ConfigError:
        return None


@cache
def _shipped() -> dict[str, Any]:
    return _flat(dataclasses.asdict(load_config()))


def _flat(raw: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "toml_text":
            continue
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def config_differences(config: Config) -> list[str]:
    """The dotted keys whose values differ from the shipped configuration's (wear and μ included)."""
    shipped, mine = _shipped(), _flat(dataclasses.asdict(config))
    return [key for key, value in mine.items() if shipped.get(key) != value]


def threshold_text(limit: str, config: Config) -> str:
    """A limit state with its threshold, e.g. 'deflection accuracy (|err| ≤ 1.5°)'; 'both': each of them;
    'series': the series system of both (a sample fails where either fails), each with its threshold."""
    if limit == "both":
        return "; ".join(ls.title(config.limits) for ls in LIMIT_STATES.values())
    if limit == SERIES:
        return "series system of " + " or ".join(ls.title(config.limits) for ls in LIMIT_STATES.values())
    return LIMIT_STATES[limit].title(config.limits) if limit in LIMIT_STATES else limit


def threshold_range_text(limit: str, thresholds: Sequence[float]) -> str:
    """A multi-threshold run's limit state, e.g. 'deflection accuracy at |err| = 0.8 … 2 (5 thresholds)'."""
    ls = LIMIT_STATES[limit]
    return f"{ls.label} at {ls.symbol} = {min(thresholds):g} … {max(thresholds):g} ({len(thresholds)} thresholds)"


def _text(value: Any) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def conditions(attrs: Mapping[str, Any], limit: str | None = None, samples: int | None = None,
               evaluations: int | None = None) -> dict[str, str]:
    """Ordered {label: value} of the conditions of a result with root attributes `attrs` (see the module)."""
    config = stored_config(attrs)
    limit = limit or (_text(attrs["limit"]) if "limit" in attrs else None)
    out: dict[str, str] = {}
    if limit is not None:
        out["limit state"] = threshold_text(limit, config) if config else limit
    if config is not None:
        out["wear Δ"] = f"{config.wear.delta * 1e3:g} mm"
        out["μ"] = f"{config.friction.mu:g}" + (f" (c.o.v. {config.friction.mu_cov:g})"
                                                if config.friction.mu_cov > 0 else "")
        out["stroke"] = config.motion.stroke
        out["steps"] = str(config.time.steps)
    if "seed" in attrs:
        out["seed"] = _text(attrs["seed"])
    if samples is not None:
        out["samples"] = f"{samples:,}"
    if evaluations is not None:
        out["evaluations"] = f"{evaluations:,}"
    if config is not None:
        out["config"] = _config_text(config, attrs)
    else:
        out["config"] = "not recorded in the file"
    return out


def _config_text(config: Config, attrs: Mapping[str, Any]) -> str:
    differ = config_differences(config)
    if not differ:
        return "shipped"
    digest = _text(attrs.get("config_sha256", attrs.get("base_config_sha256", "")))[:12]
    listed = ", ".join(differ[:SHOWN_DIFFERENCES]) + (f" (+{len(differ) - SHOWN_DIFFERENCES})"
                                                       if len(differ) > SHOWN_DIFFERENCES else "")
    return f"sha256 {digest}…, differs from the shipped one in {listed}" if digest else f"differs in {listed}"


def one_line(items: Mapping[str, str], skip: Sequence[str] = ()) -> str:
    """'limit state …, wear Δ 8 mm, μ 0.16, …' (the items not in `skip`)."""
    return ", ".join(f"{k} {v}" for k, v in items.items() if k not in skip)


def distinct_labels(methods: Sequence[str], items: Sequence[Mapping[str, str]], names: Sequence[str]) -> list[str]:
    """A label per result: its method plus the conditions that differ between the results (counts left out);
    where two are still alike, their file names tell them apart."""
    keys = [k for k in dict.fromkeys(k for it in items for k in it)
            if k not in COUNT_KEYS and len({it.get(k) for it in items}) > 1]
    if len(keys) > 1 and "config" in keys:  # the config differs because a condition shown does: say that only
        keys.remove("config")
    labels = [method + (f" ({one_line({k: it.get(k, '–') for k in keys})})" if keys else "")
              for method, it in zip(methods, items, strict=True)]
    return [f"{label} [{name}]" if labels.count(label) > 1 else label
            for label, name in zip(labels, names, strict=True)]


def wrapped(text: str, width_in: float) -> str:
    """`text` broken into lines that fit a figure `width_in` inches wide (existing line breaks kept)."""
    width = max(40, int(width_in * CHARS_PER_INCH))
    return "\n".join(textwrap.fill(line, width) for line in text.split("\n"))
