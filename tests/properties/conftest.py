"""Outcome tallies of the property and fault suites, printed in pytest's terminal summary (so CI
logs show how many random scenes were planned, reached, stalled..., not only that they passed)."""

from __future__ import annotations

from collections.abc import Mapping

#: title -> {outcome: count or number}, filled by the tests in the order they run.
TALLIES: dict[str, dict[str, object]] = {}


def record(title: str, counts: Mapping[str, object]) -> None:
    """Keep ``counts`` under ``title`` for the terminal summary (replacing an earlier entry).

    Parameters
    ----------
    title : str
        What was counted, e.g. ``"random scenes: planner"``.
    counts : mapping of str to object
        Outcome -> count (or any short printable value).
    """
    TALLIES[title] = dict(counts)


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    if not TALLIES:
        return
    terminalreporter.section("switchpot property / fault tallies")
    for title, counts in TALLIES.items():
        if any(isinstance(v, str) for v in counts.values()):  # one line per entry
            terminalreporter.write_line(f"{title}:")
            for k, v in counts.items():
                terminalreporter.write_line(f"  {k}: {v}")
        else:
            body = ", ".join(f"{k}: {v}" for k, v in counts.items())
            terminalreporter.write_line(f"{title}: {body}")
