"""Table files, logs and views.

- `format` (number format, version, CRC), `tablefile` (self-describing table
  files), `tablelog` (crash-safe append-only logs), `validate` (the one gate
  for everything read from outside);
- `snapshot` (one table from whatever file holds it), `view` (inspect and
  diff as text), `export` (.npy, .csv, .json), `plots` (PNG pictures).

May import brickrl.core, brickrl.tasks (a table's shape names its task),
brickrl_sim (file kinds) and brickrl's top modules; never the brick link or
training."""
