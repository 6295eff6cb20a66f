"""``summary.json``: every quantity's key carries its unit, and one writer for every command.

A summary is built by its kind with the names of the code (``min_clearance``, ``time``,
``max_abs_alpha``); :func:`suffixed` gives each dimensional quantity its unit as a key suffix
(``min_clearance_m``, ``time_s``, ``max_abs_alpha_rad``), from :data:`KEY_UNITS` for the
summaries' own keys and from the fields' declared units (:func:`switchpot.fields.field`) for a
dumped dataclass (:func:`fields_of`). Suffixes are SI, written as in :data:`SUFFIXES`
(``m``, ``s``, ``rad``, ``m_per_s``, ``Nm``...). A quantity without a unit (a count, a ratio, a
flag) keeps its name; a vector of mixed units (a state) keeps its name and gets a sibling
``<name>_units`` list. :func:`write_summary` writes the suffixed summary atomically and returns
it, so the summary a function returns is the file, key for key.

:func:`unlabelled` lists the numbers whose unit a reader could not tell from the file: every
summary the test suite writes is checked (``SWITCHPOT_STRICT_UNITS=1``), so a new key without a
declared unit fails the tests rather than reaching a user's file.

On the ground floor: it imports only :mod:`switchpot.fields`, :mod:`switchpot.outputs` and the
error base.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from switchpot.errors import SwitchpotError
from switchpot.fields import constraint_of
from switchpot.outputs import write_atomically

__all__ = [
    "DIMENSIONLESS",
    "KEY_UNITS",
    "SUFFIXES",
    "UnlabelledQuantityError",
    "fields_of",
    "key_for",
    "labelled",
    "overrides_of",
    "summary_bytes",
    "suffix_of",
    "suffixed",
    "unlabelled",
    "write_summary",
]

#: Unit -> key suffix (the part after the last ``_``). ``"N m / N"`` is a length.
SUFFIXES: Mapping[str, str] = {
    "m": "m", "cm": "cm", "mm": "mm", "s": "s", "ms": "ms", "us": "us", "sim s": "s",
    "rad": "rad", "deg": "deg", "kg": "kg", "kg m^2": "kg_m2", "J": "J", "N": "N", "N m": "Nm",
    "(N m)^2": "N2m2", "N m / N": "m", "m/s": "m_per_s", "rad/s": "rad_per_s",
    "m/s^2": "m_per_s2", "m s^-2": "m_per_s2", "1/s": "per_s", "1/s^2": "per_s2",
    "1/m": "per_m", "1/rad": "per_rad", "m/rad": "m_per_rad", "m^2/rad^2": "m2_per_rad2",
    "m s / rad^2": "m_s_per_rad2", "m s^3 / rad^2": "m_s3_per_rad2", "N/(m/s)": "Ns_per_m",
    "m N^-1/2": "m_per_sqrtN", "J/m^2": "J_per_m2", "Hz": "Hz", "m^2/s": "m2_per_s",
    "rad^2/s": "rad2_per_s",
}  # fmt: skip

_SUFFIX_RE = re.compile(
    "_(" + "|".join(sorted({re.escape(s) for s in SUFFIXES.values()}, key=len, reverse=True))
    + ")$"
)

#: Keys whose numbers have no unit: counts, indices, seeds, ratios and normalised values,
#: costs and potentials of normalised problems. (A key ending in ``ratio``/``fraction`` or
#: starting ``normalised_`` is dimensionless too.)
DIMENSIONLESS: frozenset[str] = frozenset({
    # counts and indices
    "switches", "iterations", "bubbles", "plan_bubbles", "planner_bubbles", "corridor_bubbles",
    "unsafe_bubbles", "auxiliary", "check_points", "plans", "accepted_plans", "failed_plans",
    "events", "index", "jobs", "finished", "ran_now", "resumed", "ok", "no_path",
    "certificate_holds", "clipped_setpoints", "guard_stops", "sensed_points", "samples", "N",
    "rays", "directions", "radial_steps", "plant_steps", "hlc_iterations", "llc_iterations",
    "robot", "seed", "setpoint_delay", "decisions",
    # ratios, factors and normalised quantities
    "real_time_factor", "Tc_over_Tp_max", "eps", "eps_appendix_b", "kp_fraction",
    "perturbation", "tracking_plant_perturbation", "bound_margin", "cost", "max_violation",
    "lagrange_max_error", "sinc_max_error", "max_input_norm_nodes", "lambda_u", "delta_sq",
    "eps_f", "enclose", "containment_margin", "beta_h", "delta_offset",
    # Lyapunov functions and potentials, relative or normalised: increases relative to V,
    # levels V / Kp, the kinematic unicycle's V = U_Sigma; the helicopter's scaled residual
    "max_lyapunov_increase", "lyapunov_tolerance", "max_potential_increase",
    "potential_tolerance", "max_lyapunov_level", "max_reset_increase", "max_hlc_residual",
    # App. B's room: the largest of the period ratios (covered iff <= 1)
    "coverage", "separation_required",
    # the helicopter's path potential W is normalised (W = 1 on the bubble's rim)
    "W_path_start", "W_path_end", "W_path_at_switches", "max_rho",
})

#: The units of the summaries' own keys (not dumped from a dataclass), by name, or by
#: ``"parent.name"`` where the same name means different things. A tuple is the units of a
#: vector's entries; a unit not in :data:`SUFFIXES` (a vector of mixed units) is written beside
#: the key as ``<name>_units``.
KEY_UNITS: Mapping[str, str | tuple[str, ...]] = {
    # lengths [m]
    "min_clearance": "m", "final_position_error": "m", "robot_radius": "m",
    "min_robot_distance": "m", "min_unknown_clearance": "m", "max_localisation_error": "m",
    "radius": "m", "range": "m", "max_abs_xo_error": "m",
    "max_abs_yo_error": "m", "max_abs_xo_error_first80": "m", "max_abs_yo_error_first80": "m",
    "end_point": "m", "goal": "m", "position": "m", "distance": "m", "min_distance": "m",
    "final_distance": "m", "centres": "m", "radii": "m",
    # angles [rad]
    "final_heading_error": "rad", "max_heading_measurement_error": "rad", "final_theta": "rad",
    "max_abs_alpha": "rad", "max_abs_alpha_dense": "rad", "max_abs_alpha_error": "rad",
    "max_abs_theta_error": "rad", "max_abs_alpha_error_first80": "rad",
    "max_abs_theta_error_first80": "rad", "heading": "rad",
    # times [s]
    "time": "s", "t_start": "s", "t_compute": "s", "delay": "s", "dt": "s",
    # speeds
    "max_abs_v": "m/s", "max_abs_v_error": "m/s", "max_abs_v_error_first80": "m/s",
    "final_speed": "m/s", "speed": "m/s", "v_max": "m/s", "w_max": "rad/s",
    # rates of the two-time-scale check [1/s]
    "rate": "1/s", "fastest": "1/s", "lambda_f_appendix_b": "1/s",
    "lambda_s_appendix_b": "1/s",
    # a penetration into an obstacle (the other violations are relative excesses)
    "violations.clearance": "m", "violations.goal": "m", "violations.goal_heading": "rad",
    # poses
    "end_pose": ("m", "m", "rad"), "plan.start": ("m", "m", "rad"),
    "closest_plan.start": ("m", "m", "rad"),
    "end_errors.others": "",
    # the time-scale check's value and limit are eps (a ratio of rates)
    "time_scales.value": "", "time_scales.limit": "",
}  # fmt: skip


class UnlabelledQuantityError(SwitchpotError, ValueError):
    """A summary holds a number whose unit no key, declaration or sibling tells."""


def suffix_of(unit: str) -> str | None:
    """The key suffix of ``unit`` (``"m/s"`` -> ``"m_per_s"``), ``""`` for no unit, ``None``
    for a unit that has no suffix (written beside the key instead)."""
    if unit in ("", "1", "-"):
        return ""
    return SUFFIXES.get(unit)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_numeric(value: Any) -> bool:
    """A number, or a (nested) list of numbers."""
    if isinstance(value, list | tuple):
        return bool(value) and all(_is_numeric(v) for v in value)
    return _is_number(value)


def _dimensionless(name: str) -> bool:
    return (
        name in DIMENSIONLESS
        or name.endswith(("ratio", "fraction", "_ratio_max"))
        or name.startswith("normalised_")
    )


def _unit_of_key(parent: str, name: str) -> str | tuple[str, ...] | None:
    for key in (f"{parent}.{name}", name):
        if key in KEY_UNITS:
            return KEY_UNITS[key]
    return None


def _renamed(name: str, unit: str | tuple[str, ...] | None) -> tuple[str, Any]:
    """``(new name, units to write beside it or None)``."""
    if unit is None or _SUFFIX_RE.search(name):
        return name, None
    if isinstance(unit, tuple):
        suffixes = {suffix_of(u) for u in unit}
        if len(suffixes) == 1 and None not in suffixes:
            suffix = suffixes.pop()
            return (f"{name}_{suffix}" if suffix else name), None
        return name, list(unit)
    suffix = suffix_of(unit)
    if suffix is None:
        return name, unit
    return (f"{name}_{suffix}" if suffix else name), None


def key_for(name: str, parent: str = "") -> str:
    """The key of the number ``name`` (under ``parent``) in a summary: ``"min_clearance"`` ->
    ``"min_clearance_m"`` (:data:`KEY_UNITS`); a dimensionless or already suffixed name as is."""
    return _renamed(name, _unit_of_key(parent, name))[0]


def suffixed(summary: Mapping[str, Any], *, parent: str = "") -> dict[str, Any]:
    """``summary`` with every dimensional quantity's unit appended to its key.

    Parameters
    ----------
    summary : mapping
        A JSON-able summary (nested dicts and lists).
    parent : str
        The key ``summary`` sits under (for :data:`KEY_UNITS`' ``"parent.name"`` entries).

    Returns
    -------
    dict
        A new summary: keys of numbers renamed by :data:`KEY_UNITS` (a key that already ends in
        a unit suffix, or whose parent's does, is kept); a vector of mixed units gets a sibling
        ``<name>_units``. Nested dicts (and dicts in lists) are renamed too.
    """
    out: dict[str, Any] = {}
    for name, value in summary.items():
        if isinstance(value, Mapping):
            unit = _unit_of_key(parent, name)
            if _SUFFIX_RE.search(name):  # the key's unit covers its entries
                out[name] = dict(value)
            elif isinstance(unit, str) and unit and all(map(_is_numeric, value.values())):
                out[_renamed(name, unit)[0]] = dict(value)
            else:
                out[name] = suffixed(value, parent=name)
            continue
        if isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            out[name] = [suffixed(v, parent=name) for v in value]
            continue
        if not _is_numeric(value):
            out[name] = value
            continue
        if f"{name}_units" in summary:  # its units are written beside it
            out[name] = value
            continue
        key, beside = _renamed(name, _unit_of_key(parent, name))
        out[key] = value
        if beside is not None:
            out[f"{name}_units"] = beside
    return out


def _field_entry(name: str, value: Any, f: dataclasses.Field | None) -> dict[str, Any]:
    """The summary entries of one field's value: its key suffixed by the field's declared unit
    (else by :data:`KEY_UNITS`), plus ``<name>_units`` for a unit without a suffix or a name
    that only looks suffixed."""
    value = _plain(value)
    if not _is_numeric(value):
        return {name: value}
    constraint = constraint_of(f) if f is not None else None
    unit = constraint.unit if constraint is not None and constraint.unit else None
    if unit is None:
        unit = _unit_of_key("", name)
    looks = _SUFFIX_RE.search(name)
    if looks and (unit is None or suffix_of(unit) != looks.group(1)):
        # a symbol that ends like a unit (eps_s: the slow scale's weight, not seconds)
        return {name: value, f"{name}_units": unit or "1"}
    key, beside = _renamed(name, unit)
    return {key: value} if beside is None else {key: value, f"{name}_units": beside}


def fields_of(obj: Any) -> dict[str, Any]:
    """A dataclass instance as a summary table, each key suffixed by its field's declared unit.

    A nested dataclass becomes a nested table; a field whose unit has no suffix (``"m/s,
    rad/s"``) is written with a sibling ``<name>_units``; a field without a declared unit
    keeps its name (:func:`unlabelled` reports it unless it is dimensionless).
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out[f.name] = fields_of(value)
        else:
            out.update(_field_entry(f.name, value, f))
    return out


def overrides_of(cls: type, values: Mapping[str, Any]) -> dict[str, Any]:
    """Some fields of the dataclass ``cls`` (``{"Iyy": 1.914}``, a plant's parameters that differ
    from the model) as a summary table, suffixed by the fields' declared units
    (``{"Iyy_kg_m2": 1.914}``)."""
    declared = {f.name: f for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    for name, value in values.items():
        out.update(_field_entry(name, value, declared.get(name)))
    return out


def _plain(value: Any) -> Any:
    """Tuples, mappings and NumPy values as JSON-able lists, dicts and floats."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def unlabelled(summary: Mapping[str, Any], path: str = "", *, parent: str = "") -> list[str]:
    """The dotted paths of the numbers in ``summary`` whose unit a reader cannot tell.

    A number is labelled when its key (or an enclosing key) ends in a unit suffix, when its key
    is dimensionless (:data:`DIMENSIONLESS`, ``*ratio``, ``normalised_*``), when a sibling
    ``<key>_units`` or ``unit`` names it (the certificates' ``checks``), or when it sits under a
    table of labels (``mode_start_times_s``).
    """
    found: list[str] = []
    # a check's table: its ``unit`` is that of its value and limit
    checked = {"value", "limit", "at_nodes"} if "unit" in summary else set()
    for name, value in summary.items():
        where = f"{path}.{name}" if path else str(name)
        if _SUFFIX_RE.search(str(name)):
            continue
        if isinstance(value, Mapping):
            found += unlabelled(value, where, parent=str(name))
        elif isinstance(value, list) and value and all(isinstance(v, Mapping) for v in value):
            for i, item in enumerate(value):
                found += unlabelled(item, f"{where}[{i}]", parent=str(name))
        elif _is_numeric(value) and not (
            _dimensionless(str(name))
            or name in checked
            or f"{name}_units" in summary
            or _unit_of_key(parent, str(name)) == ""
            or (parent == "violations" and _unit_of_key(parent, str(name)) is None)
        ):
            found.append(where)
    return found


def labelled(summary: Mapping[str, Any]) -> dict[str, Any]:
    """``summary`` as ``summary.json`` holds it: :func:`suffixed`, and with
    ``SWITCHPOT_STRICT_UNITS=1`` (the test suite) refused while a number's unit cannot be told.

    Raises
    ------
    UnlabelledQuantityError
        Strict only: the message lists the keys (:func:`unlabelled`) to declare in
        :data:`KEY_UNITS` or :data:`DIMENSIONLESS`.
    """
    out = suffixed(summary)
    if os.environ.get("SWITCHPOT_STRICT_UNITS") == "1":
        missing = unlabelled(out)
        if missing:
            raise UnlabelledQuantityError(
                f"summary keys without a unit: {', '.join(missing)}; declare them in "
                "switchpot.summary.KEY_UNITS (or DIMENSIONLESS)."
            )
    return out


def summary_bytes(summary: Mapping[str, Any]) -> bytes:
    """The JSON text of a :func:`labelled` summary (NumPy and other values as strings)."""
    return json.dumps(summary, indent=2, default=str).encode()


def write_summary(folder: str | os.PathLike, summary: Mapping[str, Any]) -> dict[str, Any]:
    """Write ``folder/summary.json`` (atomically) as :func:`labelled`, and return it.

    Parameters
    ----------
    folder : path
        The run's output folder (exists).
    summary : mapping
        The summary as its kind built it.

    Returns
    -------
    dict
        The summary as written: what the command returns and prints under ``--json``.
    """
    out = labelled(summary)
    write_atomically(Path(folder) / "summary.json", summary_bytes(out))
    return out
