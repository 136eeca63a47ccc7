"""Write a notebook from a plain Python description (cells as strings), without outputs.

Usage inside this repository: ``python tools/nbgen.py`` regenerates every notebook whose
source is in ``tools/notebooks/*.py``. A source file is Python with cells separated by
lines ``# %% [markdown]`` or ``# %%`` (the first code cell is the papermill parameters cell).
"""

import sys
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]


def parse(text: str):
    cells, kind, buf = [], None, []

    def flush():
        if kind is not None:
            src = "\n".join(buf).strip("\n")
            if kind == "markdown":
                src = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in src.splitlines())
            cells.append((kind, src))

    for line in text.splitlines():
        if line.startswith("# %%"):
            flush()
            kind, buf = ("markdown" if "[markdown]" in line else "code"), []
        else:
            buf.append(line)
    flush()
    return cells


def build(src: Path, dst: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    first_code = True
    for kind, text in parse(src.read_text()):
        if kind == "markdown":
            nb.cells.append(nbformat.v4.new_markdown_cell(text))
        else:
            cell = nbformat.v4.new_code_cell(text)
            if first_code:
                cell.metadata["tags"] = ["parameters"]
                first_code = False
            nb.cells.append(cell)
    for i, c in enumerate(nb.cells):
        c["id"] = f"{dst.stem[:2]}-{i:02d}"
    nbformat.write(nb, dst)


if __name__ == "__main__":
    for src in sorted((ROOT / "tools" / "notebooks").glob("*.py")):
        build(src, ROOT / "notebooks" / (src.stem + ".ipynb"))
        print("wrote", src.stem + ".ipynb", file=sys.stderr)
