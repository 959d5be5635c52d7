"""Switches read from the environment: the one QUICK switch of the book and the
benchmarks (``SANDPILE_QUICK=1``, set by ``make report QUICK=1``; the benchmarks also
read ``BENCH_QUICK``, set by ``make bench QUICK=1``). A switch is on when its variable is
one of :data:`TRUE_WORDS` (case and surrounding blanks ignored), as the Makefile reads
``QUICK``. Read at every call (a build or a test may change the environment)."""
from __future__ import annotations

import os

#: the values that turn a switch on
TRUE_WORDS = ("1", "true", "yes", "on")
#: the QUICK switch: coarse meshes and smaller studies
QUICK_ENV = "SANDPILE_QUICK"


def env_flag(*names: str) -> bool:
    """Whether any of the environment variables ``names`` is on (:data:`TRUE_WORDS`)."""
    return any(os.environ.get(name, "0").strip().lower() in TRUE_WORDS for name in names)


def quick(*also: str) -> bool:
    """The QUICK switch: ``SANDPILE_QUICK`` (or one of the variables ``also``) is on."""
    return env_flag(*also, QUICK_ENV)
