"""From cores to RTL: Verilog with its JSON port map, and synthesis on the open ECP5 flow."""
