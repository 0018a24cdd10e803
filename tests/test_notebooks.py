"""The notebooks: stored without outputs, and they run from top to bottom.

Each notebook runs in a fresh kernel of *this* interpreter (a kernel spec written
for ``sys.executable``, found first through ``JUPYTER_PATH``), with a temporary
working directory, so nothing lands in the repository and a user's own
``python3`` kernel cannot be picked up instead. A cell that raises fails the test,
and so does a warning printed by a cell: warnings inside the kernel do not reach
pytest's ``filterwarnings = error``, so the notebooks must catch the ones they
show on purpose.
"""

import json
import sys
from pathlib import Path

import nbformat
import pytest
from ipykernel.kernelspec import write_kernel_spec
from nbclient import NotebookClient

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
KERNEL = "python3"
TIMEOUT = 600  # per cell (s)


def _ids(path: Path) -> str:
    return path.name


def test_notebooks_present():
    names = [p.name for p in NOTEBOOKS]
    assert names == [
        "01_dc_motor.ipynb",
        "02_flexible_transmission.ipynb",
        "03_sampling_period.ipynb",
        "04_experiment.ipynb",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
def test_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        assert cell.outputs == [], f"{path.name}, cell {i}: outputs are stored"
        assert cell.execution_count is None, f"{path.name}, cell {i}: execution count stored"
        assert "execution" not in cell.metadata, f"{path.name}, cell {i}: run timing stored"


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory):
    """A Jupyter data directory whose ``python3`` kernel is this interpreter."""
    root = tmp_path_factory.mktemp("jupyter")
    write_kernel_spec(path=str(root / "kernels" / KERNEL))
    return root


def _printed_warnings(nb) -> list[str]:
    found = []
    for i, cell in enumerate(nb.cells):
        for out in cell.get("outputs", []):
            if out.output_type == "stream" and out.name == "stderr" and "Warning" in out.text:
                found.append(f"cell {i}: {out.text.strip()}")
    return found


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=_ids)
def test_runs(path, tmp_path, kernel_dir, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", str(kernel_dir))
    # small dense problems: BLAS threads only contend for the cores (several
    # times slower on a loaded two-core machine)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=TIMEOUT,
        kernel_name=KERNEL,
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # CellExecutionError on the first cell that raises
    warned = _printed_warnings(nb)
    assert not warned, "\n".join(warned)


def test_kernel_is_this_interpreter(kernel_dir):
    spec = json.loads((kernel_dir / "kernels" / KERNEL / "kernel.json").read_text())
    assert spec["argv"][0] == sys.executable
