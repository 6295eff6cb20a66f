"""One certificate protocol for every vehicle and for NMPC plans.

A certificate is a list of named checks, each with the value measured on the run, its limit and
its verdict; it *holds* when every check holds. In Python a certificate is any object with
``checks`` (a sequence of :class:`Check`), ``holds`` and ``as_dict()`` (:class:`Certificate`, a
structural protocol); in a run's ``summary.json`` it is a table with ``holds``, ``violations``
(the names of the checks that failed) and ``checks`` (one table per check: ``name``, ``value``,
``limit``, ``holds``, ``unit``, ``meaning``), beside the vehicle's own measured quantities.

:mod:`switchpot.nmpc` never imports this module: its plan certificate
(:func:`switchpot.nmpc.jobs.plan_certificate`) writes the same table, so :func:`verdict` and the
command line read it like the others. The command line's verdict (exit code 3) and its printed
checks come from here, not from guessing at key names.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from typing import Any, Protocol

from switchpot.errors import CertificateMissingError

__all__ = [
    "Certificate",
    "Check",
    "as_table",
    "certificates_in",
    "describe",
    "verdict",
]


@dataclasses.dataclass(frozen=True)
class Check:
    """One named check of a certificate.

    Attributes
    ----------
    name : str
        Short, stable (``torque``, ``clearance``, ``goal``...): the sweep's and the summary's key.
    value : float, bool or None
        What the run measured (``None`` when the run did not measure it, e.g. no path).
    limit : float or None
        The bound it is held against (``None`` for a yes/no check).
    holds : bool
        The verdict.
    unit : str
        Of ``value`` and ``limit`` (``""``: a ratio or a flag).
    meaning : str
        What holding means, in words (``"value <= limit"``, ``"the robot never left its
        bubble"``).
    """

    name: str
    value: float | bool | None
    limit: float | None
    holds: bool
    unit: str = ""
    meaning: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-able: every field; a non-finite value becomes ``None``."""
        value = self.value
        if isinstance(value, float) and not math.isfinite(value):
            value = None
        return {
            "name": self.name,
            "value": value,
            "limit": self.limit,
            "holds": bool(self.holds),
            "unit": self.unit,
            "meaning": self.meaning,
        }


class Certificate(Protocol):
    """What every certificate offers (a structural protocol: no base class to inherit)."""

    @property
    def checks(self) -> Sequence[Check]: ...

    @property
    def holds(self) -> bool: ...

    def as_dict(self) -> dict[str, Any]: ...


def as_table(checks: Iterable[Check], **measured: Any) -> dict[str, Any]:
    """A certificate's JSON table from its checks: ``holds``, ``violations``, ``checks``, then
    the vehicle's own measured quantities ``measured`` (which must not use those three keys).
    """
    checks = tuple(checks)
    clash = {"holds", "violations", "checks"} & set(measured)
    if clash:
        raise ValueError(f"measured quantities may not be named {sorted(clash)}")
    return {
        **measured,
        "holds": all(c.holds for c in checks),
        "violations": [c.name for c in checks if not c.holds],
        "checks": [c.as_dict() for c in checks],
    }


def certificates_in(summary: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """Every certificate table of a run's summary, with where it was found.

    Looks at the top-level ``certificate``, each ``robots[i]["certificate"]`` (a run of several
    robots) and each ``runs[label]["certificate"]`` (a built-in made of several runs).

    Returns
    -------
    list of (str, dict)
        ``(label, table)``; ``label`` is ``""`` for the top level, the robot's name or the
        run's label otherwise.
    """
    found = []
    if isinstance(summary.get("certificate"), dict):
        found.append(("", summary["certificate"]))
    for i, robot in enumerate(summary.get("robots", [])):
        if isinstance(robot, dict) and isinstance(robot.get("certificate"), dict):
            found.append((str(robot.get("name", f"robot {i + 1}")), robot["certificate"]))
    for label, run in (summary.get("runs") or {}).items():
        if isinstance(run, dict) and isinstance(run.get("certificate"), dict):
            found.append((str(label), run["certificate"]))
    return found


def verdict(summary: dict[str, Any]) -> bool:
    """Whether every certificate in ``summary`` holds.

    Raises
    ------
    CertificateMissingError
        The summary holds no certificate, or one without ``holds``: a runner that forgot to
        certify its run must not pass for one whose bounds held.
    """
    found = certificates_in(summary)
    if not found:
        raise CertificateMissingError(
            "the run's summary has no certificate: nothing says whether its bounds held "
            "(a bug in its runner: please report it)."
        )
    for label, table in found:
        if "holds" not in table:
            raise CertificateMissingError(
                f"the certificate of {label or 'the run'} has no `holds`: nothing says whether "
                "its bounds held (a bug in its runner: please report it)."
            )
    return all(bool(table["holds"]) for _, table in found)


def describe(check: dict[str, Any]) -> str:
    """One line for a check's table: ``torque 0.153 <= 1 ok`` / ``... FAILED``."""
    value, limit, unit = check.get("value"), check.get("limit"), check.get("unit") or ""
    shown = _number(value)
    if limit is not None:
        shown += f" (limit {_number(limit)}{' ' + unit if unit else ''})"
    elif unit and value is not None and not isinstance(value, bool):
        shown += f" {unit}"
    return f"{check['name']}: {shown} {'ok' if check.get('holds') else 'FAILED'}"


def _number(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
