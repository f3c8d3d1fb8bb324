# Jupyter Book configuration for the srkmk reproduction book.
# Everything here must work offline: no launch buttons, no thebe, no repository
# links, no intersphinx mappings, no analytics, and no script loaded from a CDN
# (MathJax is served from the book's own _static/, see `sphinx:` below; the
# check is tests/test_book.py::test_book_loads_no_remote_scripts).
title: "srkmk: Strong SRKMK methods for Itô SDEs on manifolds"
author: "The srkmk authors (reproducing Muniz, Ehrhardt, Günther & Winkler)"
copyright: "2026"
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
  analytics:
    google_analytics_id: ""
    plausible_analytics_domain: ""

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
  extra_extensions:
    # Serves MathJax 3.2.2 (JS + CHTML woff fonts, bundled in the wheel) from the book:
    # copies it to _build/html/_static/mathjax/ and sets mathjax_path to
    # mathjax/tex-chtml.js itself, overriding any mathjax_path set here.
    - sphinx-mathjax-offline
    # the API reference (book/api.md): one page per public object, from its numpydoc docstring
    - sphinx.ext.autodoc
    - sphinx.ext.autosummary
    - sphinx.ext.napoleon
  local_extensions:
    srkmk_api: book/_ext   # public names for constants' comments and cross-references
  config:
    # ipywidgets outputs would otherwise add require.js and the widget manager from a CDN
    nb_ipywidgets_js: {}
    # Figures: the paper's Figures 1 and 2 (chapter 5) are the book's only captioned, and so
    # only numbered, figures; with this prefix Sphinx prints them as "Figure 1" and "Figure 2",
    # the paper's names. Every other figure is a plain output described by the text around it
    # (tests/test_book.py::test_paper_figures_carry_the_paper_numbers). numfig stays on for
    # math_numfig: equations are numbered (1), (2), ... on their own counter.
    numfig: true
    numfig_format:
      figure: "Figure %s"
    math_numfig: true
    math_eqref_format: "({number})"
    # numeric labels: author-year would print several identical "Rößler, 2010" / "Muniz et al., 2022"
    bibtex_reference_style: label
    bibtex_default_style: plain
    intersphinx_mapping: {}
    # the book has no index entries: no (empty) genindex page, and no link to one
    html_use_index: false
    # nor a Python module index: the API reference (book/api.md) lists the modules itself
    html_domain_indices: false
    # etoc.toctree: the autosummary tables of book/api.md are toctrees of the generated pages,
    # which sphinx-external-toc warns about (it expects every toctree in _toc.yml)
    suppress_warnings: [etoc.toctree]
    # --- the API reference (book/api.md) ---
    # autosummary writes one stub per object to book/generated/ at every build (git-ignored)
    autosummary_generate: true
    templates_path: [book/_templates]
    autodoc_default_options:
      member-order: bysource       # a class's methods in source order (members: the class template)
    autodoc_typehints: none          # the docstrings state every type and shape, in words
    autodoc_class_signature: mixed
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    # types stay text ("callable (paths, d) -> (paths, d)", "ndarray, shape (paths, m)"), not links
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_preprocess_types: false
    # Attributes are listed like Parameters: no second description of a dataclass field
    napoleon_custom_sections: [[Attributes, params_style]]
