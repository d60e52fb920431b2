"""Paper 003's navigation with the hexapod controller's core in the loop (issue 16: hardware
in the loop on fixed, amaranth, icarus and verilator, bit-identical; docs/hexapod.md, "The
hexapod in the hardware loop")."""
