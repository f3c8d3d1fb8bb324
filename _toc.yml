# Table of contents for the srkmk book (Jupyter Book, format jb-book).
format: jb-book
root: book/intro
chapters:
  - file: notebooks/01_theory
  - file: notebooks/02_truncation
  - file: notebooks/03_examples_rn_so3
  - file: notebooks/04_examples_sym_se3star
  - file: notebooks/05_underwater_vehicle
  - file: notebooks/06_several_noises
  - file: notebooks/07_weak_convergence
  - file: notebooks/08_magnetisation
  - file: notebooks/09_work_precision
  - file: notebooks/99_reproduction   # the last chapter: it reads every chapter's records
  - file: book/api                    # the API reference, one generated page per public object
  - file: book/bibliography
