"""Every code block of README.md runs on its own, and its numbers are the demo's.

Python blocks run one by one, each in a fresh namespace (a block that leans on an
earlier one fails with ``NameError``), in a temporary working directory. ``sh``
blocks run in ``bash -e`` in a temporary directory, with the ``hlddc`` of this
interpreter first on the PATH and ``.venv`` pointing at this environment (the
quick start's ``. .venv/bin/activate``). Exempt: the ``make`` block (it builds the
environment the tests run in) and ``text`` blocks (the usage synopsis, checked
against the parser instead).

What the Python blocks' comments claim is checked too, without asserts in the README:
a block runs statement by statement, and a statement whose comment is a key of
:data:`CLAIMS` (its trailing comment, or the comment lines just above it) has that
check run on its value, the block's namespace, and the numbers the comment writes
(to the precision written, as ``doctest``'s ``NUMBER``). The keys are matched with
their numbers blanked, so the numbers checked are the README's: change one there and
the check compares the code's value with the new number; change a comment's wording
and the key must follow (a test finds the keys that match no comment, and the comments
that write a number, ``True``/``False`` or a comparison without a check).
"""

from __future__ import annotations

import ast
import io
import json
import os
import re
import subprocess
import sys
import tokenize
from collections.abc import Callable
from pathlib import Path

import control as ct
import numpy as np
import pytest
from numpy.testing import assert_allclose

import hlddc_opt as ho
from hlddc_opt import cli
from hlddc_opt.analysis import Candidate, assess
from hlddc_opt.cli.demo import DEMO_MEASURED_POINTS, demo_designs
from hlddc_opt.export import from_json, read_sos_csv

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = [
    (m.group(1), m.group(2))
    for m in re.finditer(r"^```(\w*)\n(.*?)^```$", README, flags=re.M | re.S)
]
PYTHON = [code for lang, code in BLOCKS if lang == "python"]


def _commands(code: str) -> list[str]:
    """The commands of a shell block (continuation lines joined, comments dropped)."""
    joined = code.replace("\\\n", " ")
    return [c.strip() for c in joined.splitlines() if c.strip() and not c.lstrip().startswith("#")]


SHELL = [code for lang, code in BLOCKS if lang in ("sh", "bash", "console")]
RUNNABLE_SHELL = [c for c in SHELL if not all(x.startswith("make ") for x in _commands(c))]


def test_the_readme_has_the_blocks_it_should():
    assert len(PYTHON) >= 2
    assert {lang for lang, _ in BLOCKS} <= {"python", "sh", "text"}
    assert len(SHELL) - len(RUNNABLE_SHELL) == 1  # the make block, exempt
    designs = [c for code in RUNNABLE_SHELL for c in _commands(code) if "hlddc design" in c]
    assert any("--data sample:dc-motor" in c and "--export c,sos,json" in c for c in designs)


