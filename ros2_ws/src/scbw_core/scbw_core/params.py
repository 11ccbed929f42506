"""Load and validate parameter files (params/scbw.toml) and scenario files (scenarios/*.toml).

A scenario is a small TOML file:

    name = "normal_walking"
    description = "..."
    base = "../params/scbw.toml"      # optional; this is the default
    extends = "normal_walking"        # optional, instead of base: on top of another scenario's values
                                      # (a name, or a .toml file next to this one; its [free] table and
                                      # duration_s are kept unless this file gives its own)
    duration_s = 30.0                 # optional default run length

    [pattern_generator]               # any section of the base file: overrides, key by key
    f_PG = 1.3

    [free]                            # optional: parameters an optimiser may change
    "muscles.act_length[*]" = [0.02, 0.3]   # [*]: all entries tied to one value
    "muscles.Theta_eq[1]" = [-0.3, 0.1]

Every value is checked against scbw_core.schema; any problem raises ParamError with the
file, the key and what was expected.
"""
from __future__ import annotations

import copy
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .schema import SCHEMA, ParamError, Spec, close_matches, num

PROJECT_ROOT = Path(__file__).resolve().parents[4]
PARAMS_FILE = PROJECT_ROOT / "params" / "scbw.toml"
SCENARIO_DIR = PROJECT_ROOT / "scenarios"

# Keys of a scenario file that are not parameter sections.
SCENARIO_KEYS: dict[str, Spec] = {
    "duration_s": num("s", 0.0, 1e6, True),
}
SCENARIO_TEXT_KEYS = ("name", "description", "base", "extends")


class Section:
    """Read-only attribute access to one validated section; vectors are numpy arrays."""

    def __init__(self, name: str, values: Mapping[str, Any]):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", MappingProxyType(dict(values)))

    def __getattr__(self, key: str) -> Any:
        try:
            v = self._values[key]
        except KeyError:
            raise AttributeError(f"parameter section [{self._name}] has no key '{key}'") from None
        if isinstance(v, list):
            arr = np.array(v, dtype=float)
            arr.setflags(write=False)
            return arr
        return v

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("parameters are read-only; use Params.with_values()")

    def as_dict(self) -> dict[str, Any]:
        return copy.deepcopy(dict(self._values))


@dataclass(frozen=True)
class Params:
    """A complete, validated parameter set (one scenario on top of the base file)."""

    values: Mapping[str, Mapping[str, Any]]
    scenario_name: str = "custom"
    description: str = ""
    duration_s: float | None = None
    source_files: tuple[str, ...] = ()
    free: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __getattr__(self, section: str) -> Section:
        if section.startswith("__") or section not in SCHEMA:
            raise AttributeError(section)
        return Section(section, self.values[section])

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return copy.deepcopy({s: dict(v) for s, v in self.values.items()})

    def with_values(self, changes: Mapping[str, Any], origin: str = "override") -> "Params":
        """A copy with "section.key", "section.key[i]" (or [i][j]) or "section.key[*]" (every
        entry of a vector, tied) set; validated."""
        new = self.as_dict()
        for path, value in changes.items():
            tied = _TIED_RE.match(path)
            if tied:
                section, key = tied.group(1), tied.group(2)
                parse_path(f"{section}.{key}", origin)
                spec = SCHEMA[section][key]
                if len(spec.shape) != 1:
                    raise ParamError(f"{origin}: '{path}': [*] ties the entries of a vector; "
                                     f"{section}.{key} is {spec.expectation()}")
                new[section][key] = check_value(spec, [value] * spec.shape[0], origin, f"{section}.{key}")
                continue
            section, key, index = parse_path(path, origin)
            if index:
                target = new[section][key]
                for i in index[:-1]:
                    target = target[i]
                try:
                    target[index[-1]] = value
                except (IndexError, TypeError):
                    raise ParamError(f"{origin}: key '{path}': index out of range") from None
                value = new[section][key]
            new[section][key] = check_value(SCHEMA[section][key], value, origin, f"{section}.{key}")
        check_consistency(new, origin)
        return Params(new, self.scenario_name, self.description, self.duration_s,
                      self.source_files, dict(self.free))


_PATH_RE = re.compile(r"^([A-Za-z_]\w*)\.([A-Za-z_]\w*)((?:\[\d+\])*)$")
_TIED_RE = re.compile(r"^([A-Za-z_]\w*)\.([A-Za-z_]\w*)\[\*\]$")


