"""The docstring sections the rig's modules share, registered once (see :mod:`workbench.docstrings`).

A rig module whose docstrings name a section as ``{{name}}`` ends with
``fill_module(globals())``: importing this module registers the sections, and the
call fills them into the docstrings of everything the module defines, so no
docstring is left with a bare ``{{name}}`` for want of a decorator.
"""

from __future__ import annotations

import inspect
from typing import Any

from workbench.docstrings import fill, fill_text, register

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


def fill_module(namespace: dict[str, Any]) -> None:
    """Fill the shared sections of a module's docstring and of its classes', methods' and functions'.

    Parameters
    ----------
    namespace : dict
        The module's ``globals()``; only what the module itself defines is filled.
    """
    name = namespace["__name__"]
    if namespace.get("__doc__"):
        namespace["__doc__"] = fill_text(namespace["__doc__"])
    for obj in list(namespace.values()):
        if getattr(obj, "__module__", None) != name:
            continue
        if inspect.isclass(obj):
            fill(obj)
            for member in vars(obj).values():
                if inspect.isfunction(member):
                    fill(member)
        elif inspect.isfunction(obj):
            fill(obj)
