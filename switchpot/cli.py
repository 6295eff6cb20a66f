"""The ``switchpot`` command line: the one place that knows every package.

Exit codes: 0 success, 2 bad input (one of our :class:`models.errors.SwitchpotError`; the message
says what to fix), 1 anything else (a bug: please report it).

Examples
--------
``switchpot models``                      list the vehicle models
``switchpot regen``                       re-derive and recompile every model into the cache
``switchpot regen unicycle tricycle``     only these
``switchpot codegen unicycle --out build/c``  C library of the compiled unicycle
``switchpot demo``                        the default job (see README)
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

import codegen
import models
from models.errors import SwitchpotError


def _cmd_models(args: argparse.Namespace) -> int:
    for name in models.available():
        parameters = models.default_parameters(name)
        print(
            f"{name:18s} {type(parameters).__name__}: "
            + ", ".join(f"{k}={v:g}" for k, v in parameters.as_dict().items())
        )
    return 0


def _regen(
    names: Sequence[str], cache_dir: str | None, rebuild: bool
) -> list[codegen.CompiledModel]:
    out = []
    for name in names or models.available():
        start = time.perf_counter()
        compiled = codegen.compile(models.get(name), cache_dir=cache_dir, rebuild=rebuild)
        elapsed = time.perf_counter() - start
        how = "cache" if compiled.from_cache else "derived+compiled"
        print(
            f"{name:18s} nx={compiled.nx:2d} nu={compiled.nu} {how:17s} {elapsed * 1e3:8.1f} ms  "
            f"x=[{', '.join(compiled.state_names)}]  u=[{', '.join(compiled.input_names)}]"
        )
        out.append(compiled)
    return out


def _cmd_regen(args: argparse.Namespace) -> int:
    _regen(args.names, args.cache_dir, rebuild=not args.if_changed)
    return 0


def _cmd_codegen(args: argparse.Namespace) -> int:
    compiled = codegen.compile(models.get(args.name), cache_dir=args.cache_dir)
    library = codegen.export_c(compiled, args.out)
    x = np.zeros(compiled.nx)
    u = np.zeros(compiled.nu)
    worst = float(
        np.max(np.abs(np.array(library["dynamics"](x, u)) - np.array(compiled.dynamics(x, u))))
    )
    print(
        f"wrote {args.out}/switchpot_{args.name}.c and lib{'switchpot_' + args.name}.so "
        f"({len(library)} functions; |C - CasADi| = {worst:.1e} at x=0, u=0)"
    )
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    print("switchpot demo: compile every model (cached after the first run)")
    _regen([], args.cache_dir, rebuild=False)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for tests and documentation)."""
    parser = argparse.ArgumentParser(
        prog="switchpot",
        description="Vehicle Lagrangians to certified switched-potential and sinc-NMPC "
        "controllers.",
        epilog="Exit codes: 0 ok, 2 bad input (message says what to fix), 1 internal error.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--cache-dir",
        default=None,
        help="compiled-model cache (default $SWITCHPOT_CACHE_DIR or ~/.cache/switchpot)",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "models",
        help="list the vehicle models and their default parameters",
        description="List the models. Example: switchpot models",
    )
    p.set_defaults(run=_cmd_models)

    p = sub.add_parser(
        "regen",
        help="re-derive and recompile models into the cache",
        description="Re-derive models from their symbols and recompile them. "
        "Example: switchpot regen unicycle wheeled_pendulum",
    )
    p.add_argument("names", nargs="*", metavar="NAME", help="models (default: all)")
    p.add_argument(
        "--if-changed",
        action="store_true",
        help="only rebuild models whose symbols changed (use the cache otherwise)",
    )
    p.set_defaults(run=_cmd_regen)

    p = sub.add_parser(
        "codegen",
        help="write and build a C library of a compiled model",
        description="Generate C with CasADi, compile it into a shared library and "
        "check it. Example: switchpot codegen unicycle --out build/c",
    )
    p.add_argument("name", metavar="NAME")
    p.add_argument("--out", required=True, metavar="DIR")
    p.set_defaults(run=_cmd_codegen)

    p = sub.add_parser("demo", help="the default job (what `make demo` runs)")
    p.set_defaults(run=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``switchpot`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except SwitchpotError as exc:
        print(f"switchpot {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
