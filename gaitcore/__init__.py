"""gaitcore: a learning gait controller for a small humanoid robot, as fixed-point hardware.

Subpackages: :mod:`gaitcore.hdl` (Amaranth cores), :mod:`gaitcore.golden` (float and
bit-true models), :mod:`gaitcore.cosim` (verification harness, closed-loop bridge),
:mod:`gaitcore.sim` (MuJoCo robot, field, platform).
"""

__version__ = "0.1.0"
