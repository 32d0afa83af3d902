"""The hand-written C of every variant, kept as template files next to this module.

``prelude.c`` (the includes and attributes every source starts with), ``contact.c`` (the
contact-statistics accumulator every RK4 loop feeds), ``runtime.c`` (the integrator runtime),
``ensemble.c`` (the ensemble loops), ``inputs.c`` (the model-input entry points and the RK4 loop with input
sources) and ``runtime.h`` (the entry-point documentation of the header) are C in
which ``GS_FN(name)`` stands for the variant's function ``<v>_name`` and ``GS_NAME`` for its
constant ``<V>_NAME``; :func:`render` substitutes both, so the generated C names everything
plainly. A leading comment that starts with ``/* Template:`` is a note about the template and
is not copied.
"""

from __future__ import annotations

import functools
import re
from importlib import resources

_FN = re.compile(r"\bGS_FN\((\w+)\)")
_CONST = re.compile(r"\bGS_(\w+)")


@functools.cache
def read(name: str) -> str:
    """The text of template ``name`` (``runtime.c`` …) without its note."""
    text = resources.files(__package__).joinpath(name).read_text(encoding="utf-8")
    if text.startswith("/* Template:"):
        text = text[text.index("*/\n") + 3:]
    return text


def render(name: str, prefix: str) -> str:
    """Template ``name`` for the variant with C prefix ``prefix``."""
    text = _FN.sub(lambda m: f"{prefix}_{m.group(1)}", read(name))
    return _CONST.sub(lambda m: f"{prefix.upper()}_{m.group(1)}", text)
