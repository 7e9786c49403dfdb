"""The flags the scripts share and the checks of their values, so that every script refuses a bad argument
the same way and before any work: argparse's error (usage, then ``argument --NAME: ...`` naming the value
and what is allowed; exit status 2).

A script builds its parser with ``script_parser`` (or ``scenario_parser``: the standard flags of a contact
scenario), adds its own flags with the ``type=`` checks below (one per kind of value: ``duration``,
``positive_float``, ``positive_int``, ``nonnegative_int``, ``number_list``, ``name_list``, ``controllers``,
``scenario_list``, ``solver_name``, ``output_file``, ``output_folder``, ``existing_folder``, ``host_name``), and
parses with ``parse``, which also runs the checks that involve several flags and then creates the output folders
(``OUTPUT_RULE``), all before the first run.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import os
import re
import textwrap
from pathlib import Path
from typing import Callable, Iterable

from wbc.hybrid import COMPARED_NAMES, CONTROLLER_NAMES
from wbc.hybrid.scenario import UNCERTAINTIES, Variant

CONTROL_TICK = 1e-3  # s: the scripts' control period; a run has at least one tick
LOOPBACK = "127.0.0.1"  # wbc.view's default: the live page is served to this machine only
OUTPUT_RULE = ("Output paths: a missing folder in an output path is created, after every argument has been "
               "checked and before the first run; a path that is an existing folder, that lies under a file or "
               "in a folder this user cannot write, is refused (exit status 2) before any work.")
PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


# -- the parser ------------------------------------------------------------------------------------------
class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """The module docstring as written (its examples keep their lines), and wider help columns."""

    def __init__(self, prog: str):
        super().__init__(prog, max_help_position=32, width=110)


def script_parser(doc: str, epilog: str | None = OUTPUT_RULE) -> argparse.ArgumentParser:
    """An argument parser whose ``--help`` shows ``doc`` (the script's docstring, whole) and ``epilog``
    (by default the output-path rule)."""
    return argparse.ArgumentParser(description=doc.strip(), epilog=textwrap.fill(epilog, 106) if epilog else None,
                                   formatter_class=HelpFormatter)


# -- one check per kind of value (argparse ``type=`` functions) --------------------------------------------
def _finite(text: str) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def duration(minimum: float = CONTROL_TICK) -> Callable[[str], float]:
    """``type=`` for a run length: a finite number of seconds, at least ``minimum`` (one control tick)."""

    def check(text: str) -> float:
        value = _finite(text)
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(
                f"invalid value {text!r}: need a finite number of seconds, at least {minimum:g} s (one control tick)")
        return value

    check.__name__ = "duration"
    return check


def positive_float(unit: str = "") -> Callable[[str], float]:
    """``type=`` for a finite number > 0 (``unit`` is named in the message)."""
    return _bounded_float(lambda v: v > 0, f"a finite number > 0{f' ({unit})' if unit else ''}")


def nonnegative_float(unit: str = "") -> Callable[[str], float]:
    """``type=`` for a finite number >= 0."""
    return _bounded_float(lambda v: v >= 0, f"a finite number >= 0{f' ({unit})' if unit else ''}")


def finite_float(unit: str = "") -> Callable[[str], float]:
    """``type=`` for any finite number."""
    return _bounded_float(lambda v: True, f"a finite number{f' ({unit})' if unit else ''}")


def _bounded_float(ok: Callable[[float], bool], allowed: str) -> Callable[[str], float]:
    def check(text: str) -> float:
        value = _finite(text)
        if value is None or not ok(value):
            raise argparse.ArgumentTypeError(f"invalid value {text!r}: need {allowed}")
        return value

    check.__name__ = "number"
    return check


def number_list(ok: Callable[[float], bool], allowed: str, order: str = "given"
                ) -> Callable[[str], tuple[float, ...]]:
    """``type=`` for a comma-separated list of finite numbers that each pass ``ok``, duplicates dropped, in the
    order given, ``"ascending"`` or ``"descending"``; ``allowed`` names them and their range, e.g. ``"tilts (deg,
    |a| <= 45)"`` (the error: ``invalid value ITEM in TEXT: need a comma-separated list of ALLOWED``)."""
    if order not in ("given", "ascending", "descending"):
        raise ValueError(f"order must be 'given', 'ascending' or 'descending', got {order!r}")

    def parse_list(text: str) -> tuple[float, ...]:
        values = []
        for item in (s.strip() for s in text.split(",")):
            value = _finite(item)
            if value is None or not ok(value):
                raise argparse.ArgumentTypeError(f"invalid value {item!r} in {text!r}: need a comma-separated list "
                                                 f"of {allowed}")
            values.append(value)
        unique = tuple(dict.fromkeys(values))
        return unique if order == "given" else tuple(sorted(unique, reverse=order == "descending"))

    parse_list.__name__ = "list"
    return parse_list


