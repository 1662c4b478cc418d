"""Parameter uncertainty: the joint distribution of the fitted parameters, the identifiability
of a test design, and leave-one-out predictive checks (docs/uncertainty.md).

- :mod:`fwav_ident.uncertainty.distribution`: per sub-model blocks (mean, covariance, profile
  likelihoods, priors) read from the parameter files;
- :mod:`fwav_ident.uncertainty.sampler`: seeded quasi-random draws of the joint distribution and
  the ``evaluate(params) -> outputs`` hook that the propagation plugs into;
- :mod:`fwav_ident.uncertainty.fisher`: Fisher information of a fit's residual, rank, condition
  number and the parameter combinations the logs cannot separate;
- :mod:`fwav_ident.uncertainty.problems`: each model's residual rebuilt from its logs (for the
  Fisher check and the held-out refits);
- :mod:`fwav_ident.uncertainty.heldout`: leave-one-log-out refits and their prediction errors.
"""
