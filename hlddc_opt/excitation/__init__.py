"""Excitation signals and experiment plans for a design at a sampling period T.

An experiment for the toolbox has a job the textbooks' experiments do not: its data
feed a sampled-data design at a given controller period T, whose exact target and
tracking objective need the plant well beyond the controller's Nyquist frequency
π/T (:data:`hlddc_opt.defaults.TRACKING_COVERAGE` times it, at least), with a noise
level per frequency. This module gives

* :func:`multisine`: a periodic sum of sines on the DFT grid of one period (the
  excited lines are DFT bins, so that a period holds an integer number of cycles of
  every line and the estimate is leakage-free), log-spaced lines, random or
  Schroeder phases, the crest factor reported and optionally lowered by clipping
  iterations; several inputs as orthogonal multisines over as many experiments;
* :func:`chirp`: a swept sine (an arbitrary, non-periodic excitation, for Welch's
  estimate);
* :func:`experiment_plan`: what an experiment for a design at T needs (the
  experiment's period Ts = T/N, the band, the period length, the number of
  periods, the duration) and why, as an :class:`ExperimentPlan`;
* :func:`simulate_zoh`: the exact samples of a continuous plant driven through a
  zero-order hold at Ts (delays included, also fractional ones), to try a plan
  before running it.

The estimator that reads such experiments is :func:`hlddc_opt.estimate_frequency_data`.

References
----------
R. Pintelon and J. Schoukens, *System Identification: A Frequency Domain Approach*,
2nd ed., Wiley-IEEE Press, 2012, ch. 2 and 5 (periodic excitations, multisines, the
crest factor). M. R. Schroeder, "Synthesis of low-peak-factor signals and binary
sequences with low autocorrelation", IEEE Trans. Inf. Theory 16(1), 1970.
E. Van der Ouderaa, J. Schoukens and J. Renneboog, "Peak factor minimization using a
time-frequency domain swapping algorithm", IEEE Trans. Instrum. Meas. 37(1), 1988.
T. Dobrowiecki, J. Schoukens and P. Guillaume, "Optimized excitation signals for
MIMO frequency response function measurements", IEEE Trans. Instrum. Meas. 55(6),
2006 (orthogonal multisines).
"""

from __future__ import annotations

from ._plan import DEFAULT_COVERAGE, ExperimentPlan, experiment_plan
from ._samples import _write_sample_experiments as _write_sample_experiments
from ._signals import Excitation, chirp, crest_factor, fold_lines, multisine
from ._simulation import simulate_zoh

__all__ = [
    "DEFAULT_COVERAGE",
    "Excitation",
    "ExperimentPlan",
    "chirp",
    "crest_factor",
    "experiment_plan",
    "fold_lines",
    "multisine",
    "simulate_zoh",
]
