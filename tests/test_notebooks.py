"""Every notebook runs through papermill in the smoke profile; the book builds offline."""


import nbformat
import pytest

from repro import reproduce


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    out = tmp_path_factory.mktemp("executed")
    results = tmp_path_factory.mktemp("results")
    reproduce.run_notebooks(out, results, profile="smoke", progress=False)
    return out, results


def test_notebooks_exist_in_order():
    names = [p.stem for p in reproduce.notebooks()]
    assert names[0] == "01_scans" and "90_performance" in names


@pytest.mark.parametrize("nb", reproduce.notebooks(), ids=lambda p: p.stem)
def test_committed_without_outputs_and_with_parameters_cell(nb):
    book = nbformat.read(nb, as_version=4)
    code = [c for c in book.cells if c.cell_type == "code"]
    assert "parameters" in code[0].metadata.get("tags", [])
    assert "profile" in code[0].source and "output_dir" in code[0].source
    assert all(not c.outputs and c.execution_count is None for c in code)


def test_every_notebook_ran_without_error(executed):
    out, _ = executed
    for nb in reproduce.notebooks():
        done = nbformat.read(out / nb.name, as_version=4)
        errors = [o for c in done.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
        assert not errors
        assert any(o.output_type == "display_data" for c in done.cells if c.cell_type == "code"
                   for o in c.outputs), f"{nb.name} shows no figure or table"


def test_smoke_results_written(executed):
    _, results = executed
    names = {p.name for p in results.iterdir()}
    assert {"scan_statistics_surfaces.csv", "scan_statistics_objects.csv", "scan_statistics.png",
            "benchmarks.csv"} <= names


def test_book_builds_offline(executed, tmp_path):
    out, _ = executed
    index = reproduce.build_book(out, tmp_path / "book")
    assert index.is_file()
    html = (index.parent / "notebooks" / "01_scans.html").read_text()
    assert "simulated Kinect V2 desk scans" in html
    assert "<img" in html             # the executed figures made it into the page
