"""Studies as plans of independent runs: what ``scenarios/sampling.py``, ``unknown_surface.py`` and ``friction.py``
share, and how ``scenarios/claims.py`` runs several of them in one process pool.

A ``StudyPlan`` is a list of ``wbc.campaign.Job`` (one closed-loop run each), the picklable ``runner`` that runs
one of them (``runner(job)`` -> a result), and ``assemble(outcomes)``, which turns the results (keyed by
``job.key``) into the study's JSON.  ``execute`` runs the jobs of one or several plans on a backend of
``wbc.campaign`` (this process, or joblib's process pool: every core by default) and assembles each.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from scenarios.cli.output import progress
from wbc.campaign import Job, LocalPool, Serial
from wbc.hybrid import make_controller


@dataclass
class StudyPlan:
    """The runs of one study: ``jobs``, the picklable ``runner`` of one job, ``assemble(outcomes by job key)`` ->
    the study's results; ``name`` labels the progress lines."""

    name: str
    jobs: list[Job]
    runner: Callable[[Job], Any]
    assemble: Callable[[Mapping[tuple, Any]], dict]


@dataclass(frozen=True)
class Dispatch:
    """Runs a job of any of several plans: the job's ``scenario`` is the plan's index, its params the plan's own
    job (picklable: the process pool sends it to its workers)."""

    runners: tuple

    def __call__(self, job: Job) -> Any:
        return self.runners[int(job.scenario)](Job(**job.params["job"]))


def refusals(names: Sequence[str], task, solver: str = "proxsuite") -> dict[str, str]:
    """The controllers among ``names`` that cannot express ``task`` (a ``HybridTask``): name -> the reason
    ``make_controller`` gives when it refuses (a law that cannot pose a scenario says so at construction)."""
    refused = {}
    for name in names:
        try:
            make_controller(name, task, solver=solver)
        except ValueError as exc:
            refused[name] = str(exc)
    return refused


def execute(plans: Sequence[StudyPlan], workers: int | None = None, serial: bool = False,
            quiet: bool = False) -> list[dict]:
    """Run every job of ``plans`` (in this process if ``serial`` or ``workers == 1``, else on ``workers`` processes,
    default every core) and return each plan's assembled results.  A job that raises stops the study."""
    tagged = [Job(str(i), job.controller, job.variant, job.sample, job.seed, {"job": job.describe()})
              for i, plan in enumerate(plans) for job in plan.jobs]
    total = len(tagged)
    if not quiet:
        progress(f"{' + '.join(p.name for p in plans)}: {total} runs on "
                 f"{'1 process' if serial or workers == 1 else f'{workers or LocalPool().workers} workers'}")
    backend = Serial() if serial or workers == 1 else LocalPool(workers)
    outcomes: list[dict] = [{} for _ in plans]
    for j, (job, result) in enumerate(backend.imap_unordered(Dispatch(tuple(p.runner for p in plans)), tagged), 1):
        if isinstance(result, BaseException):
            raise result
        inner = Job(**job.params["job"])
        outcomes[int(job.scenario)][inner.key] = result
        if not quiet and (j % 20 == 0 or j == total):
            progress(f"    {j}/{total}")
    return [plan.assemble(out) for plan, out in zip(plans, outcomes)]
