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
  - file: root-selection
  - file: 06-hard-cases
  - file: 07-experiments
  - file: 08-accuracy-cost
  - file: 09-reproducibility
  - file: references
