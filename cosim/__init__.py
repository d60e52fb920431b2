"""Verification harness: one scenario layer run on the Amaranth simulator and under cocotb."""
