"""Every code block of README.md runs on its own, and its numbers are the demo's.

Python blocks run one by one, each in a fresh namespace (a block that leans on an
earlier one fails with ``NameError``), in a temporary working directory. ``sh``
blocks run in ``bash -e`` in a temporary directory, with the ``hlddc`` of this
interpreter first on the PATH and ``.venv`` pointing at this environment (the
quick start's ``. .venv/bin/activate``). Exempt: the ``make`` block (it builds the
environment the tests run in) and ``text`` blocks (the usage synopsis, checked
against the parser instead).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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


@pytest.mark.parametrize("index", range(len(PYTHON)))
def test_python_block_runs_on_its_own(index, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__readme__"}
    exec(compile(PYTHON[index], f"README.md python block {index + 1}", "exec"), namespace)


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
