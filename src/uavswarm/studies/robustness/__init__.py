"""``uavswarm robustness``: the paper's claims along sensing, delay, drop and loss axes."""
