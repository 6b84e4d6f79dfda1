"""The docstring sections the focus measures share, each written once (see :mod:`workbench.docstrings`).

:mod:`workbench.focus.registry` imports this module before any measure is defined, and
:func:`~workbench.focus.registry.focus_measure` fills every measure's docstring with
:func:`measure_doc`. A measure's docstring names a shared section on a line of its own:

* ``{{parameters}}``: the Parameters heading and the image parameter (``{{image}}``: the
  parameter alone); ``{{wavelet}}``, ``{{method}}``, ``{{wavelet_options}}`` (the two
  together), ``{{mother_wavelet}}``, ``{{sigma_px}}``, ``{{truncate}}``, ``{{window_px}}``,
  ``{{min_squared}}``, ``{{block_px}}``: options several measures take.
* ``{{ref_KEY_N}}``: the reference ``KEY`` of :data:`REFERENCES` cited as ``[N]``.
* ``{{returns}}``: the Returns section ``float, <label>; larger is sharper``;
  ``{{returns_entropy}}``: ``float, <label>, >= 0`` (the paper's entropies).
* ``{{examples}}``: the Examples heading and set-up (imports, the measure, a seeded sharp 8-bit
  image and its blurred copy); ``{{example_sharper}}``: the check that the sharp image
  scores higher; ``{{example_dtypes}}``: the check that the 8-bit frame and the same image
  on [0, 1] score the same.
* ``{{example_stack}}``: the set-up of the examples on a focus stack (imports and a seeded
  sharp float image, from which each example blurs its stack).

The stack and criteria functions fill theirs with :func:`workbench.docstrings.fill`.

Examples
--------
>>> print(measure_doc("{{ref_pertuz_2}}", name="m1", label="M1"))
.. [2] S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
   shape-from-focus", Pattern Recognit. 46:1415, 2013.
>>> print(measure_doc("{{returns}}", name="m1", label="M1"))
Returns
-------
float
    M1; larger is sharper.
"""

from __future__ import annotations

from workbench.docstrings import fill_text, register

__all__ = ["REFERENCES", "measure_doc"]

#: The works several measures cite, by key: the text after ``.. [N]``, continuation lines
#: indented three spaces.
REFERENCES = {
    "pertuz": """\
S. Pertuz, D. Puig and M. A. Garcia, "Analysis of focus measure operators for
   shape-from-focus", Pattern Recognit. 46:1415, 2013.""",
    "chang_compared": """\
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
   Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
   2018, Section 3.2 (one of the measures compared).""",
    "chang": """\
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
   Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators
   7(2):27, 2018, Section 3.2.""",
    "chang_eq6": """\
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
   Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
   2018, Eq. 6.""",
    "chang_eq7": """\
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and
   Visual Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27,
   2018, Eq. 7.""",
    "sun": """\
Y. Sun, S. Duthaler and B. J. Nelson, "Autofocusing in computer microscopy:
   selecting the optimal focus algorithm", Microsc. Res. Tech. 65:139, 2004.""",
    "yang": """\
G. Yang and B. J. Nelson, "Wavelet-based autofocusing and unsupervised
   segmentation of microscopic images", Proc. IEEE/RSJ IROS 2003, p. 2143.""",
    "xie": """\
H. Xie, W. Rong and L. Sun, "Construction and evaluation of a wavelet-based
   focus measure for microscopy imaging", Microsc. Res. Tech. 70:987, 2007.""",
    "krotkov": 'E. Krotkov, "Focusing", Int. J. Comput. Vis. 1:223, 1987.',
    "subbarao": """\
M. Subbarao, T.-S. Choi and A. Nikzad, "Focusing techniques", Opt. Eng.
   32:2824, 1993.""",
    "santos": """\
A. Santos et al., "Evaluation of autofocus functions in molecular cytogenetic
   analysis", J. Microsc. 188:264, 1997.""",
    "eskicioglu": """\
A. M. Eskicioglu and P. S. Fisher, "Image quality measures and their
   performance", IEEE Trans. Commun. 43:2959, 1995.""",
    "pech_pacheco": """\
J. L. Pech-Pacheco, G. Cristobal, J. Chamorro-Martinez and J. Fernandez-
   Valdivia, "Diatom autofocusing in brightfield microscopy: a comparative study",
   Proc. ICPR 2000, vol. 3, p. 314.""",
    "helmli": """\
F. S. Helmli and S. Scherer, "Adaptive shape from focus with an error
   estimation in light microscopy", Proc. ISPA 2001, p. 188.""",
    "firestone": """\
L. Firestone, K. Cook, K. Culp, N. Talsania and K. Preston, "Comparison of
   autofocus methods for automated microscopy", Cytometry 12:195, 1991.""",
    "royer": """\
L. A. Royer et al., "Adaptive light-sheet microscopy for long-term, high-
   resolution imaging in living organisms", Nat. Biotechnol. 34:1267, 2016.""",
    "kristan": """\
M. Kristan, J. Pers, M. Perse and S. Kovacic, "A Bayes-spectral-entropy-based
   measure of camera focus using a discrete cosine transform", Pattern Recognit.
   Lett. 27:1431, 2006.""",
}

