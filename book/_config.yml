# Jupyter Book 1.x configuration. The book shows the outputs of the papermill run
# (scripts/reproduce.sh); it never executes notebooks itself and needs no network.
title: "Primitive approximation for robot grasping: an executable reproduction"
author: "The repro team"
copyright: "2026"
only_build_toc_files: true
execute:
  execute_notebooks: "off"
bibtex_bibfiles:
  - references.bib
sphinx:
  extra_extensions:
    - sphinx-mathjax-offline
  config:
    bibtex_reference_style: author_year
    html_show_copyright: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
    html_static_path: ["_static"]
    html_css_files: ["custom.css"]
    numfig: true
    # Tables are prose.table objects: their Markdown form (a numbered MyST table with its
    # caption) is what the book shows; JupyterLab shows their HTML form.
    nb_mime_priority_overrides: [["html", "text/markdown", 25]]
    nb_render_markdown_format: "myst"
    numfig_format:
      figure: "Figure %s"
      table: "Table %s"
parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
launch_buttons:
  notebook_interface: "jupyterlab"
  binderhub_url: ""
  thebe: false
