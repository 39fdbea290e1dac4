"""``python -m morphomesh``: the command line (see `morphomesh.cli`)."""

from .cli import main

raise SystemExit(main())
