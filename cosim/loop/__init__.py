"""The closed loop, robot-agnostic: controller ports (models, Amaranth, cocotb), the buses
behind the hardware ports, the episode loop and the launch of a job on a backend."""
