"""`python -m brickrl`: the same CLI as the `brickrl` command."""

from __future__ import annotations

from .cli import main

raise SystemExit(main())
