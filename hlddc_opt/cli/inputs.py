"""The inputs of ``hlddc design`` and ``sweep``: data files, reference, plant models, weights.

:class:`_Inputs` reads the ``--data`` files (``--std`` and ``--unstable-poles`` applied)
and the ``--plant-model`` specs; :func:`_reference` makes ``--reference`` (``auto``: the
admissible reference); :func:`_weights` the hard bounds' weights. The parsers load
python-control, so each is imported when a command runs.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._format import readable
from .errors import CLIError, exc_line

if TYPE_CHECKING:
    import control as ct

    from ..data import FrequencyData


def _per_data(values: list | None, n: int, flag: str) -> list:
    """An option given once for every ``--data``, or once per ``--data`` (in order)."""
    if values is None:
        return [None] * n
    if len(values) == 1:
        return list(values) * n
    if len(values) != n:
        raise CLIError(
            f"{flag} is given {len(values)} times for {n} --data files: give it once (for "
            "every file) or once per --data, in the same order."
        )
    return list(values)


class _Inputs:
    """The data sets of the command (with ``--std`` and ``--unstable-poles`` applied),
    their files, where their std comes from, and the plant models."""

    def __init__(self, args: argparse.Namespace) -> None:
        # python-control is loaded by the parsers: imported when a command runs
        from ..data import FrequencyData
        from ..io import read_frequency_data
        from ..samples import resolve
        from ..specs import parse_plant

        self.files = list(args.data)
        n = len(self.files)
        stds = _per_data(getattr(args, "std", None), n, "--std")
        poles = _per_data(getattr(args, "unstable_poles", None), n, "--unstable-poles")
        self.data: list[FrequencyData] = []
        self.std_source: list[str | None] = []
        for path, std, up in zip(self.files, stds, poles, strict=True):
            d = read_frequency_data(resolve(path), units=args.units)  # or sample:NAME
            source = "file" if d.std is not None else None
            if std is not None or up is not None:
                d = FrequencyData(
                    d.omega,
                    d.response,
                    d.sampling_time,
                    std=d.std if std is None else std,
                    unstable_poles=d.unstable_poles if up is None else up,
                )
                source = f"--std {std:g}" if std is not None else source
            self.data.append(d)
            self.std_source.append(source)
        shapes = {d.shape for d in self.data}
        if len(shapes) > 1:
            listing = ", ".join(f"{f}: {d.shape[0]}x{d.shape[1]}" for f, d in self.items())
            raise CLIError(f"the --data files are plants of different shapes ({listing}).")
        p, m = self.data[0].shape
        if p != m:
            raise CLIError(
                f"{self.files[0]}: the data are {p}x{m} ({p} outputs, {m} inputs); the command "
                "line designs for square plants only (as many inputs as outputs)."
            )
        if p > 1 and getattr(args, "export", None) and "sos" in args.export:
            raise CLIError(
                f"--export sos: second-order sections are a SISO form; the {p}x{p} controller "
                "is exported as its state space (--export c,json)."
            )
        self.size = p
        self.plants = None
        if args.plant_model:
            if len(args.plant_model) != n:
                raise CLIError(
                    f"--plant-model is given {len(args.plant_model)} times for {n} --data "
                    "files: give one model per --data, in the same order."
                )
            self.plants = [parse_plant(spec, size=p) for spec in args.plant_model]

    @property
    def several(self) -> bool:
        return len(self.data) > 1

    @property
    def labels(self) -> list[str]:
        """The plants' names: the files' names (made unique)."""
        names = [Path(f).name if not f.startswith("sample:") else f for f in self.files]
        if len(set(names)) < len(names):
            names = [f"{i + 1}: {nm}" for i, nm in enumerate(names)]
        return names

    def items(self) -> list[tuple[str, FrequencyData]]:
        return list(zip(self.files, self.data, strict=True))

    def plant(self, i: int) -> ct.LTI | None:
        return None if self.plants is None else self.plants[i]

    def design_data(self) -> FrequencyData | list[FrequencyData]:
        """What ``design`` gets: the data set, or the list of them."""
        return list(self.data) if self.several else self.data[0]


def _reference(args: argparse.Namespace, inp: _Inputs, sampling_time: float | None) -> ct.LTI:
    """``--reference SPEC``, or ``auto``: the admissible reference of the first data set
    (:func:`hlddc_opt.admissible_reference`), checked on the others."""
    from ..specs import parse_reference

    auto = args.reference.strip().lower() == "auto"
    bandwidth = getattr(args, "bandwidth", None)
    damping = getattr(args, "damping", None)
    if not auto:
        if bandwidth is not None or damping is not None:
            raise CLIError("--bandwidth and --damping apply to --reference auto.")
        return parse_reference(args.reference, size=inp.size)
    if sampling_time is None:
        raise CLIError(
            "--reference auto needs one sampling period (hlddc design): the reference is "
            "made for the sampled loop at T."
        )
    if bandwidth is None:
        raise CLIError(
            "--reference auto needs --bandwidth W (rad/s): the natural frequency of the "
            "reference's poles."
        )
    if damping is not None and damping > 1:
        raise CLIError(f"--damping must be in (0, 1], got {damping:g}.")
    from ..conditions import admissible_reference, check_interpolation_conditions

    kw = {} if damping is None else {"damping": damping}
    reference = admissible_reference(inp.data[0], bandwidth, sampling_time=sampling_time, **kw)
    for path, d in inp.items()[1:]:
        try:
            check_interpolation_conditions(d, reference, sampling_time)
        except ValueError as exc:
            raise CLIError(
                f"--reference auto, made for {inp.files[0]}, does not suit {path}: {exc_line(exc)}"
            ) from exc
    return reference


def _weight(text: str | None, flag: str) -> Any:
    """A weight option: a nonnegative number, or a continuous model as text."""
    if text is None:
        return None
    try:
        v = float(text)
    except ValueError:
        from ..specs import parse_transfer_function

        return parse_transfer_function(text, require_stable=False, name=flag, size=None)
    if not math.isfinite(v) or v < 0:
        raise CLIError(f"{flag} must be a nonnegative number or a model, got {text!r}.")
    return v


_BOUND_FLAGS = {
    "S": ("sensitivity_weight", "--sensitivity-weight", "|W1 S|"),
    "KS": ("control_weight", "--control-weight", "|W2 K S|"),
    "T": ("complementary_weight", "--complementary-weight", "|W3 T|"),
}


def _weights(args: argparse.Namespace, size: int) -> dict[str, Any]:
    """The hard bounds' weights asked for, by key (``"S"``, ``"KS"``, ``"T"``)."""
    out = {}
    for key, (dest, flag, _) in _BOUND_FLAGS.items():
        w = _weight(getattr(args, dest, None), flag)
        if w is not None:
            out[key] = w
    if out and size > 1:
        raise CLIError("the weight bounds (--sensitivity-weight, ...) are SISO for now.")
    return out


