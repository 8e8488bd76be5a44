"""``python -m tsmc.cli``: the ``tsmc`` command."""

from . import main

raise SystemExit(main())
