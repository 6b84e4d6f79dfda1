"""The docstring sections the rig's modules share, registered once (see :mod:`workbench.docstrings`).

A rig module whose docstrings name a section as ``{{name}}`` imports
:func:`~workbench.docstrings.fill_module` from here (which registers the sections)
and ends with ``fill_module(globals())``.
"""

from __future__ import annotations

from workbench.docstrings import fill_module, register

__all__ = ["fill_module"]

_HEADING = "References\n----------\n"

#: The paper, as the rig's docstrings cite it; the section they point to follows on the next line.
CHANG_CHIEN_2018 = """\
R.-J. Chang and Y.-C. Chien, "Polymer Microgripper with Autofocusing and Visual
Tracking Operations to Grip Particle Moving in Liquid", Actuators 7(2):27, 2018,"""

#: The score interval of the trials' success rates.
WILSON_1927 = """\
E. B. Wilson, "Probable inference, the law of succession, and statistical
inference", Journal of the American Statistical Association 22(158):209-212, 1927."""

register(
    rig_references_chang_chien_2018=_HEADING + CHANG_CHIEN_2018,
    # a success rate, against the paper's
    rig_references_success_rate=(
        f"{_HEADING}{WILSON_1927}\n\n{CHANG_CHIEN_2018}\nSection 5 (8 grips in 10 trials at 0.6 mm/s)."
    ),
    # every rig error but GraspFailure takes its message only
    rig_error_parameters="""\
Parameters
----------
message : str
    What was commanded and what the limit or expectation was (one line).""",
)
