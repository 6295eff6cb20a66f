"""The distribution: what building, installing and starting the installed package costs.

Builds the sdist and, from it, the wheel (as ``make test`` does), installs the wheel into a
fresh virtual environment that reuses this environment's dependencies (a ``.pth`` file), and
times from a folder outside the repository:

- ``switchpot --version`` against ``python -c pass`` in the same environment (the baseline:
  the interpreter's own start-up), and ``import switchpot`` (the namespace alone) against
  importing the CLI module (which, since issue 17, loads neither CasADi nor sympy:
  ``benchmarks/bench_startup.py`` times the start-up against the revision before);
- the wheel's size and file count, the sdist's size.

Run: ``python -m benchmarks.bench_package``.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import sysconfig
import tarfile
import tempfile
import time
import zipfile
from pathlib import Path

from benchmarks.common import header

REPO = Path(__file__).resolve().parent.parent


def _timed(command: list[str], cwd: Path, repeat: int = 7) -> float:
    """Median wall time of ``command`` [s] (one warm-up run first)."""
    subprocess.run(command, cwd=cwd, check=True, capture_output=True)
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, cwd=cwd, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    header("package: build, install, start-up of the installed wheel")
    with tempfile.TemporaryDirectory(prefix="switchpot-bench-") as tmp:
        tmp = Path(tmp)
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "build", "--outdir", str(tmp / "dist"), str(REPO)],
            check=True,
            capture_output=True,
        )
        build_time = time.perf_counter() - start
        wheel = next((tmp / "dist").glob("*.whl"))
        sdist = next((tmp / "dist").glob("*.tar.gz"))
        files = zipfile.ZipFile(wheel).namelist()
        with tarfile.open(sdist) as archive:
            sdist_files = len([m for m in archive.getmembers() if m.isfile()])
        modules = sum(f.endswith(".py") for f in files)
        print(
            f"wheel {wheel.name}: {wheel.stat().st_size / 1024:.0f} KiB, {len(files)} files "
            f"({modules} modules); sdist {sdist.stat().st_size / 1024:.0f} KiB, "
            f"{sdist_files} files; sdist + wheel from it built in {build_time:.1f} s"
        )

        venv = tmp / "venv"
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        python = venv / "bin" / "python"
        start = time.perf_counter()
        subprocess.run(
            [str(python), "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)],
            check=True,
            capture_output=True,
        )
        print(f"pip install of the wheel (no dependencies): {time.perf_counter() - start:.1f} s")
        # then the dependencies come from this environment, behind the new one's site-packages
        # (written after the install, or pip would take this environment's switchpot for it)
        own = subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        ours = sysconfig.get_paths()["purelib"]
        (Path(own) / "switchpot_bench_dependencies.pth").write_text(ours + "\n")
        where = subprocess.run(
            [str(python), "-c", "import switchpot; print(switchpot.__file__)"],
            cwd=tmp,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        assert where.startswith(own), f"timed the wrong switchpot: {where}"

        outside = tmp / "outside"
        outside.mkdir()
        baseline = _timed([str(python), "-c", "pass"], outside)
        namespace = _timed([str(python), "-c", "import switchpot"], outside)
        cli_import = _timed([str(python), "-c", "import switchpot.cli"], outside)
        version = _timed([str(venv / "bin" / "switchpot"), "--version"], outside)
        print(f"python -c pass (baseline)        {1e3 * baseline:7.0f} ms")
        print(
            f"import switchpot                 {1e3 * namespace:7.0f} ms  "
            f"x{namespace / baseline:.2f} the baseline"
        )
        print(
            f"import switchpot.cli             {1e3 * cli_import:7.0f} ms  "
            f"x{cli_import / baseline:.2f} the baseline"
        )
        print(
            f"switchpot --version              {1e3 * version:7.0f} ms  "
            f"x{version / baseline:.2f} the baseline"
        )


if __name__ == "__main__":
    main()