#: The highest reference number a shared reference is cited under.
_MAX_CITATION = 4

#: The image parameter of every measure.
_IMAGE = """\
image : array_like, shape (H, W)
    Grey image: uint8, uint16 or float in [0, 1]. ``g`` below is the image as float64 on
    [0, 1] (integers divided by their range)."""
#: The options of the paper's wavelet measures: the mother wavelet and the computing path.
_WAVELET = """\
wavelet : str, optional
    Mother wavelet, a PyWavelets discrete wavelet name. Default ``"haar"``, the paper's
    "Haar function"; ``"db2"`` for a sensitivity run."""
_METHOD = """\
method : {"auto", "fast", "reference"}, optional
    ``"auto"`` (default) takes the exact 8-bit path for a uint8 frame and the float Haar
    path for Haar, else PyWavelets; ``"fast"`` always the float Haar path;
    ``"reference"`` PyWavelets. All give the same value to rounding."""

register(
    image=_IMAGE,
    parameters=f"Parameters\n----------\n{_IMAGE}",
    wavelet=_WAVELET,
    method=_METHOD,
    wavelet_options=f"{_WAVELET}\n{_METHOD}",
    mother_wavelet="""\
mother_wavelet : str, optional
    Mother wavelet, a PyWavelets discrete wavelet name; default ``"db6"`` as Pertuz et
    al.""",
    sigma_px="""\
sigma_px : float, optional
    Gaussian scale (px); default 2.8, Pertuz's 15-px window.""",
    truncate="""\
truncate : float, optional
    Kernel half-width in Gaussian scales; default 2.5.""",
    window_px="""\
window_px : int, optional
    Side of the square local window (px); default 15, Pertuz's ``WSize``.""",
    min_squared="""\
min_squared : float, optional
    Threshold T on the squared differences (squared [0, 1] grey units); default 0.""",
    example_stack="""\
>>> import numpy as np
>>> from scipy import ndimage
>>> import workbench as wb
>>> sharp = np.random.default_rng(0).random((32, 32))""",
    block_px="""\
block_px : int, optional
    Side of the square DCT blocks (px); default 8, as JPEG.""",
    **{
        f"ref_{key}_{n}": f".. [{n}] {text}"
        for key, text in REFERENCES.items()
        for n in range(1, _MAX_CITATION + 1)
    },
)


def measure_doc(doc: str, *, name: str, label: str) -> str:
    """A measure's docstring with its shared sections filled in.

    Parameters
    ----------
    doc : str
        The docstring as written (``{{part}}`` lines, see the module docstring).
    name : str
        The measure's registry name, which its examples call (``wb.focus.<name>``).
    label : str
        The measure's label, which its Returns section names.

    Returns
    -------
    str
        The complete numpydoc docstring.
    """
    return fill_text(
        doc,
        returns=f"Returns\n-------\nfloat\n    {label}; larger is sharper.",
        returns_entropy=f"Returns\n-------\nfloat\n    {label}, >= 0 (0 for a flat image).",
        examples=(
            "Examples\n"
            "--------\n"
            ">>> import numpy as np\n"
            ">>> from scipy import ndimage\n"
            f">>> from workbench.focus import {name}\n"
            ">>> sharp = np.random.default_rng(0).integers(0, 256, (32, 32), dtype=np.uint8)\n"
            ">>> blurred = ndimage.uniform_filter(sharp, 5)"
        ),
        example_sharper=f">>> bool({name}(sharp) > {name}(blurred))\nTrue",
        example_dtypes=f">>> bool(np.isclose({name}(sharp), {name}(sharp / 255.0)))\nTrue",
    )
