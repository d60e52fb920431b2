"""Paper 002's experiment: a walking humanoid pushed from behind by a pendulum, and the
balance learner that learns to step out of it (issue 15; being built, docs/balance.md)."""
