"""One face for every simulation result: the names are the compiled models' own, every column
survives a save and a load exactly, and a result whose arrays do not fit its names is refused."""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from switchpot.results import SimulationResult  # noqa: E402
from tests.conftest import compiled_model  # noqa: E402


@functools.cache
def pendulum_run():
    from switchpot.vehicles.wheeled_pendulum import simulate_velocity

    return simulate_velocity(
        [0, 0, 0, 0, 0, 0, 0], 1.0, 0.3, alpha_m=math.radians(20), duration=2.0
    )


@functools.cache
def helicopter_runs():
    from switchpot.vehicles.helicopter import controller_for, fly_bubble, simulate_attitude

    controller = controller_for(compiled_model("helicopter"))
    flight = fly_bubble(controller, duration=1.0)
    attitude = simulate_attitude(controller, np.eye(3), [0.2, -0.1, 0.1], duration=0.2)
    return flight, attitude


def _results():
    flight, attitude = helicopter_runs()
    return {"pendulum": pendulum_run(), "helicopter": flight, "attitude": attitude}


@pytest.mark.parametrize("name", ["pendulum", "helicopter", "attitude"])
def test_every_result_has_the_common_face_with_the_models_names(name):
    result = _results()[name]
    assert isinstance(result, SimulationResult)
    model = compiled_model("wheeled_pendulum" if name == "pendulum" else "helicopter")
    # the state columns start with the compiled model's states, in its order
    assert result.state_names[: len(model.state_names)] == tuple(model.state_names)
    assert result.input_names == tuple(model.input_names)
    n = result.times.size
    assert result.states.shape == (n, len(result.state_names))
    assert result.inputs.shape == (n, len(result.input_names))
    assert np.all(np.diff(result.times) > 0)
    assert result.simulated_time_s == pytest.approx(result.times[-1] - result.times[0])
    assert result.wall_time_s > 0
    columns = result.columns()
    assert list(columns)[: 1 + len(result.state_names)] == ["t", *result.state_names]
    assert all(v.shape == (n,) for v in columns.values())
    for monitor, values in result.monitors.items():
        if np.shape(values) == (n,):
            np.testing.assert_array_equal(columns[monitor], values)
    table = json.loads(json.dumps(result.to_dict()))  # JSON-able
    assert table["real_time_factor"] == pytest.approx(result.simulated_time_s / result.wall_time_s)
    np.testing.assert_array_equal(np.array(table["columns"]["t"]), result.times)


def test_the_face_reads_the_vehicles_own_fields():
    run = pendulum_run()
    np.testing.assert_array_equal(run.states, run.x)
    np.testing.assert_array_equal(run.inputs, run.tau)
    assert run.monitors is run.monitor and run.wall_time_s == run.wall_time_s
    flight, attitude = helicopter_runs()
    np.testing.assert_array_equal(flight.states, flight.X)
    np.testing.assert_array_equal(flight.inputs, flight.U)
    assert flight.monitors is flight.monitors and flight.wall_time_s == flight.wall_time
    # the attitude loop records one input per step: the last one is held at the last sample
    np.testing.assert_array_equal(attitude.inputs[:-1], attitude.U)
    np.testing.assert_array_equal(attitude.inputs[-1], attitude.U[-1])


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_a_saved_result_loads_back_exactly(tmp_path, suffix):
    flight, _ = helicopter_runs()
    path = flight.save(tmp_path / f"flight{suffix}")
    columns = flight.columns()
    if suffix == ".npz":
        with np.load(path) as loaded:
            assert list(loaded) == list(columns)
            for name, values in columns.items():
                np.testing.assert_array_equal(loaded[name], values)
    else:
        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        assert rows[0] == list(columns)
        loaded = np.array(rows[1:], dtype=float)
        np.testing.assert_array_equal(loaded, np.column_stack(list(columns.values())))
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # written atomically, no leftovers
    with pytest.raises(ValueError, match=r"\.npz or \.csv"):
        flight.save(tmp_path / "flight.txt")


def test_a_result_whose_arrays_do_not_fit_its_names_is_refused():
    run = pendulum_run()
    with pytest.raises(ValueError, match="states of shape"):
        dataclasses.replace(run, x=run.x[:, :7]).columns()
    with pytest.raises(ValueError, match="inputs of shape"):
        dataclasses.replace(run, tau=run.tau[:-1]).columns()


