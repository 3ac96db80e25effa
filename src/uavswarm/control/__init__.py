"""Controllers: cruise SMC, cluster backstepping, plain APF, baselines."""
