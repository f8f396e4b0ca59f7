"""Training and evaluation.

- `light`: `brickrl train` in the light room on any backend (emulator,
  in-process C brick, mirror); `cliff`: cliff walking;
- `evaluation`: scores that tell the truth (many starts, baselines);
  `selection`: which of a run's tables to keep; `study`: many seeds at once.

May import every layer below it (core, protocol, tasks, tables, brick),
brickrl_sim and brickrl's top modules; never the CLI: what it is asked
to do arrives as typed settings (LightSettings, CliffSettings)."""
