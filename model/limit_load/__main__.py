"""``python -m model.limit_load study cut|footing`` / ``bounds``."""
import sys

from model.limit_load import main

sys.exit(main())
