"""One face for every simulation result: times, states, inputs and their names, monitors, wall
time, real-time factor, ``to_dict()``, array export and ``plot()``.

Each vehicle keeps its own result dataclass with the fields its chapter talks about
(:class:`~switchpot.vehicles.unicycle.NavigationResult` has ``t, x, tau``; the helicopter's
``HeliRun`` has ``t, X, U, monitors``...), and inherits :class:`SimulationResult`, which reads
those fields through four class variables and gives every result the same vocabulary. A result
saved with :meth:`SimulationResult.save` (``.npz`` or ``.csv``) can be re-plotted or compared
without the Python objects that made it; every ``switchpot run`` writes it beside its
``summary.json`` as ``trajectory.npz`` and ``trajectory.csv`` (:meth:`trajectory_files`), the CSV
header giving each column's unit (:data:`UNITS`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

__all__ = [
    "TRAJECTORY_FILES",
    "UNITS",
    "SimulationResult",
    "stacked_columns",
    "trajectory_files",
    "unit_of",
]

#: The names of the trajectory files every run writes beside its ``summary.json``.
TRAJECTORY_FILES = ("trajectory.npz", "trajectory.csv")

#: Said in a CSV header where a column's unit is not known: a wrong unit in a paper's data is
#: worse than an admitted gap.
UNKNOWN_UNIT = "unit unknown"

#: Units of the signal names the vehicles share (SI; angles in rad). A result class adds or
#: overrides its own in :attr:`SimulationResult.UNITS`.
UNITS: Mapping[str, str] = {
    "t": "s",
    "run": "index",
    # planar positions and headings (unicycle, tricycle, pendulum, NMPC plans)
    "x": "m", "y": "m", "xc": "m", "yc": "m", "xo": "m", "yo": "m",
    "theta": "rad", "beta": "rad", "alpha": "rad", "alpha_r": "rad",
    "v": "m/s", "thetadot": "rad/s", "betadot": "rad/s", "alphadot": "rad/s",
    "alpha_r_dot": "rad/s",
    "tau_r": "N m", "tau_l": "N m", "tau_s": "N m", "tau_m": "N m",
    # navigation monitors
    "kinetic_energy": "J", "lyapunov": "J", "rho_ratio": "1", "segment_index": "index",
    "clearance": "m", "containment": "m", "rho": "m",
    # the helicopter (NED position and velocity, rotation-matrix entries, body rates)
    "px": "m", "py": "m", "pz": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s",
    **{f"R{i}{j}": "1" for i in (1, 2, 3) for j in (1, 2, 3)},
    "wx": "rad/s", "wy": "rad/s", "wz": "rad/s", "phi_r": "rad",
    "Tm": "N", "Tt": "N", "a": "rad", "b": "rad", "bubble": "index",
}  # fmt: skip


def unit_of(name: str, units: Mapping[str, str] = UNITS) -> str:
    """The unit of the column ``name`` (:data:`UNITS`), or ``"unit unknown"``; a name
    prefixed by its robot's (``robot 1.xc``) has the unit of the bare name."""
    return units.get(name) or units.get(name.rpartition(".")[2], UNKNOWN_UNIT)


def trajectory_files(
    columns: Mapping[str, np.ndarray], units: Mapping[str, str] = UNITS
) -> dict[str, bytes]:
    """The bytes of ``trajectory.npz`` and ``trajectory.csv`` for ``columns``.

    Parameters
    ----------
    columns : mapping of str to numpy.ndarray
        ``t`` first, then one array of the same length per signal.
    units : mapping of str to str, optional
        Column name -> unit, for the CSV header (``t [s], xc [m], ...``); a name it lacks is
        written ``name [unit unknown]``.

    Returns
    -------
    dict
        ``{"trajectory.npz": ..., "trajectory.csv": ...}``: the NPZ keyed by the bare names,
        the CSV headed by ``name [unit]``.
    """
    npz, csv_ = TRAJECTORY_FILES
    header = [f"{name} [{unit_of(name, units)}]" for name in columns]
    return {npz: _npz_bytes(columns), csv_: _csv_bytes(columns, header)}


def stacked_columns(runs: Mapping[str, SimulationResult]) -> dict[str, np.ndarray]:
    """The columns of several runs of one study stacked in one table (long format): a first
    column ``run`` (the run's index in ``runs``), then the columns every run has, one row per
    sample of each run in turn.

    Parameters
    ----------
    runs : mapping of str to SimulationResult
        Label -> run, in the order their index counts.

    Returns
    -------
    dict of str to numpy.ndarray
        For :func:`trajectory_files` (``run`` has the unit ``index``).
    """
    tables = [run.trajectory_columns() for run in runs.values()]
    shared = [name for name in tables[0] if all(name in table for table in tables)]
    index = [np.full(table["t"].size, float(i)) for i, table in enumerate(tables)]
    columns = {"run": np.concatenate(index)}
    columns.update({name: np.concatenate([t[name] for t in tables]) for name in shared})
    return columns


