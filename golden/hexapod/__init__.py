"""Paper 003's hexapod: its geometry and joint conventions, the tripod gait and the leg IK.

:mod:`.geometry` (the facts the models and the MuJoCo robot share: Table 11's links, the
body, the leg numbering of Fig. 1 and Table 5, joint axes), :mod:`.ik` (coxa-femur-tibia
inverse and forward kinematics, float), :mod:`.gait` (the open-loop tripod gait, float),
:mod:`.learning` (the distributed per-leg learner of Algorithms 1-2 and Table 10's rewards,
float and bit-true, on :mod:`gaitcore.golden.learner`), :mod:`.leg_motion` (a leg's foot
path for a protraction or retraction), :mod:`.stability` (the support polygon, Fig. 8),
:mod:`.steering` (the gait's turn and translation commands, float), :mod:`.navigation` and
:mod:`.navigation_bittrue` (the navigation level of Sect. 4.3, eq. 9-11, float and
bit-true), :mod:`.steering_bittrue` (the steered gait, bit-true), :mod:`.ik_bittrue` (the
leg IK, bit-true) and :mod:`.controller` (the controller core's model per control tick,
composing the bit-true models).
Our reading of the paper: docs/hexapod.md.
"""

# The package registers the formats of its bit-true models when imported: `gaitcore
# formats` (docs/fixed-point.md) imports golden's top-level modules and packages only.
from gaitcore.golden.hexapod import navigation_bittrue  # noqa: F401
