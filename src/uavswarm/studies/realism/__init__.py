"""What a real vehicle changes: the paper's claims 1 and 4 and the four effects of issue 11 on the
``quad`` plant against the point mass, paired by seed (same initial states).

    python -m uavswarm.studies.realism --out DIR [--seeds 30] [--n-agents 10]
    uavswarm realism --out DIR ...                                  (the same)

writes (each by rename) ``DIR/realism.json`` (every number), ``DIR/realism.md`` (the
tables, verdicts computed from the numbers) and ``DIR/realism-signals.png`` (command and ``s``
of one UAV, point mass vs quadrotor, same seed).  Runs: the cruise stage alone
(``paper-cruise``, ``cruise_duration`` s, tail = second half) for CL-RCO and the exponential
law on both plants (claim 1); the paper mission (150 s) on both plants (claim 4 and the
effects), then on ``quad`` with each option.

:mod:`~uavswarm.studies.realism.study` runs it and gives the verdicts,
:mod:`~uavswarm.studies.realism.report` writes it; :func:`main` is the command line.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uavswarm.io.sections import quoted_command
from uavswarm.studies.realism.report import load, plot_signals, render, section, words, write
from uavswarm.studies.realism.study import (
    LABEL,
    OPTIONS,
    PLANTS,
    claim1,
    claim4,
    cruise_case,
    dominant_frequency,
    mission_case,
    run_study,
)

__all__ = ["LABEL", "OPTIONS", "PLANTS", "claim1", "claim4", "cruise_case",
           "dominant_frequency", "load", "main", "mission_case", "plot_signals", "render",
           "run_study", "section", "words", "write"]


DESCRIPTION = "What a real vehicle changes: claims 1 and 4 on the quad plant vs the point mass."
"""The command line's one-line description."""


def main(argv: list[str] | None = None) -> None:
    """Run the study with the options of ``argv`` (see the module docstring), write its files
    (and the ``docs/results.md`` section with ``--docs``) and print the section."""
    ap = argparse.ArgumentParser(description=DESCRIPTION)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--option-seeds", type=int, default=None)
    ap.add_argument("--n-agents", type=int, default=10)
    ap.add_argument("--cruise-duration", type=float, default=40.0)
    ap.add_argument("--docs", type=Path, default=None)
    a = ap.parse_args(argv)
    s = run_study(a.seeds, a.n_agents, a.cruise_duration, a.option_seeds)
    write(s, a.out, quoted_command(["realism", *(argv or [])]), a.docs)
    print(section(s, "uavswarm realism"))
