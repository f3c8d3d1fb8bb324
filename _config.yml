# Jupyter Book configuration for the srkmk reproduction book.
# Everything here must work offline: no launch buttons, no thebe, no repository
# links, no intersphinx mappings.
title: "srkmk: Strong SRKMK methods for Itô SDEs on manifolds"
author: "The srkmk authors (reproducing Muniz, Ehrhardt, Günther & Winkler)"
copyright: "2025"
logo: ""

exclude_patterns:
  - ".*/**"
  - _build
  - outputs
  - "**.ipynb_checkpoints"
  - README.md
  - Thumbs.db
  - .DS_Store
only_build_toc_files: true

execute:
  execute_notebooks: force   # every build reruns every notebook
  timeout: -1                # no per-cell limit: the convergence studies are long
  raise_on_error: true       # a failing cell fails the build
  allow_errors: false
  run_in_temp: false         # notebooks run with notebooks/ as working directory
  stderr_output: show

parse:
  myst_enable_extensions:
    - dollarmath
    - amsmath
    - colon_fence
    - deflist
  myst_dmath_double_inline: true

bibtex_bibfiles:
  - book/references.bib

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

repository:
  url: ""
  path_to_book: ""
  branch: main

sphinx:
  config:
    numfig: true
    math_numfig: true
    math_eqref_format: "({number})"
    # numeric labels: author-year would print several identical "Rößler, 2010" / "Muniz et al., 2022"
    bibtex_reference_style: label
    bibtex_default_style: plain
    intersphinx_mapping: {}
    suppress_warnings: []
