"""Synthesizable Amaranth cores of the gait controller."""
