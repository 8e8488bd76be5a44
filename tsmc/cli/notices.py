"""The command's warnings: each printed once on stderr, ``tsmc: warning: ...``, no source line.

Once whichever process raised it: the parent, or a worker running one law (which hands its
warnings back to the parent).
"""

from __future__ import annotations

import sys
from typing import TextIO

SHOWN: set[str] = set()
"""The warnings printed by this command so far (``main`` clears it when it returns)."""


def show_once(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Print a warning unless this command printed it already (``warnings.showwarning``)."""
    text = str(message)
    if text not in SHOWN:
        SHOWN.add(text)
        print(f"tsmc: warning: {text}", file=sys.stderr)
