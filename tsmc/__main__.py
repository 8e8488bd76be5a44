"""``python -m tsmc``: the same as the ``tsmc`` command."""

from .cli import main

raise SystemExit(main())
