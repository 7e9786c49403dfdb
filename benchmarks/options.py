"""The command-line flags the benchmark scripts share, each checked when parsed.

A bad value stops the script before any work with argparse's error: usage, then ``argument --NAME: invalid
value ...: need ...`` naming the value and what is allowed, exit status 2 (the rule of ``scenarios.cli.flags``,
whose checks these reuse).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path

from scenarios.cli.flags import name_list, nonnegative_int, output_folder, positive_int, solver_list

FORMULATIONS = ("full", "eliminated")  # τ kept in the QP / τ eliminated (QPController(eliminate_torques=...))
PATHS = ("python", "native")  # the pure-Python tick / the compiled one (QPController(path="native"))


def add_ticks(p: argparse.ArgumentParser, default: int, what: str = "recorded ticks replayed per case") -> None:
    p.add_argument("--ticks", type=positive_int, default=default, metavar="N",
                   help=f"{what}, >= 1 (1 ms each; default: %(default)s)")


def add_rounds(p: argparse.ArgumentParser, default: int, what: str) -> None:
    p.add_argument("--rounds", type=positive_int, default=default, metavar="R",
                   help=f"{what}, >= 1 (default: %(default)s)")


def add_warmup(p: argparse.ArgumentParser, default: int = 200) -> None:
    p.add_argument("--warmup", type=nonnegative_int, default=default, metavar="N",
                   help="ticks run untimed before the timed ones (then the controller is reset: the timed ticks "
                        "start cold, as a real run does), >= 0 (default: %(default)s)")


def add_cases(p: argparse.ArgumentParser, known: Iterable[str], default: str = "all", all_means: str | None = None
              ) -> None:
    known = tuple(known)
    p.add_argument("--cases", type=name_list(known, "case", all_means), default=default, metavar="NAMES",
                   help=f"comma-separated cases among {', '.join(known)}, or 'all'"
                        f"{f' ({all_means})' if all_means else ''} (default: %(default)s)")


#: a back end the controller takes by name beside wbc.solvers.backend_names(): eiquadprog-fast of the compiled
#: module (``QPController(solver="eiquadprog")``, either path); named explicitly, never part of 'all'
EXTRA_SOLVERS = ("eiquadprog",)


def controller_solver_list(text: str) -> list[str]:
    """``type=`` for 'all' (wbc.solvers.backend_names()) or a comma-separated list of those and ``EXTRA_SOLVERS``."""
    if text.strip() == "all":
        return solver_list(text)
    names = [n.strip() for n in text.split(",") if n.strip()]
    extra = [n for n in names if n in EXTRA_SOLVERS]
    rest = [n for n in names if n not in EXTRA_SOLVERS]
    chosen = solver_list(",".join(rest)) if rest or not extra else []
    return list(dict.fromkeys(n for n in names if n in extra or n in chosen))


def add_solvers(p: argparse.ArgumentParser, default: str = "all", controller: bool = False) -> None:
    """``--solvers``; ``controller``: the names go to ``QPController(solver=...)``, which also takes
    ``EXTRA_SOLVERS``."""
    if controller:
        p.add_argument("--solvers", type=controller_solver_list, default=default, metavar="NAMES",
                       help="comma-separated QP back ends among wbc.solvers.backend_names() and eiquadprog (the "
                            "compiled module's, named explicitly), or 'all' (backend_names(); default: %(default)s)")
        return
    p.add_argument("--solvers", type=solver_list, default=default, metavar="NAMES",
                   help="comma-separated QP back ends among wbc.solvers.backend_names(), or 'all' (default: %(default)s)")


def add_formulations(p: argparse.ArgumentParser, default: str = "all") -> None:
    p.add_argument("--formulations", type=name_list(FORMULATIONS, "formulation"), default=default, metavar="NAMES",
                   help="full (τ kept in the QP), eliminated (τ eliminated), a comma-separated list, or 'all' "
                        "(default: %(default)s)")


def add_paths(p: argparse.ArgumentParser, default: str = "all") -> None:
    p.add_argument("--paths", type=name_list(PATHS, "path"), default=default, metavar="NAMES",
                   help="python (the pure-Python tick), native (the compiled one; skipped, saying why, when "
                        "wbc._native is not built), a comma-separated list, or 'all' (default: %(default)s)")


def add_out(p: argparse.ArgumentParser, default: Path) -> None:
    p.add_argument("--out", type=output_folder(), default=str(default), metavar="DIR",
                   help="folder of the JSON and markdown results (created if missing; default: %(default)s)")


def add_cache(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-cache", action="store_true",
                   help="record every trajectory afresh instead of reusing out/bench/states/ (default: reuse)")


def check_rounds(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """--rounds may not exceed --ticks (each round times at least one tick)."""
    if args.rounds > args.ticks:
        parser.error(f"argument --rounds: invalid value {args.rounds}: need at most --ticks ({args.ticks}): "
                     "each round times at least one tick")