@pytest.mark.slow  # each runs an example end to end: designs, refinements, the MIMO tank
@pytest.mark.parametrize("index", range(len(PYTHON)))
def test_python_block_runs_on_its_own_and_its_comments_hold(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__readme__"}
    comments, checked = _comments(PYTHON[index]), []
    for statement, value in _run(PYTHON[index], f"README.md python block {index + 1}", namespace):
        comment = comments.get(statement.lineno, "")
        if _key(comment) in CLAIMS:
            CLAIMS[_key(comment)](value, _written(comment), namespace)
            checked.append(comment)
    assert checked == [c for c in comments.values() if _key(c) in CLAIMS]  # every claim reached


# ------------------------------------------------------- the comments' claims
# A number as written in a comment (not inside a word: C99, DF2T), its precision kept.
NUMBER = re.compile(r"(?<![\w.])[+-]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?(?![\w.])")
CLAIM_WORDS = re.compile(r"\b(?:True|False)\b|[<>≤≥]")


class Written(float):
    """A number of a comment, with ``unit``: one unit of its last written digit."""

    unit: float

    def __new__(cls, text: str):
        self = super().__new__(cls, float(text))
        mantissa, _, exponent = text.lower().partition("e")
        digits = len(mantissa.partition(".")[2])
        self.unit = 10.0 ** (int(exponent or 0) - digits)
        return self


def _key(comment: str) -> str:
    """A comment with its numbers blanked: a claim's key, whatever numbers it writes."""
    return NUMBER.sub("#", comment)


def _written(comment: str) -> list[Written]:
    return [Written(m.group()) for m in NUMBER.finditer(comment)]


def as_written(value: float, written: Written) -> None:
    """``value`` agrees with ``written`` to the precision written (pytest's NUMBER rule)."""
    assert abs(float(value) - written) <= written.unit * (1 + 1e-9), (value, written)


def _comments(code: str) -> dict[int, str]:
    """The comment of each statement, by its first line: its trailing comment, or the
    comment lines just above it."""
    tokens = tokenize.generate_tokens(io.StringIO(code).readline)
    by_line = {t.start[0]: t.string[1:].strip() for t in tokens if t.type == tokenize.COMMENT}
    lines = code.splitlines()
    out = {}
    for statement in ast.parse(code).body:
        span = range(statement.lineno, statement.end_lineno + 1)
        own = [by_line[i] for i in span if i in by_line]
        if not own:
            i = statement.lineno - 1
            while i >= 1 and lines[i - 1].lstrip().startswith("#"):
                own.insert(0, by_line[i])
                i -= 1
        if own:
            out[statement.lineno] = " ".join(own)
    return out


def _run(code: str, filename: str, namespace: dict):
    """Run ``code`` statement by statement; yield each statement and its value (that of
    an expression, None otherwise)."""
    for statement in ast.parse(code, filename).body:
        if isinstance(statement, ast.Expr):
            expression = ast.Expression(statement.value)
            value = eval(compile(expression, filename, "eval"), namespace)
        else:
            exec(compile(ast.Module([statement], []), filename, "exec"), namespace)
            value = None
        yield statement, value


def _exactly_stable(plant: ct.LTI, controller: ct.LTI) -> bool:
    """The independent verdict: poles of the loop of the ZOH discretisation (python-control's
    c2d; a MIMO transfer function, which python-control realises only with Slycot, by
    ``ho.discretize``)."""
    siso = plant.ninputs == plant.noutputs == 1
    Pd = (
        ct.c2d(ct.ss(plant), controller.dt, "zoh") if siso else ho.discretize(plant, controller.dt)
    )
    loop = ct.ss(Pd) * ct.ss(controller)
    closed = ct.feedback(loop, np.eye(loop.noutputs)) if loop.noutputs > 1 else ct.feedback(loop)
    return bool(np.max(np.abs(closed.poles())) < 1)


def _check_band(data: ho.FrequencyData, written: list[Written]) -> None:
    points, low, high = written[:3]  # "N points in [low, high] rad/s"
    assert data.nfreq == points
    assert_allclose(data.omega[[0, -1]], [low, high], rtol=1e-12)


CLAIMS: dict[str, Callable[[object, list[Written], dict], None]] = {}


def claim(*comments: str):
    """Register a check of the statements carrying one of these comments."""

    def register(check):
        for comment in comments:
            CLAIMS[_key(comment)] = check
        return check

    return register


@claim("plant, reference, T = 0.9 s, the note's grids", "T = 0.9 s")
def _period(value, written, ns):
    assert ns["ex"].sampling_time == written[-1]


@claim(
    "the plant as a user measures it, 2000 points in [0.01, 1e4] rad/s (= ex.measured_data(2000))"
)
def _sample_file(value, written, ns):
    _check_band(ns["data"], written)
    same = ns["ex"].measured_data(int(written[3]))
    assert_allclose(ns["data"].response, same.response, rtol=1e-13)


@claim("1000 points in [0.01, 1e4] rad/s")
def _measured(value, written, ns):
    _check_band(ns["data"], written)


@claim("control.TransferFunction, dt = 0.9")
def _siso_controller(value, written, ns):
    assert isinstance(value, ct.TransferFunction)
    assert value.dt == written[0]


@claim("2 x 2 control.StateSpace, dt = 1")
def _mimo_controller(value, written, ns):
    outputs, inputs, dt = written
    assert isinstance(value, ct.StateSpace)
    assert (value.noutputs, value.ninputs, value.dt) == (outputs, inputs, dt)


@claim("the loop's tracking error (unit step), predicted from the data alone")
def _predicted_ise(value, written, ns):
    exact = ho.evaluate(ns["ex"].plant, ns["ex"].reference, ns["res"].controller).ise
    assert_allclose(value, exact, rtol=1e-6)


@claim(
    "stability from the data alone (Nyquist criterion)",
    "the loop checked on the data themselves",
    "the winding of det(I + L) on the data",
)
def _loop_check(value, written, ns):
    stable = value if isinstance(value, bool) else value.stable
    assert stable is True
    assert _exactly_stable(ns["ex"].plant, ns["res"].controller)


@claim("2 % noise")
def _noise(value, written, ns):
    relative = ns["noisy"].siso / ns["data"].siso - 1
    assert_allclose(np.sqrt(np.mean(np.abs(relative) ** 2)), written[0] / 100, rtol=0.1)


@claim("True, about 0.02: designed on the fit")
def _denoised(value, written, ns):
    applied, level = value
    assert applied is True
    assert_allclose(level, written[0], rtol=0.25)  # "about"


@claim("1/((s - 1)(s + 1)^2)")
def _unstable_plant(value, written, ns):
    s = 1j * np.logspace(-1, 1, 7)
    assert_allclose(ns["P"](s), 1 / ((s - 1) * (s + 1) ** 2), rtol=1e-12)


@claim("and a reference the loop can follow: 1 - M_d vanishes at the unstable pole e^{T}")
def _admissible(value, written, ns):
    T = 0.1  # the block's sampling period; the plant's unstable pole is s = 1
    Md = ct.c2d(ct.ss(ns["M"]), T, "zoh")
    assert abs(1 - complex(Md(np.exp(1.0 * T)))) < 1e-8


@claim("True: the exact loop")
def _exact_loop(value, written, ns):
    assert value is True
    assert _exactly_stable(ns["P"], ns["res_u"].controller)


@claim("Johansson's quadruple tank, 2 x 2, T = 1 s")
def _tank(value, written, ns):
    ex = ns["ex"]
    assert (ex.plant.noutputs, ex.plant.ninputs) == (written[0], written[1])
    assert ex.sampling_time == written[2]


@claim("response of shape (2, 2, 1000)")
def _shape(value, written, ns):
    assert ns["data"].response.shape == tuple(int(w) for w in written)


@claim("convex, matrix fraction")
def _mimo_method(value, written, ns):
    assert ns["res"].method == "convex"


@claim("summed, per channel, off-diagonal")
def _channels(value, written, ns):
    stable, ise, channels, interaction = value
    ev = ns["ev"]
    assert stable is True
    assert_allclose(ise, np.sum(channels), rtol=1e-12)
    assert interaction == max(np.max(np.abs(ev.y[0, 1])), np.max(np.abs(ev.y[1, 0])))


@claim("gain (upper, lower), phase, modulus, disk and delay margins, with frequencies")
def _margins_printed(value, written, ns):
    text = str(ns["mg"])
    for name in ("gain margin", "lower gain", "phase margin", "modulus margin", "disk margin",
                 "delay margin"):  # fmt: skip
        assert name in text, name
    assert text.count("rad/s") >= 5


@claim("7.49 (at π/T), 70.0 deg, 0.780")
def _margins(value, written, ns):
    for got, want in zip(value, written, strict=True):
        as_written(got, want)
    assert_allclose(ns["mg"].gain_margin_frequency, np.pi / ns["ex"].sampling_time, rtol=1e-12)


@claim("2.552 s exact, 2.504 s by PM/ω_c")
def _delay_margin(value, written, ns):
    for got, want in zip(value, written, strict=True):
        as_written(got, want)
    mg = ns["mg"]
    assert_allclose(value[1], np.radians(mg.phase_margin) / mg.phase_margin_frequency, rtol=1e-9)


@claim("< 1")
def _below(value, written, ns):
    assert value < written[0]


@claim("> 1")
def _above(value, written, ns):
    assert value > written[0]


@claim("plain JSON data")
def _plain(value, written, ns):
    assert json.loads(json.dumps(value, allow_nan=False)) == value


@claim("each plant's loop, from its data")
def _family_checks(value, written, ns):
    assert value == [True] * len(ns["plants"])
    for plant in ns["plants"]:
        assert _exactly_stable(plant, ns["res"].controller)


@claim(">= 0.5 on each (|S| <= 1/0.8 too)")
def _family_margins(value, written, ns):
    margin, one, weight = written  # modulus margin >= 0.5, and |S| <= 1/0.8: margin >= 0.8
    assert min(value) >= max(margin, weight / one) * (1 - 1e-3)


@claim("each exact loop, the worst case")
def _family_evaluation(value, written, ns):
    fam = ns["fam"]
    assert fam.stable
    assert fam.ise == max(e.ise for e in fam) == fam[fam.worst].ise


@claim("the worst plant's, from data")
def _family_tracking(value, written, ns):
    assert_allclose(value, ns["fam"].ise, rtol=1e-6)


@claim("the first data set's baseline")
def _family_baseline(value, written, ns):
    alone = ho.tustin_baseline(ns["data"][0], ns["ex"].reference, 0.9, order=2)
    z = np.exp(1j * np.linspace(0.1, 3.0, 7))
    assert_allclose(ns["Kt"](z), alone(z), rtol=1e-12)


@claim("Ts = T/20 = 0.045 s, 1400 samples per period, 5 periods: and why")
def _plan(value, written, ns):
    plan = ns["plan"]
    oversampling, Ts, samples, periods = written
    assert plan.oversampling == oversampling
    assert_allclose(plan.experiment_sampling_time, ns["ex"].sampling_time / oversampling)
    as_written(plan.experiment_sampling_time, Ts)
    assert (plan.period_samples, plan.periods) == (samples, periods)
    assert "why" in str(plan)


@claim("the package's sample record: that plan on the DC motor, 1 % output noise")
def _record(value, written, ns):
    record, plan = ns["record"], ns["plan"]
    assert record.sampling_time == plan.experiment_sampling_time
    assert record.samples == plan.periods * plan.period_samples
    u, y = record.column("u"), record.column("y")
    exact = ho.simulate_zoh(ns["ex"].plant, u, record.sampling_time)
    noise = np.sqrt(np.mean((y - exact) ** 2) / np.mean(exact**2))
    assert_allclose(noise, written[0] / 100, rtol=0.05)


@claim("what the hold correction leaves: 1.7e-3, at the top of the band")
def _alias_error(value, written, ns):
    error = ns["report"].alias_error
    as_written(value, written[0])
    assert np.argmax(error) == error.size - 1


def test_the_claims_are_the_readmes():
    """Every key of CLAIMS is a comment of a README block (none went stale)."""
    comments = {_key(c) for code in PYTHON for c in _comments(code).values()}
    keys = set(CLAIMS) | {_key(c) for c in NOT_CLAIMS}
    assert keys <= comments, keys - comments


#: Comments that write a number but claim no value, with the reason.
NOT_CLAIMS = {
    "the note's Algorithm 1 on its own data, one argument away": "a name",
}


def test_every_claim_of_a_comment_is_checked():
    """A comment that writes a number, True/False or a comparison has a check."""
    unchecked = [
        c
        for code in PYTHON
        for c in _comments(code).values()
        if (NUMBER.search(c) or CLAIM_WORDS.search(c))
        and _key(c) not in CLAIMS.keys() | {_key(n) for n in NOT_CLAIMS}
    ]
    assert not unchecked, unchecked


def test_written_numbers_keep_their_precision():
    w = _written("7.49 (at π/T), 70.0 deg, 0.780, 1.7e-3, C99 and T/20, 1e4")
    assert w == [7.49, 70.0, 0.78, 1.7e-3, 20, 1e4]
    assert_allclose([x.unit for x in w], [1e-2, 1e-1, 1e-3, 1e-4, 1, 1e4])
    as_written(0.7797, w[2])
    with pytest.raises(AssertionError):
        as_written(0.7785, w[2])


def _environment(tmp_path: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "HLDDC_TRACEBACK"}
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["MPLBACKEND"] = "Agg"
    env["OPENBLAS_NUM_THREADS"] = "1"
    if sys.prefix != sys.base_prefix:  # the quick start's `. .venv/bin/activate`
        (tmp_path / ".venv").symlink_to(sys.prefix, target_is_directory=True)
    return env


@pytest.mark.slow  # each runs the command line as written: designs, reports and figures
@pytest.mark.parametrize("index", range(len(RUNNABLE_SHELL)))
def test_shell_block_runs_as_written(index, tmp_path):
    code = RUNNABLE_SHELL[index]
    env = _environment(tmp_path)
    if "activate" in code and not (tmp_path / ".venv" / "bin" / "activate").exists():
        pytest.skip("the quick start activates a virtual environment; these tests run in none")
    proc = subprocess.run(
        ["bash", "-e", "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for command in _commands(code):
        out = re.search(r"--out (\S+)", command)
        if out is None:
            continue
        directory = tmp_path / out.group(1)
        assert (directory / "report.json").is_file(), command
        kinds = re.search(r"--export (\S+)", command)
        for kind in kinds.group(1).split(",") if kinds else []:
            name = {"c": "controller.c", "sos": "controller_sos.csv", "json": "controller.json"}
            assert (directory / name[kind]).is_file(), (command, kind)
        if kinds and "json" in kinds.group(1):
            K = from_json(directory / "controller.json")  # the forms checked on load
            if "sos" in kinds.group(1):
                z = np.exp(1j * np.linspace(0.05, np.pi, 40))
                sos = read_sos_csv(directory / "controller_sos.csv")
                np.testing.assert_allclose(sos(z), K(z), rtol=1e-8)


def test_readme_numbers_are_the_demos(dc):
    """The quick start quotes the demo: the note's Tustin controller and the
    aliasing-aware Loewner design (ISE to two digits, overshoot to the percent)."""
    m = re.search(
        r"Tustin controller gives ISE ([\d.]+) with (\d+) %\s+overshoot, the aliasing-aware "
        r"design ([\d.]+) with none",
        README,
    )
    assert m, "the quick start's numbers moved: update this test with them"
    measured = dc.measured_data(DEMO_MEASURED_POINTS)
    rows = {d.label: d for d in demo_designs(dc, 2, measured)}
    cands = [
        Candidate("tustin (note)", rows["tustin (note)"].build(), kind="note"),
        Candidate.from_result("exact-loewner", rows["exact-loewner"].build()),
    ]
    found = assess(cands, sampling_time=dc.sampling_time, reference=dc.reference, plant=dc.plant)
    note, aware = (a.evaluation for a in found)
    assert float(m.group(1)) == float(f"{note.ise:.2g}")
    assert int(m.group(2)) == round(note.overshoot)
    assert float(m.group(3)) == float(f"{aware.ise:.2g}")
    assert round(aware.overshoot, 1) == 0.0


def test_command_line_synopsis_matches_the_parser():
    """Every option of every subcommand is in the README's synopsis, and no other."""
    (synopsis,) = [code for lang, code in BLOCKS if lang == "text" and "hlddc design" in code]
    commands = re.split(r"^hlddc ", synopsis, flags=re.M)[1:]
    written = {c.split()[0]: set(re.findall(r"--[a-z-]+", c)) for c in commands}
    parser = cli.build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    for name, p in sub.choices.items():
        options = {o for a in p._actions for o in a.option_strings if o.startswith("--")}
        assert written.get(name, set()) == options - {"--help"}, name
