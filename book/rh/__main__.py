"""``python -m rh write-record | record-build SECONDS MODE [STAMP]`` (run from book/ by the
Makefile): the build record of ``make report`` (:mod:`rh.record`)."""
import sys

from .record import main

sys.exit(main(sys.argv[1:]))
