"""The Findings table that ends every chapter (claim | measured | criterion | holds) and
:func:`verdict`, which words a conclusion from the measured truth value."""
from __future__ import annotations

import numpy as np

from .display import md_table


HOLDS_TEXT = {True: "yes", False: "no", None: "not resolved in this build"}


class Finding:
    """One row of a chapter's Findings table: a claim, the number it rests on (as text,
    formatted from a computed value), the criterion stated on the page, and whether it
    holds in this build (True, False, or None: not resolved by this build's numbers)."""

    def __init__(self, claim: str, measured: str, criterion: str, holds):
        if holds is not None and not isinstance(holds, (bool, np.bool_)):
            raise TypeError(f"holds must be True, False or None, not {holds!r}")
        self.claim, self.measured, self.criterion = claim, measured, criterion
        self.holds = None if holds is None else bool(holds)


def verdict(holds, yes: str, no: str, unresolved: str = "is not resolved in this build") -> str:
    """The wording of a conclusion, chosen by the measured ``holds`` (True/False/None)."""
    if holds is None:
        return unresolved
    return yes if holds else no


def findings_table(findings):
    """The Findings table that ends a chapter: claim | measured | criterion | holds."""
    return md_table(["claim", "measured", "criterion", "holds"],
                    [[f.claim, f.measured, f.criterion, HOLDS_TEXT[f.holds]] for f in findings])
