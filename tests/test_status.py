"""The README's status table is made from results/, and a test keeps the two together."""

import shutil

import pandas as pd

from repro import paths, status


def test_readme_status_table_is_the_one_results_give():
    assert status.main(["--check", str(paths.ROOT / "README.md")]) == 0


def test_a_changed_result_changes_the_table(tmp_path, capsys):
    results = tmp_path / "results"
    shutil.copytree(paths.results_dir(), results)
    fig7 = pd.read_csv(results / "fig7.csv")
    fig7.loc[0, "rate"] = 0.5
    fig7.to_csv(results / "fig7.csv", index=False)
    readme = tmp_path / "README.md"
    shutil.copy(paths.ROOT / "README.md", readme)
    assert status.main(["--check", str(readme), "--results", str(results)]) == 1
    assert "python -m repro.status --write" in capsys.readouterr().err
    assert status.main(["--write", str(readme), "--results", str(results)]) == 0
    assert "| 50.0 % / " in readme.read_text()
    assert status.main(["--check", str(readme), "--results", str(results)]) == 0


def test_a_readme_without_markers_is_one_clear_error(tmp_path, capsys):
    f = tmp_path / "x.md"
    f.write_text("no table here")
    assert status.main(["--check", str(f)]) == 2
    assert "no status block" in capsys.readouterr().err
