"""Sample data files shipped with the package: the examples' plants, measured widely.

Each file is the frequency response of one of the examples
(:mod:`hlddc_opt.examples`) as a user measures it, far past the Nyquist frequency of
its sampling period, computed from the model (``ex.measured_data(n)``, no noise):
the note's two plants with 2000 log-spaced points over [0.01, 10⁴] rad/s, columns
``omega,re,im`` (the data of ``hlddc demo``); the 2 × 2 quadruple tank with 1000
over [10⁻⁴, 10³] rad/s in long form, ``omega,output,input,re,im`` (one row per
frequency, output and input). The ``#`` comment lines at the top say what the
plant is and which reference model, sampling period and order to design with.

========================  ==============================  ==================
name                      file                            design with
========================  ==============================  ==================
``dc-motor``              ``dc_motor.csv``                T = 0.9 s, order 2
``flexible-transmission`` ``flexible_transmission.csv``   T = 0.02 s, order 8
``quadruple-tank``        ``quadruple_tank.csv``          T = 1 s, order 6
========================  ==============================  ==================

From Python, :func:`path` gives a file's path (found with :mod:`importlib.resources`,
so it works from an installed wheel too); from the command line,
``--data sample:dc-motor`` reads it and ``hlddc samples`` lists them::

    hlddc design --data sample:dc-motor --reference "second-order wn=1 zeta=1" \\
        --sampling-time 0.9 --order 2

The files are written by :func:`_write_all` (for maintainers: after a change of
an example, ``python -c "import hlddc_opt.samples as s; s._write_all()"``);
``tests/test_io.py`` checks that they are still the examples' data.

Sample experiments
------------------
Time series, as an experiment records them, for :func:`hlddc_opt.estimate_frequency_data`
and ``hlddc estimate`` (:data:`EXPERIMENTS`, in the ``experiments/`` directory):

==========================  ==================================  ======================
name                        file                                what
==========================  ==================================  ======================
``dc-motor-experiment``     ``experiments/dc_motor_multisine``  the DC motor under a
                            ``.csv``                            multisine, 1 % noise
==========================  ==================================  ======================

Columns ``t,u,y`` (time in s, the held input, the output read just before the hold
switches), ``#`` lines saying how the record was made and the commands that estimate
and design from it; ``--time-series sample:dc-motor-experiment`` reads it.
:func:`experiment_path` gives its path. It is written by
``hlddc_opt.excitation._write_sample_experiments()`` (an exact ZOH simulation of the
example's plant, :func:`hlddc_opt.simulate_zoh`, seeded noise);
``tests/test_excitation.py`` checks that it still is.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import NamedTuple

__all__ = [
    "EXPERIMENTS",
    "SAMPLES",
    "ExperimentSample",
    "Sample",
    "experiment_names",
    "experiment_path",
    "listing",
    "names",
    "path",
    "resolve",
]

#: Points of each sample file (those of ``hlddc demo``).
POINTS = 2000


class Sample(NamedTuple):
    """One sample data file and how to design with it.

    Parameters
    ----------
    name : str
        Its name (that of the example in :mod:`hlddc_opt.examples` and ``hlddc demo``).
    filename : str
        The CSV file in this package.
    reference : str
        Reference model M as a ``--reference`` specification (:mod:`hlddc_opt.specs`).
    sampling_time : float
        Sampling period T (s) of the note.
    order : int
        Controller order of the note (McMillan degree for MIMO).
    points : int
        Number of frequencies in the file.
    method : str or None
        ``--method`` to design with (None: the default).
    """

    name: str
    filename: str
    reference: str
    sampling_time: float
    order: int
    points: int = POINTS
    method: str | None = None


#: The sample files by name.
SAMPLES: dict[str, Sample] = {
    "dc-motor": Sample("dc-motor", "dc_motor.csv", "second-order wn=1 zeta=1", 0.9, 2),
    "flexible-transmission": Sample(
        "flexible-transmission",
        "flexible_transmission.csv",
        "[100, -26059, 2166900.8, -73859390.84, 898952814]/[1, 280.59, 26980.808, "
        "1198033.0684, 25928307.108, 253649953.64, 898952814]",
        0.02,
        8,
    ),
    "quadruple-tank": Sample(
        "quadruple-tank",
        "quadruple_tank.csv",
        "diag(second-order wn=0.1 zeta=1)",
        1.0,
        6,
        points=1000,
        method="loewner",
    ),
}


class ExperimentSample(NamedTuple):
    """One sample experiment (a time series) and how to estimate and design from it.

    Parameters
    ----------
    name : str
        Its name (``--time-series sample:NAME``).
    filename : str
        The CSV file in ``experiments/``.
    example : str
        The example whose plant was simulated (:mod:`hlddc_opt.examples`).
    experiment_sampling_time : float
        The experiment's period Ts (s).
    periods : int
        Periods of the multisine in the record, the first dropped as transient.
    lines : int
        Lines asked of the multisine (log-spaced; fewer distinct DFT bins at the bottom).
    band : tuple of float
        The multisine's band (rad/s).
    noise : float
        Output noise, relative to the RMS of the noise-free output (white, Gaussian).
    seed : int
        Seed of the phases and of the noise.
    reference : str
        Reference model to design with (a ``--reference`` specification).
    sampling_time : float
        The controller's period T (s).
    order : int
        Controller order.
    """

    name: str
    filename: str
    example: str
    experiment_sampling_time: float
    periods: int
    lines: int
    band: tuple[float, float]
    noise: float
    seed: int
    reference: str
    sampling_time: float
    order: int


#: The sample experiments by name.
EXPERIMENTS: dict[str, ExperimentSample] = {
    "dc-motor-experiment": ExperimentSample(
        "dc-motor-experiment",
        "dc_motor_multisine.csv",
        "dc-motor",
        0.045,
        5,
        60,
        (0.1, 5 * 3.141592653589793 / 0.9),
        0.01,
        2026,
        "second-order wn=1 zeta=1",
        0.9,
        2,
    ),
}


def experiment_names() -> list[str]:
    """The names of the sample experiments.

    Returns
    -------
    list of str

    Examples
    --------
    >>> import hlddc_opt.samples
    >>> hlddc_opt.samples.experiment_names()
    ['dc-motor-experiment']
    """
    return list(EXPERIMENTS)


def experiment_path(name: str) -> Path:
    """The path of a sample experiment's time series.

    Parameters
    ----------
    name : str
        ``"dc-motor-experiment"`` (or its file name).

    Returns
    -------
    pathlib.Path
        Readable by :func:`hlddc_opt.io.read_time_series`.

    Raises
    ------
    ValueError
        For an unknown name.

    Examples
    --------
    >>> import hlddc_opt.samples
    >>> from hlddc_opt.io import read_time_series
    >>> ts = read_time_series(hlddc_opt.samples.experiment_path("dc-motor-experiment"))
    >>> sorted(ts.columns), ts.sampling_time, ts.samples
    (['t', 'u', 'y'], 0.045, 7000)
    """
    if not isinstance(name, str):
        raise TypeError(f"`name` must be a str, got {type(name).__name__}.")
    key = _key(name)
    hits = [e for e in EXPERIMENTS.values() if key in (e.name, _key(e.filename))]
    if not hits:
        raise ValueError(
            f"`name` must be one of {experiment_names()} (a sample experiment), got {name!r}."
        )
    return Path(str(resources.files(__name__).joinpath("experiments", hits[0].filename)))


def names() -> list[str]:
    """The names of the sample files.

    Returns
    -------
    list of str

    Examples
    --------
    >>> import hlddc_opt.samples
    >>> hlddc_opt.samples.names()
    ['dc-motor', 'flexible-transmission', 'quadruple-tank']
    """
    return list(SAMPLES)


def _key(name: str) -> str:
    return name.strip().lower().removesuffix(".csv").replace("_", "-")


def _sample(name: str) -> Sample:
    if not isinstance(name, str):
        raise TypeError(f"`name` must be a str, got {type(name).__name__}.")
    key = _key(name)
    if key not in SAMPLES:
        raise ValueError(f"`name` must be one of {names()} (a sample data file), got {name!r}.")
    return SAMPLES[key]


def path(name: str) -> Path:
    """The path of a sample data file.

    Parameters
    ----------
    name : str
        ``"dc-motor"`` or ``"flexible-transmission"`` (the file names
        ``"dc_motor.csv"``, ``"flexible_transmission.csv"`` are accepted too).

    Returns
    -------
    pathlib.Path
        The installed file, readable by :func:`hlddc_opt.io.read_frequency_data`.

    Raises
    ------
    ValueError
        For an unknown name.

    Examples
    --------
    >>> import hlddc_opt as ho
    >>> import hlddc_opt.samples
    >>> data = ho.io.read_frequency_data(hlddc_opt.samples.path("dc-motor"))
    >>> data.nfreq, float(data.omega[0]), float(data.omega[-1])
    (2000, 0.01, 10000.0)
    """
    sample = _sample(name)
    # a package directory on disk (setuptools installs package data as files)
    return Path(str(resources.files(__name__).joinpath(sample.filename)))


def resolve(data: str) -> str:
    """A ``--data`` (or ``--time-series``) value: the sample file for ``sample:NAME``, else `data`.

    Parameters
    ----------
    data : str
        A path, or ``sample:NAME`` (a file of that name takes precedence).

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For ``sample:NAME`` with an unknown NAME.

    Examples
    --------
    >>> import hlddc_opt.samples
    >>> hlddc_opt.samples.resolve("sample:dc-motor").endswith("dc_motor.csv")
    True
    >>> hlddc_opt.samples.resolve("plant.csv")
    'plant.csv'
    """
    if not data.startswith("sample:") or Path(data).exists():
        return data
    name = data.removeprefix("sample:")
    if _key(name) in EXPERIMENTS:
        return str(experiment_path(name))
    if _key(name) not in SAMPLES:
        known = ", ".join(f"sample:{n}" for n in [*names(), *experiment_names()])
        raise ValueError(f"{data}: no such sample data file; known: {known} (hlddc samples).")
    return str(path(name))


def listing() -> str:
    """Each sample's ``sample:NAME``, its path and the commands that use it.

    Returns
    -------
    str
        What ``hlddc samples`` prints.
    """
    lines = []
    for s in SAMPLES.values():
        lines.append(f"sample:{s.name}  {path(s.name)}")
        lines.append(f"    {_command(s)}")
    lines.append("sample experiments (time series):")
    for e in EXPERIMENTS.values():
        lines.append(f"sample:{e.name}  {experiment_path(e.name)}")
        lines.extend(f"    {c}" for c in _experiment_commands(e))
    return "\n".join(lines)


def _experiment_commands(e: ExperimentSample) -> list[str]:
    """The ``hlddc estimate`` and ``hlddc design`` commands of a sample experiment."""
    out = f"{e.example.replace('-', '_')}_data.csv"
    return [
        f"hlddc estimate --time-series sample:{e.name} --periods {e.periods} --out {out}",
        f'hlddc design --data {out} --reference "{e.reference}" '
        f"--sampling-time {e.sampling_time:g} --order {e.order}",
    ]


def _command(s: Sample) -> str:
    """The ``hlddc design`` command of a sample."""
    return (
        f'hlddc design --data sample:{s.name} --reference "{s.reference}" '
        f"--sampling-time {s.sampling_time:g} --order {s.order}"
        + (f" --method {s.method}" if s.method else "")
    )


def _header(sample: Sample, description: str, plant: str, band: tuple[float, float]) -> list[str]:
    n = sample.points
    whose = "the note's reference M" if sample.method is None else "the example's reference M"
    return [
        f"hlddc_opt sample data '{sample.name}': {description}",
        f"plant P(s) = {plant}",
        f"computed from the model: hlddc_opt.examples.{sample.name.replace('-', '_')}()"
        f".measured_data({n}), {n} log-spaced points in [{band[0]:g}, {band[1]:g}] "
        "rad/s, no noise",
        f"design with {whose}, T = {sample.sampling_time:g} s, order {sample.order}:",
        f"  {_command(sample)}",
    ]


def _write_all(directory: str | Path | None = None) -> list[Path]:
    """Write every sample file into `directory` (default: this package's directory)."""
    # the examples load python-control: only when the files are (re)written
    from ..examples import dc_motor, flexible_transmission, quadruple_tank
    from ..io import write_frequency_data_csv

    plants = {
        "dc-motor": (dc_motor(), "0.01/(0.005 s^2 + 0.06 s + 0.1001)"),
        "flexible-transmission": (
            flexible_transmission(),
            "0.03616 (s - 140.5)(s - 40)^3 / ((s^2 + 1.071 s + 157.9)(s^2 + 3.172 s + 1936))",
        ),
        "quadruple-tank": (
            quadruple_tank(),
            "Johansson's quadruple tank at P-, 2x2: [[2.61/(1 + 62.7 s), 1.49/((1 + 23.9 s)"
            "(1 + 62.7 s))], [1.42/((1 + 30.0 s)(1 + 90.3 s)), 2.84/(1 + 90.3 s)]]",
        ),
    }
    out_dir = Path(__file__).parent if directory is None else Path(directory)
    written = []
    for name, (ex, plant) in plants.items():
        sample = SAMPLES[name]
        out = out_dir / sample.filename
        write_frequency_data_csv(
            out,
            ex.measured_data(sample.points),
            comment=_header(sample, ex.description, plant, ex.measured_band),
        )
        written.append(out)
    return written
