"""Every notebook runs through papermill in the smoke profile; the book builds offline."""


import re

import jupytext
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
    assert "hide-cell" in code[0].metadata.get("tags", [])        # folded in the book
    assert "profile" in code[0].source and "output_dir" in code[0].source
    assert all(not c.outputs and c.execution_count is None for c in code)
    first = book.cells[0]
    assert first.cell_type == "markdown" and first.source.startswith("# ")   # a chapter opens with its title


@pytest.mark.parametrize("nb", reproduce.notebooks(), ids=lambda p: p.stem)
def test_notebook_is_in_sync_with_its_jupytext_source(nb):
    """notebooks/NN.py (py:percent) is the source; the .ipynb beside it must say the same."""
    src = nb.with_suffix(".py")
    assert src.is_file(), f"{src.name} missing: the notebooks' sources are py:percent files"
    a, b = jupytext.read(src), nbformat.read(nb, as_version=4)

    def cells(book):
        return [(c.cell_type, c.source.strip(), sorted(c.metadata.get("tags", []))) for c in book.cells]

    assert cells(a) == cells(b), f"run: jupytext --sync {src.relative_to(reproduce.paths.ROOT)}"


@pytest.mark.parametrize("nb", reproduce.notebooks(), ids=lambda p: p.stem)
def test_every_profile_sets_only_known_parameters(nb):
    values, profiles = reproduce.parameters(nb)
    assert "smoke" in profiles and {"profile", "output_dir"} <= set(values)
    assert reproduce.profile_overrides(nb, "full") == {}


def test_misspelt_override_or_profile_is_refused(tmp_path):
    book = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell('profile = "full"\nn_scenes = 30\nPROFILES = {"smoke": {"n_scene": 2}}')
    cell.metadata["tags"] = ["parameters"]
    book.cells.append(cell)
    f = tmp_path / "00_x.ipynb"
    nbformat.write(book, f)
    with pytest.raises(ValueError, match="unknown parameters \\['n_scene'\\]"):
        reproduce.profile_overrides(f, "smoke")
    with pytest.raises(ValueError, match="no profile 'fast'"):
        reproduce.profile_overrides(reproduce.notebooks()[0], "fast")
    with pytest.raises(ValueError, match="no notebook named"):
        reproduce.chosen_notebooks(["01_scan"])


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
    for page in sorted((index.parent / "notebooks").glob("*.html")):
        text = page.read_text()
        body = text[text.index('<main'):] if '<main' in text else text
        # a reader sees no progress bars, no warnings or other stderr, no injected parameters
        assert "output stderr" not in body, page.name
        assert not re.search(r"\d+%\|", body), page.name
        assert "injected-parameters" not in body and "Injected" not in body, page.name
        # each chapter opens with its title, before any code
        assert body.index("<h1") < body.index("cell docutils container"), page.name
