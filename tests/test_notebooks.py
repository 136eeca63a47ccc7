"""Every notebook runs through papermill in the smoke profile; the book builds offline.

The tests marked ``executed_notebooks`` look at executed notebooks: by default they run
every notebook in the smoke profile first; with ``REPRO_EXECUTED`` naming a finished run
(a folder with its ``executed/`` notebooks and ``results/``, as ``scripts/regress.sh``
keeps the full profile's in ``build/regress``) they check that run's instead, which is
how ``.ci/run`` checks what the book shows without running every notebook twice.
"""

import os
import re
from pathlib import Path

import jupytext
import nbformat
import pytest

from repro import reproduce


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    given = os.environ.get("REPRO_EXECUTED")
    if given:
        out, results = Path(given) / "executed", Path(given) / "results"
        missing = [d for d in (out, results) if not d.is_dir()]
        if missing:
            pytest.fail(f"REPRO_EXECUTED={given} holds no {', '.join(d.name + '/' for d in missing)}: "
                        "name the folder of a finished run (scripts/regress.sh keeps one in build/regress)")
        return out, results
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


@pytest.mark.executed_notebooks
def test_every_notebook_ran_without_error(executed):
    out, _ = executed
    for nb in reproduce.notebooks():
        done = nbformat.read(out / nb.name, as_version=4)
        errors = [o for c in done.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
        assert not errors
        assert any(o.output_type == "display_data" for c in done.cells if c.cell_type == "code"
                   for o in c.outputs), f"{nb.name} shows no figure or table"


@pytest.mark.executed_notebooks
def test_results_written(executed):
    _, results = executed
    names = {p.name for p in results.iterdir()}
    assert {"scan_statistics_surfaces.csv", "scan_statistics_objects.csv", "scan_statistics.png",
            "benchmarks.csv"} <= names


@pytest.mark.executed_notebooks
def test_book_builds_offline(executed, tmp_path):
    out, _ = executed
    index = reproduce.build_book(out, tmp_path / "book")
    assert index.is_file()
    html = (index.parent / "notebooks" / "01_scans.html").read_text()
    assert "simulated Kinect V2 desk scans" in html
    assert "<img" in html             # the executed figures made it into the page
    for page in sorted((index.parent / "notebooks").glob("*.html")):
        body = main_text(page.read_text())
        # a reader sees no progress bars, no warnings or other stderr, no injected parameters
        assert "output stderr" not in body, page.name
        assert not re.search(r"\d+%\|", body), page.name
        assert "injected-parameters" not in body and "Injected" not in body, page.name
        # each chapter opens with its title, before any code
        assert body.index("<h1") < body.index("cell docutils container"), page.name
    pages = [p for p in sorted(index.parent.glob("*.html")) if p.stem not in ("genindex", "search")]
    for page in sorted((index.parent / "notebooks").glob("*.html")) + pages:
        problems = reader_problems(page)
        assert not problems, f"{page.name}: {problems}"


FIGURE = re.compile(r"<figure\b.*?</figure>", re.S)


def main_text(html: str) -> str:
    """The page from its main column on (the navigation before it is not what a reader reads)."""
    return html[html.index("<main"):] if "<main" in html else html


def reader_problems(page) -> list[str]:
    """What a reader should not meet on a built page: a figure or a table without a caption,
    a figure with a hash for alt text, words of the project's process, or a page heavier than 3 MB (images
    included; the page with the interactive 3-D view may be heavier)."""
    text = page.read_text()
    body = main_text(text)
    problems = []
    figures = FIGURE.findall(body)
    problems += [f"figure without a caption: {f[:120]}" for f in figures if "<figcaption" not in f]
    problems += [f"table without a caption: {t[:120]}" for t in re.findall(r"<table\b.*?</table>", body, re.S)
                 if "<caption" not in t]
    loose = FIGURE.sub("", body)
    if "<img" in loose:
        problems.append(f"an image outside a captioned figure: {loose[loose.index('<img'):][:160]}")
    problems += [f"alt text is a file name or a hash: {a}" for a in re.findall(r'<img[^>]*alt="([^"]*)"', body)
                 if re.fullmatch(r"(\.\./)*(_images/)?[0-9a-f]{16,}(\.\w+)?", a) or not a.strip()]
    prose_text = re.sub(r"<script\b.*?</script>", "", body, flags=re.S)
    prose_text = re.sub(r"<div class=\"cell_input.*?</div>\s*</div>", "", prose_text, flags=re.S)
    prose_text = re.sub(r"<[^>]+>", " ", prose_text)
    for words in ("the issue", "issue's", "in CI ", "CI runs"):
        if words.lower() in prose_text.lower():
            problems.append(f"process words in the reading text: {words!r}")
    weight = page.stat().st_size + sum((page.parent / src).resolve().stat().st_size
                                       for src in set(re.findall(r'<img[^>]+src="([^"]+)"', body))
                                       if (page.parent / src).resolve().is_file())
    if weight > 3e6 and "plotly" not in text:
        problems.append(f"page weight {weight / 1e6:.1f} MB > 3 MB")
    return problems


def test_reader_checks_catch_what_they_look_for(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text('<main><figure><img alt="0123456789abcdef0123" src="x.png"></figure>'
                   '<p>As the issue says.</p><img src="y.png"><table><tr><td>1</td></tr></table></main>')
    problems = reader_problems(bad)
    assert any("table without a caption" in p for p in problems)
    assert any("without a caption" in p for p in problems)
    assert any("outside a captioned figure" in p for p in problems)
    assert any("hash" in p for p in problems)
    assert any("process words" in p for p in problems)
    good = tmp_path / "good.html"
    good.write_text('<main><figure><img alt="a bar chart" src="x.png"><figcaption>Bars.</figcaption></figure>'
                    '<table><caption>Counts.</caption><tr><td>1</td></tr></table></main>')
    assert reader_problems(good) == []


@pytest.mark.executed_notebooks
def test_outputs_hold_no_warnings_or_progress_bars(executed):
    """The executed notebooks (what the book shows) print no warnings, machine paths or tqdm bars."""
    out, _ = executed
    for nb in reproduce.notebooks():
        done = nbformat.read(out / nb.name, as_version=4)
        for c in done.cells:
            if c.cell_type != "code":
                continue
            for o in c.outputs:
                text = o.get("text", "") + "".join(str(v) for k, v in o.get("data", {}).items()
                                                   if k in ("text/plain", "text/markdown"))
                assert not re.search(r"\w+Warning\b|/tmp/|\d+%\||it/s\]", text), (nb.name, text[:300])
                assert "np.int64(" not in text and "np.float64(" not in text, (nb.name, text[:300])
                assert "[Open3D" not in text, (nb.name, text[:300])