def _npz_bytes(columns: Mapping[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **columns)
    return buffer.getvalue()


def _csv_bytes(columns: Mapping[str, np.ndarray], header: list[str]) -> bytes:
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(header)
    # repr() of a float round-trips exactly: the CSV holds the same numbers as the NPZ
    arrays = [np.asarray(v) for v in columns.values()]
    if all(a.ndim == 1 and a.dtype.kind in "biuf" for a in arrays):
        # what the writer writes for numbers (repr, never quoted), joined a column at a time
        cells = [list(map(repr, a.tolist())) for a in arrays]
        text.write("".join([",".join(row) + writer.dialect.lineterminator for row in
                            zip(*cells, strict=True)]))
        return text.getvalue().encode()
    writer.writerows(zip(*(a.tolist() for a in arrays), strict=True))
    return text.getvalue().encode()


class SimulationResult:
    """The common face of the simulation results (a mixin for their frozen dataclasses).

    A subclass names its fields in :attr:`TIME_FIELD`, :attr:`STATE_FIELD`, :attr:`INPUT_FIELD`,
    :attr:`WALL_TIME_FIELD` and :attr:`MONITOR_FIELD`, the columns of its states and inputs in
    :attr:`STATE_NAMES` and :attr:`INPUT_NAMES`, or defines ``monitors`` itself.
    """

    TIME_FIELD: ClassVar[str] = "t"
    STATE_FIELD: ClassVar[str] = "x"
    INPUT_FIELD: ClassVar[str] = "tau"
    WALL_TIME_FIELD: ClassVar[str] = "wall_time"
    #: The columns of :attr:`states` (the compiled model's state names, plus any augmented
    #: controller states).
    STATE_NAMES: ClassVar[tuple[str, ...]] = ()
    #: The columns of :attr:`inputs`.
    INPUT_NAMES: ClassVar[tuple[str, ...]] = ()

    #: The field that holds the monitors (a mapping name -> array), if any.
    MONITOR_FIELD: ClassVar[str] = ""
    #: Units of this result's columns beyond (or instead of) the shared :data:`UNITS`.
    UNITS: ClassVar[Mapping[str, str]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # The common names are installed as properties on each result class, except where the
        # class has a field of that name already (HeliRun.monitors, PendulumRun.wall_time_s):
        # a property inherited under a field's name would block the frozen dataclass __init__.
        super().__init_subclass__(**kwargs)
        own = set(cls.__dict__.get("__annotations__", {})) | set(cls.__dict__)
        for name, face in _FACES.items():
            if name not in own:
                setattr(cls, name, face)

    # the faces, documented here; _FACES installs them
    times: np.ndarray  #: Sample times [s], shape ``(N,)``.
    states: np.ndarray  #: States at the sample times, shape ``(N, len(STATE_NAMES))``.
    inputs: np.ndarray  #: Inputs at the sample times, shape ``(N, len(INPUT_NAMES))``.
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    monitors: Mapping[str, np.ndarray]  #: Further signals, name -> shape ``(N,)``.
    wall_time_s: float  #: Wall-clock time of the simulation [s].
    simulated_time_s: float  #: Simulated time [s].

    def columns(self) -> dict[str, np.ndarray]:
        """Every signal as one column, shape ``(N,)`` each: ``t``, the states and the inputs by
        name, then the monitors (those sampled at the same times)."""
        t, states, inputs = self.times, self.states, self.inputs
        if states.shape != (t.size, len(self.state_names)):
            raise ValueError(
                f"{type(self).__name__}: states of shape {states.shape} for {t.size} times and "
                f"the state names {self.state_names}"
            )
        if inputs.shape != (t.size, len(self.input_names)):
            raise ValueError(
                f"{type(self).__name__}: inputs of shape {inputs.shape} for {t.size} times and "
                f"the input names {self.input_names}"
            )
        out = {"t": t}
        out.update({name: states[:, i] for i, name in enumerate(self.state_names)})
        out.update({name: inputs[:, i] for i, name in enumerate(self.input_names)})
        for name, values in self.monitors.items():
            values = np.asarray(values, dtype=float)
            if values.shape == t.shape and name not in out:
                out[name] = values
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: the names, every column as a list, wall time and real-time factor."""
        return {
            "kind": type(self).__name__,
            "state_names": list(self.state_names),
            "input_names": list(self.input_names),
            "columns": {name: values.tolist() for name, values in self.columns().items()},
            "simulated_time_s": self.simulated_time_s,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.simulated_time_s / max(self.wall_time_s, 1e-12),
        }

    def save(self, path: str | Path) -> Path:
        """Write every column to ``path``: ``.npz`` (NumPy, one array per column) or ``.csv``
        (one column per signal, a header of names), atomically.

        Raises
        ------
        ValueError
            Another suffix.
        """
        from switchpot.outputs import write_atomically

        path = Path(path)
        columns = self.columns()
        if path.suffix == ".npz":
            data = _npz_bytes(columns)
        elif path.suffix == ".csv":
            data = _csv_bytes(columns, list(columns))
        else:
            raise ValueError(f"save {path}: give a .npz or .csv file name")
        write_atomically(path, data)
        return path

    def trajectory_columns(self) -> dict[str, np.ndarray]:
        """:meth:`columns`, with inputs held on ``[t_k, t_k+1)`` (one row fewer than the
        times) given a last row of NaN: the trajectory files need one length."""
        t, inputs = self.times, self.inputs
        if inputs.ndim == 2 and inputs.shape[0] == t.size - 1:
            padded = np.vstack([inputs, np.full((1, inputs.shape[1]), np.nan)])
            columns = {"t": t}
            columns.update({n: self.states[:, i] for i, n in enumerate(self.state_names)})
            columns.update({n: padded[:, i] for i, n in enumerate(self.input_names)})
            for name, values in self.monitors.items():
                values = np.asarray(values, dtype=float)
                if values.shape == t.shape and name not in columns:
                    columns[name] = values
            return columns
        return self.columns()

    def trajectory_files(self) -> dict[str, bytes]:
        """The bytes of ``trajectory.npz`` and ``trajectory.csv`` (:func:`trajectory_files`):
        every column of :meth:`trajectory_columns`, the CSV header with units."""
        return trajectory_files(self.trajectory_columns(), {**UNITS, **self.UNITS})

    def write_trajectory(self, folder: str | Path) -> list[Path]:
        """Write ``trajectory.npz`` and ``trajectory.csv`` into ``folder`` atomically.

        Returns
        -------
        list of Path
            The two files.
        """
        from switchpot.outputs import write_atomically

        written = []
        for name, data in self.trajectory_files().items():
            write_atomically(Path(folder) / name, data)
            written.append(Path(folder) / name)
        return written

    def plot(self):
        """States, inputs and monitors against time, one panel each; returns the figure."""
        import matplotlib.pyplot as plt

        columns = self.columns()
        t = columns.pop("t")
        groups = [
            ("states", list(self.state_names)),
            ("inputs", list(self.input_names)),
            ("monitors", [n for n in columns if n not in (*self.state_names, *self.input_names)]),
        ]
        groups = [(title, names) for title, names in groups if names]
        fig, axes = plt.subplots(len(groups), 1, figsize=(8, 2.6 * len(groups)), sharex=True)
        for ax, (title, names) in zip(np.atleast_1d(axes), groups, strict=True):
            for name in names:
                ax.plot(t, columns[name], label=name, lw=1)
            ax.set_ylabel(title)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, ncol=min(len(names), 6), loc="upper right")
        np.atleast_1d(axes)[-1].set_xlabel("t [s]")
        fig.suptitle(type(self).__name__)
        fig.tight_layout()
        return fig


def _monitors(self: SimulationResult) -> Mapping[str, np.ndarray]:
    return getattr(self, self.MONITOR_FIELD) if self.MONITOR_FIELD else {}


def _simulated(self: SimulationResult) -> float:
    t = np.asarray(self.times, dtype=float)
    return float(t[-1] - t[0]) if t.size else 0.0


_FACES = {
    "times": property(lambda self: np.asarray(getattr(self, self.TIME_FIELD), dtype=float)),
    "states": property(lambda self: np.asarray(getattr(self, self.STATE_FIELD), dtype=float)),
    "inputs": property(lambda self: np.asarray(getattr(self, self.INPUT_FIELD), dtype=float)),
    "state_names": property(lambda self: self.STATE_NAMES),
    "input_names": property(lambda self: self.INPUT_NAMES),
    "monitors": property(_monitors),
    "wall_time_s": property(lambda self: float(getattr(self, self.WALL_TIME_FIELD))),
    "simulated_time_s": property(_simulated),
}