def parse_path(path: str, origin: str) -> tuple[str, str, tuple[int, ...]]:
    """'section.key[i][j]' -> (section, key, (i, j)), checked against the schema."""
    m = _PATH_RE.match(path)
    if not m:
        raise ParamError(f"{origin}: '{path}' is not a parameter name of the form section.key or section.key[i]")
    section, key, idx = m.group(1), m.group(2), m.group(3)
    if section not in SCHEMA:
        raise ParamError(f"{origin}: unknown section '{section}' in '{path}'{close_matches(section, SCHEMA)}")
    if key not in SCHEMA[section]:
        raise ParamError(f"{origin}: unknown key '{section}.{key}'{close_matches(key, SCHEMA[section])}")
    index = tuple(int(i) for i in re.findall(r"\[(\d+)\]", idx))
    spec = SCHEMA[section][key]
    if len(index) > len(spec.shape):
        raise ParamError(f"{origin}: '{path}': {section}.{key} is {spec.expectation()}, it cannot be indexed so")
    for i, n in zip(index, spec.shape):
        if i >= n:
            raise ParamError(f"{origin}: '{path}': index {i} out of range (size {n})")
    return section, key, index


def check_value(spec: Spec, value: Any, origin: str, key: str) -> Any:
    try:
        return spec.check(value)
    except ValueError as exc:
        raise ParamError(f"{origin}: key '{key}': expected {exc}, got {value!r}") from None


