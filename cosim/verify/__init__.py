"""Verification of single cores: the scenario harness, the per-core benches and their cocotb
test modules, and the one helper every cocotb build and run goes through."""
