"""A registry of focus measures by name.

Each measure is a function of a float image in [0, 1] (already validated) and
keyword options; :func:`focus_measure` registers it and returns a public wrapper
that converts any input dtype at its entry (see :mod:`workbench.imaging`).
A measure may also have an exact path for 8-bit frames (:func:`uint8_path`), which
:meth:`FocusMeasure.evaluate` takes for a uint8 frame without converting it.
:func:`workbench.focus.stack.score_stack` converts a stack once, and not at all when
every measure asked for has an 8-bit path.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from workbench.errors import ConfigError, UnknownMeasureError
from workbench.imaging import as_float_image, checked_image

CoreMeasure = Callable[..., float]
#: ``uint8_core(frame, **options) -> float | None`` on a checked 2-D uint8 frame; None
#: when the options ask for a path it does not cover (the float core is then used).
Uint8Core = Callable[..., float | None]


@dataclass(frozen=True)
class FocusMeasure:
    """A registered focus measure.

    Attributes
    ----------
    name : str
        Registry key (snake_case), as used in configs and output tables.
    label : str
        Name for figures, e.g. ``"E_PHF2"``.
    family : str
        Operator family: ``wavelet``, ``gradient``, ``laplacian``, ``statistics``,
        ``histogram``, ...
    source : str
        Where the definition comes from (paper, equation).
    core : callable
        ``core(g, **options) -> float`` on a validated float64 image in [0, 1].
    options : tuple of str
        Keyword options the core accepts.
    paper_set : str or None
        ``"common"`` or ``"wavelet"`` for the paper's Figures 5 and 6, else None.
    uint8_core : callable or None
        An exact path for 8-bit frames on their own integer levels (same value as
        ``core`` on the frame divided by 255, to rounding), or None.
    """

    name: str
    label: str
    family: str
    source: str
    core: CoreMeasure
    options: tuple[str, ...] = field(default=())
    paper_set: str | None = None
    uint8_core: Uint8Core | None = None

    def __call__(self, image: ArrayLike, **options: object) -> float:
        """Score one image of any supported dtype."""
        return self.evaluate(image, self.check_options(options))

    def evaluate(self, image: ArrayLike, options: dict[str, object], *, name: str = "image") -> float:
        """Score one image with options already checked: the 8-bit path for a uint8 frame if
        there is one and the options allow it, else the float core on the converted image."""
        array = np.asarray(image)
        if array.dtype == np.uint8:
            value = self.score_uint8(checked_image(array, name=name), options)
            if value is not None:
                return value
        return self.core(as_float_image(array, name=name), **options)

    def score_uint8(self, frame: np.ndarray, options: dict[str, object]) -> float | None:
        """The 8-bit path's value for a checked uint8 frame; None when there is none or the
        options ask for another path (the float core is then the one to use)."""
        return None if self.uint8_core is None else self.uint8_core(frame, **options)

    def check_options(self, options: dict[str, object]) -> dict[str, object]:
        """Return ``options`` after checking every key is one this measure accepts."""
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            accepted = ", ".join(self.options) or "none"
            raise ConfigError(f"focus measure {self.name!r} has no option(s) {unknown}; accepted: {accepted}")
        return options


_REGISTRY: dict[str, FocusMeasure] = {}


def focus_measure(
    name: str,
    *,
    label: str,
    family: str,
    source: str,
    paper_set: str | None = None,
) -> Callable[[CoreMeasure], Callable[..., float]]:
    """Register ``core`` under ``name`` and return a dtype-converting public function."""

    def decorate(core: CoreMeasure) -> Callable[..., float]:
        if name in _REGISTRY:
            raise ValueError(f"focus measure {name!r} is registered twice")
        params = inspect.signature(core).parameters
        options = tuple(p for p in params if params[p].kind is inspect.Parameter.KEYWORD_ONLY)
        entry = FocusMeasure(name, label, family, source, core, options, paper_set)
        _REGISTRY[name] = entry

        @functools.wraps(core)
        def public(image: ArrayLike, **kwargs: object) -> float:
            return _REGISTRY[name](image, **kwargs)  # looked up: an 8-bit path may be added later

        public.__name__ = name
        return public

    return decorate


def uint8_path(name: str) -> Callable[[Uint8Core], Uint8Core]:
    """Register ``fn`` as the 8-bit path of the registered measure ``name``.

    ``fn(frame, **options)`` takes the measure's own keyword options and returns None
    when they ask for another path (e.g. a wavelet other than Haar).
    """

    def decorate(fn: Uint8Core) -> Uint8Core:
        entry = get_measure(name)
        if entry.uint8_core is not None:
            raise ValueError(f"focus measure {name!r} has an 8-bit path already")
        params = inspect.signature(fn).parameters
        kw = tuple(p for p in params if params[p].kind is inspect.Parameter.KEYWORD_ONLY)
        if kw != entry.options:
            raise ValueError(f"8-bit path of {name!r} takes options {kw}; the measure takes {entry.options}")
        _REGISTRY[name] = dataclasses.replace(entry, uint8_core=fn)
        return fn

    return decorate


def get_measure(name: str) -> FocusMeasure:
    """Return the registered measure ``name``.

    Raises
    ------
    UnknownMeasureError
        If no measure of that name is registered; the message lists the known names.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY))
        raise UnknownMeasureError(f"unknown focus measure {name!r}; known measures: {known}") from None