def read_toml(path: Path) -> dict[str, Any]:
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ParamError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ParamError(f"{path}: is a directory, expected a TOML file") from None
    except UnicodeDecodeError:
        raise ParamError(f"{path}: not a text file (not UTF-8)") from None
    except OSError as exc:
        raise ParamError(f"{path}: cannot be read: {exc.strerror}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParamError(f"{path}: not valid TOML: {exc}") from None


def validate_sections(data: Mapping[str, Any], origin: str, require_all: bool) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for section, table in data.items():
        if section not in SCHEMA and not isinstance(table, dict):
            known = ", ".join((*SCENARIO_TEXT_KEYS, *SCENARIO_KEYS))
            raise ParamError(f"{origin}: unknown top-level key '{section}' (a scenario's are {known}; parameters go "
                             f"in their [section]){close_matches(section, SCHEMA)}")
        if section not in SCHEMA:
            raise ParamError(f"{origin}: unknown section [{section}]{close_matches(section, SCHEMA)}")
        if not isinstance(table, dict):
            raise ParamError(f"{origin}: '{section}' must be a table [{section}], got {table!r}")
        out[section] = {}
        for key, value in table.items():
            if key not in SCHEMA[section]:
                raise ParamError(f"{origin}: unknown key '{section}.{key}'{close_matches(key, SCHEMA[section])}")
            out[section][key] = check_value(SCHEMA[section][key], value, origin, f"{section}.{key}")
    if require_all:
        for section, specs in SCHEMA.items():
            for key, spec in specs.items():
                if key not in out.get(section, {}):
                    raise ParamError(f"{origin}: missing key '{section}.{key}': expected {spec.expectation()}")
    return out


def check_consistency(values: Mapping[str, Mapping[str, Any]], origin: str) -> None:
    """Relations between keys that a single key's range cannot express."""
    lock = values["knee_lock"]
    if not lock["theta_min"] < lock["theta_max"]:
        raise ParamError(f"{origin}: key 'knee_lock.theta_min': expected a number < knee_lock.theta_max "
                         f"({lock['theta_max']}), got {lock['theta_min']}")
    mj = values["delays"]["muscle_joint"]
    if any(v not in (0.0, 1.0, 2.0) for v in mj):
        raise ParamError(f"{origin}: key 'delays.muscle_joint': expected each entry 0 (ankle), 1 (knee) "
                         f"or 2 (hip), got {mj!r}")
    dt = values["simulation"]["dt"]
    d = values["delays"]
    for key in ("T_pr", "T_sp", "T_spr", "T_ves", "T_Rt"):
        for i, t in enumerate(np.atleast_1d(d[key])):
            steps = t / dt
            if abs(steps - round(steps)) > 1e-6:
                where = f"delays.{key}" + (f"[{i}]" if isinstance(d[key], list) else "")
                raise ParamError(f"{origin}: key '{where}': expected a whole multiple of simulation.dt = "
                                 f"{dt:g} s, got {t:g} s ({steps:.3f} steps)")
    for key in ("T_pr", "T_sp"):
        if min(d[key]) < dt:
            raise ParamError(f"{origin}: key 'delays.{key}': expected every entry >= simulation.dt = {dt:g} s "
                             f"(a feedback path needs a delay), got {d[key]!r}")
    if values["ball"]["enabled"] and values["ball"]["duration"] < values["simulation"]["dt"]:
        raise ParamError(f"{origin}: key 'ball.duration': expected at least simulation.dt = "
                         f"{values['simulation']['dt']:g} s, got {values['ball']['duration']:g}")
    g = values["ground"]
    if g["profile"] == "obstacle" and not (g["obstacle"][0] < g["obstacle"][1] and g["obstacle"][2] > 0.0):
        raise ParamError(f"{origin}: key 'ground.obstacle': expected [x_start, x_end, height] with x_start < x_end "
                         f"and height > 0 (m), got {g['obstacle']!r}")
    rho, m_PG = values["reflex"]["W_reflex_rho"], values["pattern_generator"]["m_PG"]
    if not rho > m_PG:
        raise ParamError(f"{origin}: key 'reflex.W_reflex_rho': expected a number > pattern_generator.m_PG "
                         f"({m_PG:g}; Eq. 15: 'a sufficiently large number (> m_PG)'), got {rho:g}")
    fr = values["anthropometry"]
    if fr["ankle_from_heel_fraction"] > fr["foot_length_fraction"]:
        raise ParamError(f"{origin}: key 'anthropometry.ankle_from_heel_fraction': expected a number <= "
                         f"foot_length_fraction ({fr['foot_length_fraction']}), got {fr['ankle_from_heel_fraction']}")


def load_params(path: str | Path = PARAMS_FILE) -> Params:
    """The complete base parameter file, every key required."""
    path = Path(path)
    values = validate_sections(read_toml(path), str(path), require_all=True)
    check_consistency(values, str(path))
    return Params(values, scenario_name=path.stem, source_files=(str(path),))


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario name (scenarios/<name>.toml) or a path to a scenario file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists() or "/" in name_or_path:
        if not candidate.exists():
            raise ParamError(f"{name_or_path}: no such scenario file")
        return candidate
    path = SCENARIO_DIR / f"{name_or_path}.toml"
    if not path.exists():
        known = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
        raise ParamError(f"unknown scenario '{name_or_path}'{close_matches(name_or_path, known)}; "
                         f"known scenarios: {', '.join(known)} (or give a path to a .toml file)")
    return path


def load_scenario(name_or_path: str, _chain: tuple = ()) -> Params:
    path = resolve_scenario(name_or_path)
    if path.resolve() in _chain:
        raise ParamError(f"{path}: 'extends' comes back to this file ({' -> '.join(str(p) for p in _chain)})")
    origin = str(path)
    data = read_toml(path)
    text = {}
    for key in SCENARIO_TEXT_KEYS:
        if key in data:
            if not isinstance(data[key], str):
                raise ParamError(f"{origin}: key '{key}': expected a string, got {data[key]!r}")
            text[key] = data.pop(key)
    duration = None
    if "duration_s" in data:
        duration = check_value(SCENARIO_KEYS["duration_s"], data.pop("duration_s"), origin, "duration_s")
    has_free = "free" in data
    free_raw = data.pop("free", {})
    if "extends" in text:
        if "base" in text:
            raise ParamError(f"{origin}: give 'base' or 'extends', not both (a scenario extended keeps its own base)")
        parent_name = text["extends"]
        # a file name (with .toml or a /) is read next to this file, like base; anything else names a scenario
        is_file = parent_name.endswith(".toml") or "/" in parent_name
        if is_file and not (path.parent / parent_name).exists():
            raise ParamError(f"{origin}: key 'extends': no scenario file {path.parent / parent_name}")
        try:
            parent = load_scenario(str(path.parent / parent_name) if is_file else parent_name,
                                   _chain + (path.resolve(),))
        except ParamError as exc:
            raise ParamError(f"{origin}: key 'extends': {exc}") from None
        base, sources = parent, tuple(parent.source_files)
        if duration is None:
            duration = parent.duration_s
    else:
        base_path = (path.parent / text["base"]).resolve() if "base" in text else PARAMS_FILE
        base, sources = load_params(base_path), (str(base_path),)
    overrides = validate_sections(data, origin, require_all=False)
    merged = base.as_dict()
    for section, table in overrides.items():
        merged[section].update(table)
    check_consistency(merged, origin)
    free = parse_free(free_raw, origin)
    if "extends" in text and not has_free:
        free = dict(base.free)                  # an extended scenario keeps its parent's [free] table unless it has one
    return Params(merged, scenario_name=text.get("name", path.stem), description=text.get("description", ""),
                  duration_s=duration, source_files=sources + (str(path),), free=free)


def parse_free(table: Any, origin: str) -> dict[str, tuple[float, float]]:
    if not isinstance(table, dict):
        raise ParamError(f"{origin}: 'free' must be a table [free] of \"section.key\" = [lo, hi]")
    out = {}
    for path, bounds in table.items():
        tied = _TIED_RE.match(path)
        section, key, index = parse_path(f"{tied.group(1)}.{tied.group(2)}" if tied else path, origin)
        spec = SCHEMA[section][key]
        if tied and len(spec.shape) == 1:
            index = (0,)
        if len(index) != len(spec.shape):
            raise ParamError(f"{origin}: free parameter '{path}' must name a single number "
                             f"({section}.{key} is {spec.expectation()}; add an index)")
        if (not isinstance(bounds, list) or len(bounds) != 2
                or not all(isinstance(b, (int, float)) and not isinstance(b, bool) and math.isfinite(b)
                           for b in bounds)
                or not bounds[0] < bounds[1]):
            raise ParamError(f"{origin}: free parameter '{path}': expected [lo, hi] with lo < hi, got {bounds!r}")
        out[path] = (float(bounds[0]), float(bounds[1]))
    return out