def positive_int(text: str) -> int:
    """``type=`` for a whole number >= 1."""
    try:
        value = int(text)
    except (TypeError, ValueError):
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: need a whole number >= 1")
    return value


def nonnegative_int(text: str) -> int:
    """``type=`` for a whole number >= 0."""
    try:
        value = int(text)
    except (TypeError, ValueError):
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: need a whole number >= 0")
    return value


class ControllerSelection(str):
    """What ``controllers`` returns: the argument as given (a ``str``), with ``names`` (the controllers to
    run, in order) and ``list`` (True for ``list``: print the names and exit)."""

    names: tuple[str, ...]
    list: bool


def controllers(known: Iterable[str] = CONTROLLER_NAMES, compared: Iterable[str] = COMPARED_NAMES,
                all_means: str = "qp and every model-based law", several: bool = True
                ) -> Callable[[str], ControllerSelection]:
    """``type=`` for ``--controller``: one of ``known``, a comma-separated list of them, ``all`` (the
    ``compared`` ones: ``all_means``) or ``list``; with ``several=False``, one name or ``list`` only."""
    known, compared = tuple(known), tuple(compared)
    allowed = (f"a comma-separated list of them, 'all' ({all_means}) or 'list' (print the names)" if several
               else "or 'list' (print the names); one controller only")

    def check(text: str) -> ControllerSelection:
        word = text.strip()
        if word == "all" and several:
            names = compared
        elif word == "list":
            names = ()
        else:
            names = tuple(n.strip() for n in word.split(",") if n.strip())
            unknown = [n for n in names if n not in known]
            if unknown or not names or (not several and len(names) > 1):
                if unknown:
                    what = f"unknown controller{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}"
                else:
                    what = f"{'one controller only, not' if names else 'no controller in'} {text!r}"
                raise argparse.ArgumentTypeError(f"{what}; choose from {', '.join(known)}, {allowed}")
        selection = ControllerSelection(text)
        selection.names, selection.list = tuple(dict.fromkeys(names)), word == "list"
        return selection

    check.__name__ = "controller"
    return check


def name_list(known: Iterable[str], what: str, all_means: str | None = None) -> Callable[[str], list[str]]:
    """``type=`` for a comma-separated list of names among ``known`` (or ``all``: every one of them)."""
    known = tuple(known)

    def check(text: str) -> list[str]:
        if text.strip() == "all":
            return list(known)
        names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
        unknown = [n for n in names if n not in known]
        if unknown or not names:
            raise argparse.ArgumentTypeError(
                f"invalid value {text!r}: unknown {what} {(unknown[0] if unknown else text)!r}; need a comma-separated "
                f"list of {', '.join(known)}, or 'all'{f' ({all_means})' if all_means else ''}")
        return names

    check.__name__ = what
    return check


def scenario_list(known: Iterable[str]) -> Callable[[str], list[str]]:
    """``type=`` for a comma-separated list of scenario names among ``known``."""
    known = tuple(known)

    def check(text: str) -> list[str]:
        names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
        unknown = [n for n in names if n not in known]
        if unknown or not names:
            raise argparse.ArgumentTypeError(f"unknown scenario {(unknown[0] if unknown else text)!r}; choose "
                                             f"from {', '.join(known)} (a comma-separated list of them)")
        return names

    check.__name__ = "scenarios"
    return check


def solver_names() -> list[str]:
    """The QP back ends on this machine (``wbc.solvers.backend_names``)."""
    from wbc.solvers import backend_names  # imports qpsolvers: only when a solver is named

    return backend_names()


