"""The sample experiments shipped in ``hlddc_opt/samples/experiments/``, and how they are made.

:func:`_write_sample_experiments` (reached as
``hlddc_opt.excitation._write_sample_experiments()``) writes each CSV from its
recipe in :data:`hlddc_opt.samples.EXPERIMENTS`: the example's plant simulated
exactly under the hold with the plan's multisine, plus seeded noise. Private: a
maintainer's tool, not used by the designs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._plan import experiment_plan
from ._simulation import simulate_zoh


# ================================================================ the samples
def _sample_record(name: str) -> tuple[NDArray, NDArray, NDArray, list[str]]:
    """``t, u, y`` of a sample experiment (:data:`hlddc_opt.samples.EXPERIMENTS`) and its
    comment lines, from the example's plant simulated exactly under the hold."""
    from .. import examples, samples

    e = samples.EXPERIMENTS[name]
    ex = getattr(examples, e.example.replace("-", "_"))()
    rng = np.random.default_rng(e.seed)
    plan = experiment_plan(e.sampling_time, e.band, lines=e.lines, averaged_periods=e.periods - 1)
    if not np.isclose(plan.experiment_sampling_time, e.experiment_sampling_time, rtol=1e-12):
        raise ValueError(f"sample {name!r}: its Ts is not that of its plan.")
    exc = plan.multisine(seed=rng)
    y0 = simulate_zoh(ex.plant, exc.signal, e.experiment_sampling_time)
    y = y0 + e.noise * np.sqrt(np.mean(y0**2)) * rng.standard_normal(y0.size)
    t = np.arange(y.size) * e.experiment_sampling_time
    est, design = samples._experiment_commands(e)
    lines = [
        f"hlddc_opt sample experiment '{e.name}': {ex.description}",
        f"the plant of hlddc_opt.examples.{e.example.replace('-', '_')}() simulated exactly "
        f"under a zero-order hold at Ts = {e.experiment_sampling_time:g} s "
        "(hlddc_opt.simulate_zoh), starting at rest",
        f"input u: a multisine of {exc.lines.size} log-spaced lines in [{exc.omega[0]:.4g}, "
        f"{exc.omega[-1]:.4g}] rad/s ({exc.omega[-1] * e.sampling_time / np.pi:.3g}x the "
        f"Nyquist frequency of T = {e.sampling_time:g} s), random phases, RMS {exc.rms:g}, "
        f"crest factor {exc.crest_factor:.3g}; {e.periods} periods of {exc.period_samples} "
        "samples (the first one: the transient)",
        f"output y = y(kTs-) plus white Gaussian noise of {100 * e.noise:g} % of its RMS "
        f"(seed {e.seed})",
        "estimate, then design (T, reference and order of the example):",
        f"  {est}",
        f"  {design}",
    ]
    return t, exc.signal, y, lines


def _write_sample_experiments(directory: str | None = None) -> list:
    """Write every sample experiment's CSV (default: the package's ``experiments/``)."""
    from pathlib import Path

    from .. import samples

    out_dir = (
        Path(samples.__file__).parent / "experiments" if directory is None else Path(directory)
    )
    written = []
    for name, e in samples.EXPERIMENTS.items():
        t, u, y, lines = _sample_record(name)
        rows = [f"{a:.12g},{b:.12g},{c:.12g}" for a, b, c in zip(t, u, y, strict=True)]
        text = "\n".join([*(f"# {x}" for x in lines), "t,u,y", *rows]) + "\n"
        path = out_dir / e.filename
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written
