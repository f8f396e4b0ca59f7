"""brickrl_sim: the simulated worlds, importable without the host package.

- `brickrl_sim.lightroom`: the Tony Tank's light room (rooms as TOML, one
  robot physics, vectorised; a Gymnasium environment);
- `brickrl_sim.pouring`: a tilted container pouring onto a scale;
- `brickrl_sim.rltasks`: the lecture's classic tasks (random walks, ball in a cup).

May import numpy and gymnasium, never `brickrl`: the host imports the
simulator, not the other way round."""
