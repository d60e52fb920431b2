"""Verification and experiments: core verification (verify/), RTL and synthesis (rtl/), the
closed loop (loop/), experiments (experiments/) and benchmarks (bench/)."""
