"""The twins of the C core (firmware/core) and their bindings.

- `fixedpoint`: the core's number formats, parameters and constants, as the C
  headers define them; `rng`: its xorshift32, bit for bit;
- `mirror` (qcore.c), `mirror_vec` (many learners at once), `mirror_trace`
  (qtrace.c, qvalue.c): Python twins that produce the C core's bytes;
- `corelib`, `tracelib`: ctypes bindings of build/host/libqcore.so;
- `trace_vectors`: the trace learners' vector scripts, shared with the C tools.

May import numpy and brickrl's top modules (paths); nothing else of brickrl.
Everything above builds on these numbers, so they depend on nothing above."""
