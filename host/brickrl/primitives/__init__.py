"""Movement primitives and policy search: DMPs learned from a demonstration, then improved on a
task's return (the lecture's trajectory learning, beside the table learners).

May import numpy, matplotlib (plots only) and brickrl_sim.pouring (the pour_* modules and
plots); nothing else of brickrl (README.md in this folder)."""
