"""Studies built on runs and sweeps: the baseline comparison, robustness, realism,
Proposition 1 and the paper's claims (``results``)."""
