"""Reproduction of the paper's simulation section: experiments, verdicts, figures, report.

The paper's Section 5 is missing from our copy, so every experiment here is *ours*
(``docs/results.md``).  One module per concern:

* :mod:`.common` -- the size profile and the sweep-engine plumbing;
* :mod:`.claim1` ... :mod:`.claim4` -- each claim's experiments, pure functions of a profile
  (and a Dask client for the sweeps) returning plain numbers and arrays;
* :mod:`.convergence` -- the step-size checks (``n_sub`` and ``Tc``);
* :mod:`.verdicts` -- the thresholds and the verdicts;
* :mod:`.plots` -- the figures;
* :mod:`.prose` and :mod:`.report` -- the results page, rendered from ``summary.json`` by a
  Jinja2 template with every comparison computed from the numbers;
* :mod:`.steps` -- the steps of a run, each a function of the shared run state;
* :mod:`.pipeline` -- :func:`run_all` and :func:`write_docs`.

Statistics (mean and Student-t interval, paired comparisons) live in :mod:`uavswarm.stats`.
"""

from uavswarm.studies.results.pipeline import run_all, write_docs

__all__ = ["run_all", "write_docs"]
