"""``python -m model.limit_load study cut|footing`` / ``bounds``."""
import sys

from model.limit_load.cli import main

sys.exit(main())
