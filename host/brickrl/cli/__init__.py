"""The command line: `brickrl` and its subcommands.

- `main`: the parser and the dispatch; `args`: argparse `type=` functions;
  `limits`: bounds that join arguments; `commands`: inspect, diff, export,
  plot, upload, monitor, run, emulate, flash; `pour`: `brickrl pour`.

The top layer: may import every layer below. Arguments become typed
settings here; nothing below sees argparse."""