def solver_name(text: str) -> str:
    """``type=`` for a QP back end of ``wbc.solvers.backend_names()``."""
    names = solver_names()
    if text not in names:
        raise argparse.ArgumentTypeError(f"unknown QP back end {text!r}; choose from {', '.join(names)}")
    return text


def solver_list(text: str) -> list[str]:
    """``type=`` for ``all`` or a comma-separated list of QP back ends."""
    names = solver_names()
    if text.strip() == "all":
        return names
    chosen = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    unknown = [n for n in chosen if n not in names]
    if unknown or not chosen:
        raise argparse.ArgumentTypeError(f"unknown QP back end {(unknown[0] if unknown else text)!r}; choose from "
                                         f"{', '.join(names)}, a comma-separated list of them, or 'all'")
    return chosen


class _Output:
    """Base of the output-path checks: ``parse`` finds the flags that take one by their ``type``."""

    folder = False

    def _check_place(self, text: str, path: Path) -> None:
        ancestor = path.parent if not self.folder else path
        while not ancestor.exists():
            if ancestor == ancestor.parent:
                break
            ancestor = ancestor.parent
        if ancestor.exists() and not ancestor.is_dir():
            raise argparse.ArgumentTypeError(f"invalid path {text!r}: {str(ancestor)!r} is a file, not a folder")
        if ancestor.is_dir() and not os.access(ancestor, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"invalid path {text!r}: cannot write in the folder {str(ancestor)!r}")


class output_file(_Output):
    """``type=`` for a file to write: not an existing folder, in a folder that exists or can be created, with
    one of ``suffixes`` if given (``what`` names them in the message)."""

    def __init__(self, suffixes: Iterable[str] | None = None, what: str | None = None):
        self.suffixes = tuple(s.lower() for s in suffixes) if suffixes else None
        self.what = what
        self.__name__ = "path"

    def __call__(self, text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError("invalid path '': need a file path")
        path = Path(text)
        if self.suffixes and path.suffix.lower() not in self.suffixes:
            kind = f" ({self.what})" if self.what else ""
            raise argparse.ArgumentTypeError(f"invalid path {text!r}: need a file name ending in "
                                             f"{' or '.join(self.suffixes)}{kind}")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"invalid path {text!r}: it is a folder; need a file path")
        if path.exists() and not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f"invalid path {text!r}: the file exists and cannot be written")
        self._check_place(text, path)
        return text


class output_folder(_Output):
    """``type=`` for a folder to write files in: an existing folder, or one that can be created."""

    folder = True

    def __init__(self):
        self.__name__ = "folder"

    def __call__(self, text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError("invalid folder '': need a folder path")
        path = Path(text)
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"invalid folder {text!r}: it is a file; need a folder")
        self._check_place(text, path)
        return text


def existing_folder(text: str) -> str:
    """``type=`` for a folder to read from: it must exist."""
    if not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"invalid folder {text!r}: need an existing folder "
                                         f"({'it is a file' if Path(text).exists() else 'it does not exist'})")
    return text


_HOST_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")


def host_name(text: str) -> str:
    """``type=`` for ``--view-host``: an IP address or a host name."""
    try:
        ipaddress.ip_address(text)
        return text
    except ValueError:
        pass
    if text and len(text) <= 253 and all(_HOST_LABEL.match(label) for label in text.rstrip(".").split(".")):
        return text
    raise argparse.ArgumentTypeError(f"invalid value {text!r}: need an IP address ({LOOPBACK}: this machine only; "
                                     "0.0.0.0 or '::': every interface) or a host name")


# -- the standard flags ----------------------------------------------------------------------------------
def add_controller_flags(p: argparse.ArgumentParser, default: str = "qp", known: Iterable[str] = CONTROLLER_NAMES,
                         compared: Iterable[str] = COMPARED_NAMES, all_means: str = "qp and every model-based law",
                         list_flag: bool = True) -> None:
    """``--controller NAME|list|all`` (and ``--list``)."""
    p.add_argument("--controller", default=default, metavar="NAME|list|all",
                   type=controllers(known, compared, all_means),
                   help=f"the controller to run: one of {', '.join(known)}; a comma-separated list of them; 'all' "
                        f"({all_means}); or 'list' to print the names and exit (default: %(default)s)")
    if list_flag:
        p.add_argument("--list", action="store_true", help="print the controller names and exit (default: off)")