def test_plot_draws_states_inputs_and_monitors():
    run = pendulum_run()
    fig = run.plot()
    try:
        assert [ax.get_ylabel() for ax in fig.axes] == ["states", "inputs", "monitors"]
        assert len(fig.axes[0].get_lines()) == len(run.state_names)
        assert len(fig.axes[1].get_lines()) == len(run.input_names)
    finally:
        plt.close(fig)


def test_a_navigation_result_has_the_face_too():
    from tests.switchpot.test_switching import maze_run  # the maze run the suite makes anyway

    result = maze_run()
    model = compiled_model("unicycle")
    assert isinstance(result, SimulationResult)
    assert result.state_names == tuple(model.state_names)
    assert result.input_names == tuple(model.input_names)
    columns = result.columns()
    assert {"kinetic_energy", "lyapunov", "rho_ratio", "segment_index"} <= set(columns)
    np.testing.assert_array_equal(columns["thetadot"], result.x[:, 4])
    assert result.simulated_time_s == pytest.approx(float(result.t[-1]))


def test_stacked_columns_and_trajectory_files_read_back(tmp_path):
    """Several runs of a study in one long table (its ``run`` column), and the files' header:
    ``name [unit]``, ``unit unknown`` where none is known, the NPZ under the bare names."""
    from types import SimpleNamespace

    from switchpot.results import stacked_columns, trajectory_files, unit_of

    first = SimpleNamespace(trajectory_columns=lambda: {"t": np.arange(3.0), "xo": np.ones(3)})
    second = SimpleNamespace(
        trajectory_columns=lambda: {"t": np.arange(2.0), "xo": np.zeros(2), "extra": np.ones(2)}
    )
    columns = stacked_columns({"a": first, "b": second})
    assert list(columns) == ["run", "t", "xo"]  # only what every run has
    np.testing.assert_array_equal(columns["run"], [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(columns["t"], [0, 1, 2, 0, 1])
    files = trajectory_files({**columns, "mystery": np.zeros(5)})
    (tmp_path / "trajectory.csv").write_bytes(files["trajectory.csv"])
    (tmp_path / "trajectory.npz").write_bytes(files["trajectory.npz"])
    with open(tmp_path / "trajectory.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header == ["run [index]", "t [s]", "xo [m]", "mystery [unit unknown]"]
    with np.load(tmp_path / "trajectory.npz") as npz:
        assert npz.files == ["run", "t", "xo", "mystery"]
    assert unit_of("r1.xc") == "m"  # a robot's prefix keeps the bare name's unit


def test_trajectory_columns_give_inputs_held_over_a_step_a_last_row_of_nan():
    @dataclasses.dataclass(frozen=True)
    class Held(SimulationResult):
        STATE_NAMES = ("xc",)
        INPUT_NAMES = ("tau_r",)
        t: np.ndarray
        x: np.ndarray
        tau: np.ndarray
        wall_time: float = 0.0

    held = Held(np.arange(3.0), np.ones((3, 1)), np.full((2, 1), 2.0))
    columns = held.trajectory_columns()
    assert list(columns) == ["t", "xc", "tau_r"]
    np.testing.assert_array_equal(columns["tau_r"], [2.0, 2.0, np.nan])
    with pytest.raises(ValueError):
        held.columns()  # the plain columns still refuse the mismatch


def test_the_csv_of_numeric_columns_is_what_the_csv_writer_writes_byte_for_byte():
    import io

    from switchpot.results import _csv_bytes

    rng = np.random.default_rng(3)
    columns = {
        "t": np.linspace(0.0, 237.0, 500),
        "x": np.concatenate([rng.normal(size=494) * 10.0 ** rng.integers(-30, 30, 494),
                             [np.nan, np.inf, -np.inf, -0.0, 5e-324, 1e16]]),
        "k": np.arange(500),
        "b": np.arange(500) % 3 == 0,
        "f32": rng.normal(size=500).astype(np.float32),
    }  # fmt: skip
    header = [f"{name} [unit, with a comma]" for name in columns]
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(header)
    writer.writerows(zip(*(np.asarray(v).tolist() for v in columns.values()), strict=True))
    assert _csv_bytes(columns, header) == text.getvalue().encode()
    with pytest.raises(ValueError):
        _csv_bytes({"t": np.zeros(3), "x": np.zeros(2)}, ["t", "x"])
