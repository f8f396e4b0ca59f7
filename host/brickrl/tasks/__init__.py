"""Tasks and brains: what a brick runs, in Python bit for bit, and what drives
a simulated robot.

- `tony`, `tony_vec` (the Tony Tank, firmware/core/tony.c), `seek` (the
  first improved seeker), `reflex` (learned seeking over a scripted bump
  escape, `brickrl train`'s default), `registry` (the tasks by name and by
  DBC id),
  `cliff` (cliff walking, vectorised);
- `brains`: the light seeker's deciders (greedy table, mirror learner, the C
  brick in-process, Braitenberg, random); `app_loop`: tony_app.c's loop
  replayed; `episodes`: a brain driving N robots in the light room;
- `vectors`: the vector scripts that drive the C core and the mirror alike.

May import brickrl.core, brickrl.protocol (the C brick as a brain),
brickrl_sim and brickrl's top modules; never tables, the brick link or
training."""
