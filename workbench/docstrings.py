"""Shared docstring sections: a parameter, a reference or an example set-up written once.

Many public functions take the same parameter (a grey image, a stack), cite the same
paper or start their examples from the same test images. Such a section is
registered once by name with :func:`register`, and a docstring names it on a line
of its own as ``{{name}}``; :func:`fill` (a decorator, or a call on a module's
``__doc__``) replaces that line with the section, indented like the line. The
rendered docstring, which ``help()``, the API reference and the doctests read, is
complete numpydoc; the source shows one line where the shared text goes.

Examples
--------
>>> register(demo_image="image : array_like\\n    A grey image.")
>>> @fill
... def f(image):
...     '''Do something.
...
...     Parameters
...     ----------
...     {{demo_image}}
...     '''
>>> print(f.__doc__.splitlines()[4].strip())
image : array_like
"""

from __future__ import annotations

import inspect
import re
from typing import Any, TypeVar

__all__ = ["fill", "fill_module", "fill_text", "register"]

T = TypeVar("T")

_PARTS: dict[str, str] = {}
_TOKEN = re.compile(r"^(?P<indent>[ \t]*)\{\{(?P<name>[a-z0-9_]+)\}\}[ \t]*$", re.MULTILINE)


def register(**parts: str) -> None:
    """Register named docstring sections (plain text, no leading indentation).

    Parameters
    ----------
    **parts : str
        Section name -> text; a name may be registered again only with the same text.

    Raises
    ------
    ValueError
        A name registered before with another text.
    """
    for name, text in parts.items():
        text = text.strip("\n")
        if _PARTS.get(name, text) != text:
            raise ValueError(f"docstring part {name!r} is registered with another text")
        _PARTS[name] = text


def fill_text(doc: str, **parts: str) -> str:
    """``doc`` with each ``{{name}}`` line replaced by the registered section, indented like it.

    Parameters
    ----------
    doc : str
        A docstring.
    **parts : str
        Sections for this docstring only (name -> text, e.g. one that names the
        function documented); they take precedence over the registered ones.

    Returns
    -------
    str
        The docstring with its shared sections in place.

    Raises
    ------
    KeyError
        A ``{{name}}`` that no section is registered under.

    Examples
    --------
    >>> print(fill_text("Returns\\n    {{result}}", result="float\\n    The value."))
    Returns
        float
            The value.
    """
    known = {**_PARTS, **{name: text.strip("\n") for name, text in parts.items()}}

    def section(match: re.Match[str]) -> str:
        name = match.group("name")
        if name not in known:
            raise KeyError(f"no docstring part {name!r} is registered; known: {sorted(known)}")
        indent = match.group("indent")
        return "\n".join(indent + line if line else "" for line in known[name].splitlines())

    return _TOKEN.sub(section, doc)


def fill(obj: T) -> T:
    """Decorator: fill the shared sections of a function's or class's docstring (see :func:`fill_text`).

    Parameters
    ----------
    obj : function or class
        What the docstring belongs to.

    Returns
    -------
    function or class
        ``obj`` itself, its ``__doc__`` filled.
    """
    doc: Any = getattr(obj, "__doc__", None)
    if doc:
        obj.__doc__ = fill_text(doc)
    return obj


def fill_module(namespace: dict[str, Any]) -> None:
    """Fill the shared sections of a module's docstring and of its classes', methods' and functions'.

    A module ends with ``fill_module(globals())``, so that no docstring it defines is
    left with a bare ``{{name}}`` for want of a decorator.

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
