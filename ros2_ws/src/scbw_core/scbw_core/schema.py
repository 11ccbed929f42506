"""The parameter schema: every key of params/scbw.toml with its type, shape, range and unit.

The data lives in the TOML files; this module only says what a valid value is, so that
a wrong file stops with a message naming the file, the key and what was expected.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence


class ParamError(ValueError):
    """A parameter or scenario file is not valid. The message names file, key and expectation."""


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


@dataclass(frozen=True)
class Spec:
    """One parameter: a number, a vector of n numbers, a matrix, a string or a bool."""

    kind: str                      # "float", "int", "bool", "str", "vector", "matrix"
    unit: str = ""
    lo: float | None = None        # inclusive bounds
    hi: float | None = None
    lo_open: bool = False          # True: lo itself is not allowed
    shape: tuple[int, ...] = ()    # vector: (n,), matrix: (rows, cols)
    choices: tuple[str, ...] = ()

    def expectation(self) -> str:
        rng = self._range_text()
        unit = f" [{self.unit}]" if self.unit else ""
        if self.kind == "float":
            return f"a number{rng}{unit}"
        if self.kind == "int":
            return f"an integer{rng}"
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "one of " + ", ".join(f'"{c}"' for c in self.choices)
        if self.kind == "vector":
            return f"a list of {self.shape[0]} numbers{rng}{unit}"
        return f"a {self.shape[0]} x {self.shape[1]} list of lists of numbers{rng}{unit}"

    def _range_text(self) -> str:
        parts = []
        if self.lo is not None:
            parts.append(("> " if self.lo_open else ">= ") + f"{self.lo:g}")
        if self.hi is not None:
            parts.append(f"<= {self.hi:g}")
        return (" " + " and ".join(parts)) if parts else ""

    def _number_ok(self, x: Any) -> bool:
        if not _is_number(x) or not math.isfinite(x):
            return False
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            return False
        if self.hi is not None and x > self.hi:
            return False
        return True

    def check(self, value: Any) -> Any:
        """Return the value in canonical Python form, or raise ValueError(expectation)."""
        bad = ValueError(self.expectation())
        if self.kind == "float":
            if not self._number_ok(value):
                raise bad
            return float(value)
        if self.kind == "int":
            if not isinstance(value, int) or isinstance(value, bool) or not self._number_ok(value):
                raise bad
            return int(value)
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise bad
            return value
        if self.kind == "str":
            if value not in self.choices:
                raise bad
            return value
        if self.kind == "vector":
            if (not isinstance(value, list) or len(value) != self.shape[0]
                    or not all(self._number_ok(v) for v in value)):
                raise bad
            return [float(v) for v in value]
        rows, cols = self.shape
        if (not isinstance(value, list) or len(value) != rows
                or not all(isinstance(r, list) and len(r) == cols and all(self._number_ok(v) for v in r)
                           for r in value)):
            raise bad
        return [[float(v) for v in r] for r in value]


def num(unit: str = "", lo: float | None = None, hi: float | None = None, lo_open: bool = False) -> Spec:
    return Spec("float", unit, lo, hi, lo_open)


def pos(unit: str = "") -> Spec:
    """A number > 0."""
    return Spec("float", unit, 0.0, None, True)


def vec(n: int, unit: str = "", lo: float | None = None, hi: float | None = None) -> Spec:
    return Spec("vector", unit, lo, hi, shape=(n,))


def mat(rows: int, cols: int, unit: str = "", lo: float | None = None, hi: float | None = None) -> Spec:
    return Spec("matrix", unit, lo, hi, shape=(rows, cols))


def choice(*options: str) -> Spec:
    return Spec("str", choices=tuple(options))


FLAG = Spec("bool")

# Section -> key -> Spec. Mirrors params/scbw.toml.
SCHEMA: dict[str, dict[str, Spec]] = {
    "anthropometry": {
        "h_t": pos("m"),
        "m_t": pos("kg"),
        "mass_fraction": vec(4, "", 0.0, 1.0),
        "inertia_fraction": vec(4, "", 0.0, 1.0),
        "length_fraction": vec(3, "", 0.0, 1.0),
        "com_from_lower_end_fraction": vec(3, "", 0.0, 1.0),
        "foot_height_fraction": num("", 0.0, 1.0, True),
        "foot_length_fraction": num("", 0.0, 1.0, True),
        "foot_com_height_fraction": num("", 0.0, 1.0),
        "foot_com_from_heel_fraction": num("", 0.0, 1.0),
        "ankle_from_heel_fraction": num("", 0.0, 1.0),
    },
    "muscles": {
        "l_eq": vec(9, "m", 0.0, 2.0),
        "PCA": vec(9, "cm^2", 0.0, 500.0),
        "A_T_ankle": vec(9, "m", -0.5, 0.5),
        "A_T_knee": vec(9, "m", -0.5, 0.5),
        "A_T_hip": vec(9, "m", -0.5, 0.5),
        "rho": pos("rad/s"),
        "alpha": num("", 0.0),
        "beta": num("", 0.0),
        "gamma": num("", 0.0),
        "K_ACT_over_K_p": num("", 0.0),
        "B_ACT_over_B_p": num("", 0.0),
        "B_p_over_K_p": num("s", 0.0),
        "ankle_stiffness": pos("Nm/rad"),
        "act_length": vec(9, "m", 0.0, 5.0),
        "Theta_eq": vec(3, "rad", -3.2, 3.2),
        "slack_viscosity": FLAG,
    },
    "knee_lock": {
        "theta_min": num("rad", -3.2, 0.0),
        "theta_max": num("rad", -3.2, 3.2),
        "K_k": num("Nm/rad", 0.0),
        "B_k": num("Nm s/rad", 0.0),
    },
    "ankle_limit": {
        "enabled": FLAG,
        "theta_min": num("rad", -3.2, 0.0),
        "theta_max": num("rad", 0.0, 3.2),
        "K": num("Nm/rad", 0.0),
        "B": num("Nm s/rad", 0.0),
    },
    "ball": {
        "enabled": FLAG,
        "x": num("m", -1e4, 1e4),
        "diameter": pos("m"),
        "force": vec(2, "N", -1e4, 1e4),
        "duration": num("s", 0.0, 1.0),
    },
    "ground": {
        "K_gy": pos("N/m"),
        "B_gy": num("N s/m", 0.0),
        "K_gx": pos("N/m"),
        "B_gx": num("N s/m", 0.0),
        "mu_k": num("", 0.0),
        "mu_s": num("", 0.0),
        "profile": choice("flat", "obstacle"),
        "obstacle": vec(3, "m", -1e4, 1e4),
    },
    "delays": {
        "T_pr": vec(3, "s", 0.0, 1.0),
        "T_sp": vec(3, "s", 0.0, 1.0),
        "T_spr": vec(3, "s", 0.0, 1.0),
        "T_ves": num("s", 0.0, 1.0),
        "T_Rt": num("s", 0.0, 1.0),
        "muscle_joint": vec(9, "", 0.0, 2.0),
    },
    "pattern_generator": {
        "f_PG": num("Hz", 0.0, 10.0, True),
        "m_PG": num("", 0.0),
        "phi": vec(4, "cycles", -10.0, 10.0),
        "h_arccos_over_pi": vec(4, "", 0.0, 1.0),
        "leading_leg_phase": num("cycles", -1.0, 2.0),
        "reset_on_contact": FLAG,
        "reset_phase": num("cycles", -1.0, 2.0),
        "W_PG": mat(5, 9, "", -10.0, 10.0),
    },
    "reflex": {
        "theta_th": vec(3, "rad", -3.2, 3.2),
        "exceed_sign": vec(3, "", -1.0, 1.0),
        "W_reflex_rho": num("", 0.0),
        "W_reflex": mat(3, 9, "", -10.0, 10.0),
    },
    "cerebrocerebellum": {
        "i_a": num("", 0.0),
        "i_r": num("1/s", 0.0),
        "f": num("", 0.0),
        "g_b": num("s", 0.0),
        "g_k": num("", 0.0),
        "u_ref": num("m", -1.0, 1.0),
        "p": vec(3, "m/rad", -5.0, 5.0),
        "W_C": vec(9, "", -100.0, 100.0),
        "output_scale": num("", 0.0, 1e4),
        "foot_placement_gain": num("", -100.0, 100.0),
        "W_foot_placement": vec(9, "", -10.0, 10.0),
        "trailing_gain": num("", 0.0, 1.0),
        "ankle_angle": choice("joint", "shank"),
        "channels": choice("per_leg", "stance_leg"),
    },
    "vestibulospinal": {
        "k_p": num("", 0.0),
        "b_p": num("s", 0.0),
        "theta_tr_ref": num("rad", -1.6, 1.6),
        "W_ves": vec(9, "", -10.0, 10.0),
        "legs": choice("both", "stance", "leading"),
        "output_scale": num("", 0.0, 1e4),
    },
    "motoneuron": {
        "rectify": FLAG,
        "u_max": pos(""),
    },
    "initial_state": {
        "theta_right": vec(3, "rad", -3.2, 3.2),
        "theta_left": vec(3, "rad", -3.2, 3.2),
        "theta_dot_right_sign": vec(3, "", -1.0, 1.0),
        "theta_dot_left_sign": vec(3, "", -1.0, 1.0),
        "stance_leg": choice("right", "left"),
    },
    "simulation": {
        "dt": num("s", 1e-5, 0.01),
        "gravity": num("m/s^2", 0.0, 100.0),
        "fall_height": num("m", 0.0, 3.0),
    },
}


def close_matches(word: str, candidates: Sequence[str]) -> str:
    """' (did you mean 'X'?)' for the candidate closest to word, ignoring case, or ''."""
    import difflib
    lower = {c.lower(): c for c in candidates}
    m = difflib.get_close_matches(word.lower(), list(lower), n=1, cutoff=0.6)
    return f" (did you mean '{lower[m[0]]}'?)" if m else ""