def available_measures(*, family: str | None = None) -> list[str]:
    """Names of all registered measures (optionally of one family), in registration order."""
    return [n for n, m in _REGISTRY.items() if family is None or m.family == family]


#: The paper's eleven measures (Section 3.2) in the order the text lists them.
PAPER_MEASURES = (
    "e_thf1",
    "e_phf2",
    "normalized_variance",
    "histogram_entropy",
    "energy_laplacian",
    "tenenbaum",
    "smd",
    "m_w",
    "m1",
    "m2",
    "m3",
)


def paper_measures() -> list[str]:
    """The paper's eleven measures (Section 3.2), in the order of its Figures 5 and 6."""
    return list(PAPER_MEASURES)


def score(name: str, image: ArrayLike, **options: object) -> float:
    """Score one image of any supported dtype with measure ``name``.

    The image is converted at entry (integers by their range, floats must lie in
    [0, 1]): a uint8 frame scored as if it were on [0, 1] would invert the wavelet
    entropies. :func:`workbench.focus.score_stack` converts a whole stack once.
    """
    return float(get_measure(name)(image, **options))


#: Pertuz, Puig & Garcia 2013's 28 operators (``fmeasure.m`` abbreviations, lower case), alphabetical.
PERTUZ_MEASURES = (
    "acmo",
    "bren",
    "cont",
    "curv",
    "dcte",
    "dctr",
    "gder",
    "glva",
    "gllv",
    "glvn",
    "grae",
    "grat",
    "gras",
    "helm",
    "hise",
    "hisr",
    "lape",
    "lapm",
    "lapv",
    "lapd",
    "sfil",
    "sfrq",
    "teng",
    "tenv",
    "vola",
    "wavs",
    "wavv",
    "wavr",
)

#: Royer et al. 2016's normalised DCT and Haar Shannon entropies.
ROYER_MEASURES = ("dcts", "haar_entropy")

#: Every measure of the literature in the order of ``focus=all``: the paper's, Pertuz's, Royer's.
ALL_MEASURES = PAPER_MEASURES + PERTUZ_MEASURES + ROYER_MEASURES

#: Ablations of the paper's two entropies (``focus=ablation``): the same subbands summed as
#: energy, without the entropy's ``-ln c^2`` weight. Not in ``focus=all``: they are not
#: measures of the literature, they show what the entropy does to a curve.
ABLATION_MEASURES = ("thf1_energy", "phf2_energy")
