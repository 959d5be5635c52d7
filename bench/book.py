"""What book/08-accuracy-cost.md reads: the benchmark JSON, or a QUICK study run on the spot.

``load(quick_build)``:

* full build: ``bench/results/*.json`` (``make bench``) where present, else the QUICK
  results ``bench/results/quick/*.json`` (``make bench QUICK=1``);
* QUICK build (``SANDPILE_QUICK=1``): the QUICK results;
* whatever the page needs and neither holds (the accuracy study, and the plastic/elastic
  ratios with the Newton split) is run now, QUICK-sized, through the bench module (FE runs
  through ``model.cache.cached_run``, so a rebuild reuses them) and written to
  ``bench/results/quick/``. The MPI, scaling and target benchmarks are shown only when
  their JSON exists (they need ``mpirun`` or take minutes).

Returns ``{name: (data, source)}`` with source ``"full"``, ``"quick"`` or ``"quick, run now"``.
"""
from __future__ import annotations

from .common import read_json

NAMES = ("accuracy", "plastic_vs_elastic", "newton_split", "throughput", "linear_solvers", "scaling", "mpi",
         "targets")
#: what the page runs itself when missing (name -> runner)
RUN_IF_MISSING = ("accuracy", "plastic_vs_elastic")


def load(quick_build: bool) -> dict:
    out = {}
    for name in NAMES:
        data, source = None, None
        if not quick_build:
            data, source = read_json(name, quick_mode=False), "full"
        if data is None:
            data, source = read_json(name, quick_mode=True), "quick"
        out[name] = (data, source if data is not None else None)
    missing = [n for n in RUN_IF_MISSING if out[n][0] is None]
    if missing:
        import os
        os.environ["BENCH_QUICK"] = "1"
        if "accuracy" in missing:
            from .accuracy import study
            study(quick_mode=True)
        if "plastic_vs_elastic" in missing:
            from .perf import default_scenes
            default_scenes(repeats=3)
        for name in NAMES:
            if out[name][0] is None:
                data = read_json(name, quick_mode=True)
                out[name] = (data, "quick, run now" if data is not None else None)
    return out
