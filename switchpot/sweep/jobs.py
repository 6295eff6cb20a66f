"""What a sweep runs: its spec items turned into jobs (:class:`Job`), and the random scenes.

:func:`parse_spec` reads the items of a sweep spec (built-in names, scenario files, globs and
folders of them, example names, ``random:N``) into jobs with stable ids and fingerprints;
:func:`random_scenario` draws the scene of a random job from its :func:`scene_seed`. Nothing here
runs a navigation (:mod:`switchpot.sweep.worker` does) or touches the output folder
(:mod:`switchpot.sweep.results`): it is apart so that a job list can be built, inspected and
resumed against a log without starting anything.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from switchpot.errors import SweepError, shown
from switchpot.fields import check_fields, field

_log = logging.getLogger(__name__)

if TYPE_CHECKING:  # the heavy modules are imported where they are needed (CLI start-up time)
    from switchpot.scenario import Scenario

#: Bumped whenever :func:`random_scenario` would draw a different scene for the same seed: it is
#: part of every random job's fingerprint, so a resumed sweep redoes scenes that changed.
RANDOM_GENERATOR_VERSION = 1

#: Values of ``--bubble-size`` (``NavigationSettings.bubble_size``).
BUBBLE_SIZES = ("fixed", "adaptive")


# -- random scenes -------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RandomSceneSettings:
    """How :func:`random_scenario` draws a scene.

    Attributes
    ----------
    size : tuple of float
        Range ``(low, high)`` of the square room's side [m]; the room's walls are obstacles.
    circles : tuple of int
        Range ``(low, high)`` (inclusive) of the number of round obstacles.
    coverage : tuple of float
        Range of the fraction of the room covered by circles (see
        :func:`switchpot.maps.random_circles`).
    clearance_margin : float
        Declared with its field (:func:`switchpot.fields.field`).

    Notes
    -----
    With the defaults (3-5 m rooms, 2-8 circles, 5-20 % coverage), over 1000 scenes (master seed
    2005, ``benchmarks/bench_sweep.py``) 63 % of the runs hold their certificate (about 0.2 s of
    wall time each), 4 % have no path, and 33 % hold every bound but miss the goal within
    ``t_max``: the robot stops next to an obstacle where the straight bubble step is blocked and
    switches, every decision, to a sideways bubble that does not move it (more often with more
    circles). Those take the full ``t_max`` (1-3 s of wall time).
    """

    size: tuple[float, float] = (3.0, 5.0)
    circles: tuple[int, int] = (2, 8)
    coverage: tuple[float, float] = (0.05, 0.2)
    clearance_margin: float = field(
        1.05,
        gt=1,
        doc="Start and goal keep a clearance of ``clearance_margin * Ro`` from every obstacle and "
        "wall, ``Ro = sigma_o Ri`` the robot's bubble radius (Table 3.1: 0.406 m). Must be "
        "``> 1``: the navigator refuses a clearance below ``Ro``, and exactly ``Ro`` from a wall "
        "rounds below it.",
        why="start and goal need a clearance of at least Ro",
    )

    def __post_init__(self) -> None:
        check_fields(self, SweepError)
        # the ranges: low <= high, across the two ends of each pair
        lo, hi = self.size
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise SweepError(
                f"RandomSceneSettings.size = {shown(self.size)} needs 0 < low <= high [m]."
            )
        if not (0 <= self.circles[0] <= self.circles[1]):
            raise SweepError(
                f"RandomSceneSettings.circles = {shown(self.circles)} needs 0 <= low <= high."
            )
        if not (0 < self.coverage[0] <= self.coverage[1] < 0.7):
            raise SweepError(
                f"RandomSceneSettings.coverage = {shown(self.coverage)} needs 0 "
                "< low <= high < 0.7."
            )


def scene_seed(master_seed: int, index: int) -> int:
    """The seed of scene ``index`` of a ``random:N`` sweep with ``master_seed``.

    It is drawn from ``numpy.random.SeedSequence(master_seed, spawn_key=(index,))`` (the
    ``index``-th child of the master sequence), so scene ``k`` does not depend on ``N`` or on the
    other scenes, and distinct ``(master_seed, index)`` give statistically independent scenes.

    Parameters
    ----------
    master_seed : int
        ``>= 0``.
    index : int
        ``>= 0``.

    Returns
    -------
    int
        In ``[0, 2**63)``, for :func:`random_scenario`.
    """
    if master_seed < 0 or index < 0:
        raise SweepError(
            f"seeds and indices must be >= 0, got {shown(master_seed)}, {shown(index)}."
        )
    sequence = np.random.SeedSequence(int(master_seed), spawn_key=(int(index),))
    return int(sequence.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def random_scenario(
    seed: int,
    *,
    settings: RandomSceneSettings = RandomSceneSettings(),  # noqa: B008 (frozen, immutable)
    name: str | None = None,
) -> Scenario:
    """A random 2-D unicycle scenario, the same for the same ``seed`` and ``settings``.

    A square room of side ``size`` with ``n`` random circles
    (:func:`switchpot.maps.random_circles`); start and goal in opposite corners (which diagonal
    and which way is random) with clearance ``>= clearance_margin * Ro``; random start and goal
    headings in ``[-pi, pi)``. Vehicle, control limits and simulation settings are Table 3.1's.

    Parameters
    ----------
    seed : int
        E.g. from :func:`scene_seed`.
    settings : RandomSceneSettings, optional
    name : str, optional
        Default ``random-<seed>``.

    Returns
    -------
    Scenario
        ``source = "random_scenario(seed=<seed>)"``. A path need not exist (the run is then a
        ``no_path`` row).
    """
    from switchpot.geometry import Scene
    from switchpot.maps import random_circles
    from switchpot.scenario import Scenario
    from switchpot.vehicles.unicycle import UNICYCLE_CONTROL_TABLE_3_1

    rng = np.random.default_rng(int(seed))
    size = float(rng.uniform(*settings.size))
    n = int(rng.integers(settings.circles[0], settings.circles[1] + 1))
    coverage = float(rng.uniform(*settings.coverage))
    mirror, swap = bool(rng.integers(2)), bool(rng.integers(2))
    heading_start, heading_goal = rng.uniform(-math.pi, math.pi, size=2)
    control = UNICYCLE_CONTROL_TABLE_3_1
    problem = random_circles(
        n,
        size,
        int(rng.integers(2**31)),
        coverage=coverage,
        robot_radius=control.Ri,
        free_radius=settings.clearance_margin * control.Ro,
    )
    centres, start, goal = problem.scene.ball_centres.copy(), problem.start, problem.goal
    if mirror:  # x -> size - x: the other diagonal of the room
        centres[:, 0] = size - centres[:, 0]
        start, goal = np.array([size - start[0], start[1]]), np.array([size - goal[0], goal[1]])
    if swap:
        start, goal = goal, start
    scene = Scene(
        2, ball_centres=centres, ball_radii=problem.scene.ball_radii, bounds=([0, 0], [size, size])
    )
    return Scenario(
        name=name or f"random-{seed}",
        scene=scene,
        start=np.array([*start, heading_start]),
        goal=np.array([*goal, heading_goal]),
        source=f"random_scenario(seed={seed})",
    )


# -- jobs and specs ------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Job:
    """One run of a sweep.

    Attributes
    ----------
    job_id : str
        Unique in a sweep, stable across runs: ``random:<master seed>:<k>`` (``k`` zero-padded
        to 5 digits), ``builtin:<name>`` or ``file:<path>``. Tables are sorted by it (digits
        compared as numbers).
    kind : {"random", "builtin", "file"}
    name : str
        Scenario name.
    source : str
        File path, ``built-in`` or the random generator call.
    fingerprint : str
        Hash of what the job runs (file bytes, generator settings and seed); resume skips a job
        only when its id *and* fingerprint are in the log.
    seed : int or None
        Scene seed (random jobs).
    index : int or None
        ``k`` of ``random:N`` (random jobs).
    scenario : Scenario or None
        The loaded scenario (file and built-in jobs); random jobs build theirs in the worker.
    scenes : RandomSceneSettings or None
        Generator settings (random jobs).
    bubble_size : {"fixed", "adaptive"} or None
        Overrides the scenario's ``NavigationSettings.bubble_size`` (``switchpot sweep
        --bubble-size``); ``None`` keeps the scenario's own.
    vehicle : str or None
        Another vehicle for the scenario (``switchpot sweep --vehicle``,
        :func:`switchpot.kinds.navigation.with_vehicle`); ``None`` keeps its own.
    """

    job_id: str
    kind: Literal["random", "builtin", "file"]
    name: str
    source: str
    fingerprint: str
    seed: int | None = None
    index: int | None = None
    scenario: Scenario | None = None
    scenes: RandomSceneSettings | None = None
    bubble_size: Literal["fixed", "adaptive"] | None = None
    vehicle: str | None = None

    def build(self) -> Scenario:
        """The scenario this job navigates."""
        if self.scenario is not None:
            scenario = self.scenario
        else:
            assert self.seed is not None and self.scenes is not None
            scenario = random_scenario(self.seed, settings=self.scenes, name=self.name)
        if self.vehicle is not None:
            from switchpot.kinds.navigation import with_vehicle

            scenario = with_vehicle(scenario, self.vehicle)
        if self.bubble_size is None or self.bubble_size == scenario.settings.bubble_size:
            return scenario
        settings = dataclasses.replace(scenario.settings, bubble_size=self.bubble_size)
        return dataclasses.replace(scenario, settings=settings)

    @property
    def effective_vehicle(self) -> str:
        """The model this job navigates (the ``vehicle`` column), read without building it."""
        if self.vehicle is not None:
            return self.vehicle
        return self.scenario.model if self.scenario is not None else "unicycle"

    @property
    def effective_bubble_size(self) -> Literal["fixed", "adaptive"]:
        """The ``NavigationSettings.bubble_size`` this job runs with (the ``bubble_size``
        column): the override, else the scenario's own (random scenes have the defaults).

        Read from the job without building it: a random scene is only drawn in the worker.
        """
        if self.bubble_size is not None:
            return self.bubble_size
        from switchpot.vehicles.unicycle import NavigationSettings

        own = self.scenario.settings if self.scenario is not None else NavigationSettings()
        return own.bubble_size


#: Bumped whenever a row's columns change (2: the certificate's columns carry their units,
#: ``min_clearance_m``): part of every fingerprint, so a resumed sweep redoes rows of the old
#: format instead of tabulating them with blank columns.
ROW_FORMAT = 2


def _digest(*parts: object) -> str:
    text = "\x1f".join(map(str, ("row format", ROW_FORMAT, *parts)))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


#: The most random scenes one sweep takes (a 1000-scene sweep takes ~3 min on 2 cores, so this is
#: days of work; a larger count is a typo that would only fill the memory with jobs).
MAX_RANDOM_SCENES = 100_000


def _random_jobs(count: int, master_seed: int, scenes: RandomSceneSettings) -> list[Job]:
    jobs = []
    for k in range(count):
        seed = scene_seed(master_seed, k)
        jobs.append(
            Job(
                job_id=f"random:{master_seed}:{k:05d}",
                kind="random",
                name=f"random-{master_seed}-{k:05d}",
                source=f"random_scenario(seed={seed})",
                fingerprint=_digest("random", RANDOM_GENERATOR_VERSION, seed, scenes),
                seed=seed,
                index=k,
                scenes=scenes,
            )
        )
    return jobs


def _navigation_files(item: str, paths: list[str]) -> list[str]:
    """The navigation scenario files among ``paths`` (what a glob or folder matched); the
    others (experiment, wheeled pendulum, helicopter files are run by ``switchpot run``) are
    named on stderr and left out. A malformed file is not left out: it fails in
    :func:`_file_job` with its own message."""
    from switchpot.scenario import ScenarioError, scenario_kind

    kept, skipped = [], []
    for path in paths:
        try:
            kind = scenario_kind(path)
        except ScenarioError:
            kind = "navigation"
        if kind == "navigation":
            kept.append(path)
        else:
            skipped.append(f"{path} ({kind})")
    if skipped:
        _log.warning(
            "switchpot sweep: %s: leaving out %d file(s) of another kind (the sweep runs "
            "navigation scenarios; use switchpot run for these): %s",
            shown(item),
            len(skipped),
            ", ".join(skipped),
        )
    if not kept:
        raise SweepError(
            f"sweep spec item {shown(item)}: no navigation scenario among its {len(paths)} file(s)."
        )
    return kept


def _file_job(path: str) -> Job:
    from switchpot.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(path)
        data = Path(path).read_bytes()
    except (ScenarioError, OSError) as exc:
        raise SweepError(f"sweep spec item {shown(path)}: {exc}") from exc
    return Job(
        job_id=f"file:{Path(os.path.normpath(path)).as_posix()}",
        kind="file",
        name=scenario.name,
        source=str(path),
        fingerprint=_digest("file", hashlib.sha256(data).hexdigest()),
        scenario=scenario,
    )


def _with_bubble_size(job: Job, bubble_size: Literal["fixed", "adaptive"] | None) -> Job:
    """``job`` run with ``bubble_size`` (``None``: the scenario's own).

    The fingerprint folds in the bubble size the job runs with, unless it is "fixed", the size
    of every log written before adaptive bubbles existed (and the default until then): a fixed
    run resumes such a log, and a row of one size is never taken for a run of the other (a log
    of fixed runs is not resumed by the adaptive default). Job ids stay the same.
    """
    if bubble_size is not None:
        job = dataclasses.replace(job, bubble_size=bubble_size)
    size = job.effective_bubble_size
    if size != "fixed":
        job = dataclasses.replace(job, fingerprint=_digest(job.fingerprint, "bubble_size", size))
    return job


def parse_spec(
    items: Sequence[str],
    *,
    seed: int = 0,
    scenes: RandomSceneSettings = RandomSceneSettings(),  # noqa: B008 (frozen, immutable)
    bubble_size: Literal["fixed", "adaptive"] | None = None,
    vehicle: str | None = None,
) -> list[Job]:
    """The jobs of a sweep spec, in spec order (duplicates dropped).

    Parameters
    ----------
    items : sequence of str
        Built-in names, ``.toml`` paths, globs or folders of them, ``random:N``.
    seed : int, optional
        Master seed of the ``random:N`` items (``>= 0``).
    scenes : RandomSceneSettings, optional
    bubble_size : {"fixed", "adaptive"}, optional
        Run every job with this ``NavigationSettings.bubble_size`` (default: each scenario's
        own; "fixed" for the built-in maze and the random scenes).
    vehicle : str, optional
        Run every job with this vehicle (a model name or spec, its navigation defaults; the
        scenarios must not set their own ``[vehicle]`` or ``[control]``); the rooms of
        ``random:N`` are the same for every vehicle. Such runs have their own fingerprints.

    Returns
    -------
    list of Job

    Raises
    ------
    SweepError
        An empty spec, an unknown name, an unknown ``bubble_size``, a glob that matches
        nothing, a malformed ``random:N``, a scenario file that does not load (the message says
        which item and why).
    """
    from switchpot import examples
    from switchpot.scenario import BUILTIN

    if not items:
        raise SweepError(
            "the sweep spec is empty: give scenario files, built-in names or random:N."
        )
    if not (isinstance(seed, int) and seed >= 0):
        raise SweepError(f"--seed must be an integer >= 0, got {shown(seed)}.")
    if bubble_size not in (None, *BUBBLE_SIZES):
        raise SweepError(
            f"--bubble-size must be one of {', '.join(BUBBLE_SIZES)}, got {shown(bubble_size)}."
        )
    jobs: list[Job] = []
    for item in items:
        if item.startswith("random:"):
            count = item.removeprefix("random:")
            if not (count.isdigit() and int(count) > 0):
                raise SweepError(
                    f"sweep spec item {shown(item)}: write random:N with N a positive integer "
                    "(e.g. random:200)."
                )
            if int(count) > MAX_RANDOM_SCENES:
                raise SweepError(
                    f"sweep spec item {shown(item)}: at most "
                    f"random:{MAX_RANDOM_SCENES} in one sweep "
                    f"(a typo? {int(count):,} scenes would take years); split a larger study "
                    "into sweeps with different --seed values."
                )
            jobs += _random_jobs(int(count), seed, scenes)
        elif item in BUILTIN:
            jobs.append(
                Job(
                    job_id=f"builtin:{item}",
                    kind="builtin",
                    name=item,
                    source="built-in",
                    fingerprint=_digest("builtin", item),
                    scenario=BUILTIN[item](),
                )
            )
        elif glob.has_magic(item) or Path(item).is_dir():
            if glob.has_magic(item):
                matches = sorted(glob.glob(item))
                if not matches:
                    raise SweepError(f"sweep spec item {shown(item)}: the pattern matches no file.")
            else:
                matches = sorted(str(p) for p in Path(item).glob("*.toml"))
                if not matches:
                    raise SweepError(
                        f"sweep spec item {shown(item)}: the folder has no .toml scenario."
                    )
            navigation = _navigation_files(item, matches)
            jobs += [_file_job(m) for m in navigation]
        elif item.endswith(".toml") or Path(item).exists():
            jobs.append(_file_job(item))
        elif item in examples.names():
            jobs.append(_file_job(str(examples.path(item))))
        else:
            raise SweepError(
                f"unknown sweep spec item {shown(item)}: give a built-in unicycle scenario "
                f"({', '.join(sorted(BUILTIN))}), an example navigation file by name (such as "
                "two_rooms), the path of a .toml scenario file (or a glob or folder of them), "
                "or random:N."
            )
    unique: dict[str, Job] = {}
    for job in jobs:
        unique.setdefault(job.job_id, job)
    out = [_with_bubble_size(job, bubble_size) for job in unique.values()]
    if vehicle is not None and vehicle != "unicycle":
        from switchpot import models

        models.locate(vehicle)  # an unknown model: exit 2 now, not a crash row per job
        out = [
            dataclasses.replace(
                job, vehicle=vehicle, fingerprint=_digest(job.fingerprint, "vehicle", vehicle)
            )
            for job in out
        ]
        for job in out:
            if job.scenario is not None:
                job.build()  # a file that sets its own [vehicle]: refused now, naming it
    return out
