"""`python -m brickrl`: the same CLI as the `brickrl` command."""

from __future__ import annotations

from brickrl.cli.main import main

raise SystemExit(main())