def add_duration_flag(p: argparse.ArgumentParser, default: float, what: str = "simulated seconds of each run",
                      note: str = "") -> None:
    """``--duration SECONDS``: a finite number of seconds, at least one control tick; ``note`` ends the help."""
    p.add_argument("--duration", type=duration(), default=default, metavar="SECONDS",
                   help=f"{what}, at least {CONTROL_TICK:g} s (one control tick){note} (default: %(default)s)")


def add_solver_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--solver", type=solver_name, default="proxsuite", metavar="NAME",
                   help="QP back end of the qp controller (the closed-form laws solve no QP): one of "
                        "wbc.solvers.backend_names(), i.e. " + ", ".join(solver_names()) + " (default: %(default)s)")


def add_output_flags(p: argparse.ArgumentParser, json: bool = True, log: bool = True, plot: bool = True,
                     record: bool = True, several: str = "one file per controller if several: PATH_<controller>{suffix}"
                     ) -> None:
    """``--json --log --plot --record`` (the files a run writes; none by default).  ``several`` says how the
    per-run files are named (``{suffix}``: the flag's file suffix)."""
    if json:
        p.add_argument("--json", metavar="PATH", type=output_file(),
                       help="write every metric to PATH as strict JSON (null where a metric is undefined) "
                            "(default: not written)")
    if log:
        p.add_argument("--log", metavar="PATH.npz", type=output_file((".npz",), "a NumPy archive"),
                       help=f"save the per-tick log of each run ({several.format(suffix='.npz')}) (default: not written)")
    if plot:
        p.add_argument("--plot", metavar="PATH.png", type=output_file(PLOT_SUFFIXES, "an image format"),
                       help="plot force, motion and torque against the references; the format follows the "
                            f"suffix: {', '.join(PLOT_SUFFIXES)} (default: not written)")
    if record:
        p.add_argument("--record", metavar="PATH.html", type=output_file((".html", ".htm"), "a web page"),
                       help=f"write a self-contained HTML replay of each run ({several.format(suffix='.html')}) "
                            "(default: not written)")


def add_view_flags(p: argparse.ArgumentParser, what: str = "the run") -> None:
    """``--view`` and ``--view-host``."""
    p.add_argument("--view", action="store_true",
                   help=f"watch {what} live in meshcat: starts a local web server and prints its address (no display "
                        "needed); in a terminal, waits for Enter before closing it (default: off)")
    p.add_argument("--view-host", type=host_name, default=None, metavar="ADDRESS",
                   help=f"with --view: the address the live page is served on; {LOOPBACK} is this machine only, "
                        f"0.0.0.0 every interface (the page has no authentication) (default: {LOOPBACK})")


def scenario_parser(description: str, duration: float, *, doc: str | None = None, settle: float | None = None,
                    default_controller: str = "qp", controllers: Iterable[str] = CONTROLLER_NAMES,
                    compared: Iterable[str] = COMPARED_NAMES, solver: bool = True) -> argparse.ArgumentParser:
    """An argument parser with the flags every scenario takes (``--controller NAME|list|all --duration --json
    --log --plot --view --view-host --record --solver --list``), checked as they are parsed.  ``--help``
    shows ``doc`` (the script's docstring) if given, else ``description``; ``settle`` (s), if given, is named
    in --duration's help (metrics measured after it are undefined for a run no longer than it)."""
    p = script_parser(doc if doc is not None else description)
    add_controller_flags(p, default_controller, controllers, compared)
    settle_note = (f"; the metrics are measured after the {settle:g} s settle: a run no longer than that leaves "
                   "them undefined (null)") if settle is not None else ""
    add_duration_flag(p, duration, note=settle_note)
    add_output_flags(p)
    add_view_flags(p)
    if solver:
        add_solver_flag(p)
    return p


# -- parsing ---------------------------------------------------------------------------------------------
def parse(parser: argparse.ArgumentParser, argv=None, check: Callable[[argparse.Namespace], None] | None = None
          ) -> argparse.Namespace:
    """``parser.parse_args(argv)`` (each value checked by its ``type``), then ``finish``."""
    return finish(parser, parser.parse_args(argv), check)


