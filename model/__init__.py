"""sandpile-wedge: the Mohr-Coulomb sandpile model.

The Python entry point is :func:`model.run` (``model.api.run``), which does what
``sandpile run`` does::

    from model import run
    summary = run("below-repose", **{"mesh.refine": 0.5})

It is imported on first use, so ``import model`` (and the CLI's ``--version``) loads no
finite-element stack.
"""
__all__ = ["run"]


def __getattr__(name):
    if name == "run":
        from model.api import run
        return run
    raise AttributeError(f"module 'model' has no attribute {name!r}")
