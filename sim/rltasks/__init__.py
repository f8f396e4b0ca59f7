"""The lecture's classic tasks for the trace learners: the random walks
(5 and 19 states) and their float64 learners; the ball in a cup. Imports
numpy only, never the host package (`brickrl`)."""