def _print_data(inp: _Inputs, T: float | None) -> None:
    """One line per data file: points, band, std (read or given), unstable poles."""
    import numpy as np

    for path, d, src in zip(inp.files, inp.data, inp.std_source, strict=True):
        line = f"data: {path}, {d.nfreq} points in [{d.omega[0]:.4g}, {d.omega[-1]:.4g}] rad/s"
        if d.std is not None:
            how = "std column read" if src == "file" else f"std from {src}"
            line += (
                f"; {how} (relative std median {readable(float(np.median(d.std)), '.2g')}, "
                f"max {readable(float(np.max(d.std)), '.2g')})"
            )
        if d.unstable_poles:
            line += f"; {d.unstable_poles} unstable pole(s) declared"
        print(line)
    if T is not None:
        print(f"T = {T:g} s (Nyquist {math.pi / T:.4g} rad/s)")


def _inputs(command: str, args: argparse.Namespace, inp: _Inputs, reference: ct.LTI) -> dict:
    """What ``report.json`` / ``sweep.json`` record first of a command on data files."""
    from ..report import data_summary, model_summary  # python-control: not for `--help`

    one = not inp.several
    return {
        "command": command,
        "data_file": str(Path(inp.files[0])) if one else [str(Path(f)) for f in inp.files],
        "units": args.units,
        "data": data_summary(inp.data[0]) if one else [data_summary(d) for d in inp.data],
        "std": inp.std_source[0] if one else inp.std_source,
        "unstable_poles": args.unstable_poles,
        "reference_spec": args.reference,
        "reference": model_summary(reference),
        "plant_model_spec": (args.plant_model[0] if args.plant_model else None)
        if one
        else args.plant_model,
    }
