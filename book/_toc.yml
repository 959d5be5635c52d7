# Table of contents: the landing page and one page per chapter.
# tools/check_book.py requires a figure on every page listed under `chapters`, except the
# references page (the bibliography).
format: jb-book
root: index
chapters:
  - file: 01-question
  - file: 02-model
  - file: 03-below-repose
  - file: 04-at-repose
  - file: 05-scaling-form
  - file: 06-root-selection
  - file: 07-hard-cases
  - file: 08-experiments
  - file: 09-accuracy-cost
  - file: 10-reproducibility
  - file: references
