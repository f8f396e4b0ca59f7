"""The brick: everything that runs, flashes or talks to one.

- `emulator`: build/host/brick_emu as a process, its sensors fed by the
  light room (software in the loop);
- `flash`, `flash_checks`, `brickos_memory` (with `brickos_boot.json`, what
  Debian's brickOS kernel allocates at boot): getting a program onto an RCX
  and refusing one that would not fit or not pair;
- `keys`: where the host keeps a brick's pairing key;
- `run`: training against a real brick; `monitor`: a live view of one.

May import brickrl.protocol, brickrl.tasks, brickrl.tables, brickrl.core,
brickrl_sim and brickrl's top modules; never training or the CLI."""
