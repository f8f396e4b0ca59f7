"""Movement primitives and policy search: DMPs learned from a demonstration, then improved on a
task's return (the lecture's trajectory learning, beside the table learners)."""