def finish(parser: argparse.ArgumentParser, args: argparse.Namespace,
           check: Callable[[argparse.Namespace], None] | None = None) -> argparse.Namespace:
    """The checks that involve several flags, then the output folders, so that nothing is written unless every
    argument is good: ``--controller list`` sets ``args.list``; ``--view-host`` needs ``--view`` (and defaults
    to 127.0.0.1); ``check(args)`` (the script's own, calling ``parser.error``); no two output flags name the
    same file; then the missing folders of every output path are created (``OUTPUT_RULE``)."""
    selection = getattr(args, "controller", None)
    if isinstance(selection, ControllerSelection) and selection.list:
        args.list = True
    if hasattr(args, "view_host"):
        if args.view_host is not None and not getattr(args, "view", False):
            parser.error(f"argument --view-host: {args.view_host!r} needs --view (it is the address the live view "
                         "is served on)")
        if args.view_host is None:
            args.view_host = LOOPBACK
    if check is not None:
        check(args)
    outputs = [(a, getattr(args, a.dest, None)) for a in parser._actions if isinstance(a.type, _Output)]
    outputs = [(a, v) for a, v in outputs if v]
    seen: dict[Path, str] = {}
    for action, value in outputs:
        key = Path(value).resolve()
        flag = action.option_strings[-1]
        if key in seen:
            parser.error(f"argument {flag}: {value!r} is also the {seen[key]} path; give each output its own path")
        seen[key] = flag
    for action, value in outputs:
        folder = Path(value) if action.type.folder else Path(value).parent
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            parser.error(f"argument {action.option_strings[-1]}: cannot create the folder of {value!r}: {exc}")
    return args


def check_value(parser: argparse.ArgumentParser, flag: str, check: Callable[[str], object], value: str):
    """``check(value)`` (a ``type=`` check) for a value a script derives after parsing (a default that depends
    on another flag); a bad one is ``parser.error`` naming ``flag``, as if it had been given."""
    try:
        return check(value)
    except argparse.ArgumentTypeError as exc:
        parser.error(f"argument {flag}: {exc}")


def selected_controllers(arg, known: Iterable[str] = CONTROLLER_NAMES,
                         compared: Iterable[str] = COMPARED_NAMES) -> list[str]:
    """The controllers --controller asks for: its checked value (``ControllerSelection``), or a raw string
    ('all', one name or a comma-separated list; exits naming the unknown ones)."""
    if isinstance(arg, ControllerSelection):
        return list(arg.names)
    try:
        return list(controllers(known, compared)(arg).names)
    except argparse.ArgumentTypeError as exc:
        raise SystemExit(f"argument --controller: {exc}") from None


# -- the contact scenarios' variant flags ------------------------------------------------------------------
def add_variant_flags(parser: argparse.ArgumentParser) -> None:
    """The contact scenarios' variants: force profile, model uncertainty, force sensing, decoupling pairs."""
    parser.add_argument("--profile", choices=("nominal", "motion_only"), default="nominal",
                        help="nominal: the scenario's force profile; motion_only: the motion references with the "
                             "smallest force that keeps the contact (default: %(default)s)")
    parser.add_argument("--uncertainty", choices=UNCERTAINTIES, default="none",
                        help="none: exact models; masses: ±20 %% link masses in the controller's model; payload: "
                             "0.5 kg at the tool that the controller does not know; surface: the real surface 5 mm "
                             "farther than believed (default: %(default)s)")
    parser.add_argument("--force-feedback", action="store_true",
                        help="close PI force loops on MuJoCo's measured contact force (default: off, feed-forward)")
    parser.add_argument("--law-friction", action="store_true",
                        help="the closed-form laws model the surface's kinetic friction as the QP does (their names "
                             "get _friction; the QP is unchanged) (default: off, frictionless laws)")
    parser.add_argument("--coupling", action="store_true",
                        help="also run the paired decoupling tests (force changed only: +5 N; motion changed "
                             "only: 1.5 x faster) and report how far the motion and the force move (default: off)")


def variant_from(args: argparse.Namespace) -> Variant:
    """The ``Variant`` the variant flags ask for."""
    return Variant(motion_only=args.profile == "motion_only", uncertainty=args.uncertainty,
                   force_feedback=args.force_feedback, law_friction=getattr(args, "law_friction", False))
