"""Focus measures, stack scoring, focus-curve criteria, peak search and depth estimation.

Measures register themselves by name when their family module is imported; this
package imports every family so the registry is complete: the paper's eleven
(``wavelet``, ``gradient``, ``laplacian``, ``statistics``, ``histogram``), Pertuz et al.
2013's 28 operators (in those modules and ``dct``, ``misc``) and Royer et al. 2016's
entropies (``entropy``). ``search`` (virtual focus drive, strategies) and ``depth``
(two-plane identification, Eq. 9) are imported on demand.
"""

from workbench.errors import UnknownMeasureError
from workbench.focus import dct, entropy, gradient, histogram, laplacian, misc, statistics, wavelet
from workbench.focus.criteria import (
    EXTRA_COLUMNS,
    SUMMARY_COLUMNS,
    combined_score,
    subpeak_gaussian,
    summarise_curve,
    summarise_curves,
    summarise_focus,
)
from workbench.focus.registry import (
    FocusMeasure,
    available_measures,
    focus_measure,
    get_measure,
    paper_measures,
    score,
)
from workbench.focus.stack import CURVE_COLUMNS, StackScorer, StackScores, normalise_curve, score_stack

__all__ = [
    "CURVE_COLUMNS",
    "EXTRA_COLUMNS",
    "SUMMARY_COLUMNS",
    "FocusMeasure",
    "StackScorer",
    "StackScores",
    "UnknownMeasureError",
    "available_measures",
    "combined_score",
    "dct",
    "entropy",
    "focus_measure",
    "get_measure",
    "gradient",
    "histogram",
    "laplacian",
    "misc",
    "normalise_curve",
    "paper_measures",
    "score",
    "score_stack",
    "statistics",
    "subpeak_gaussian",
    "summarise_curve",
    "summarise_curves",
    "summarise_focus",
    "wavelet",
]
