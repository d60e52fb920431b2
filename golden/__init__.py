"""Reference models: floating-point (numpy) and bit-true fixed-point (numpy integers).

Nothing in this package imports Amaranth or a simulator: the same functions serve the
Amaranth-simulator tests, the cocotb testbenches and the fast training loop.
"""
