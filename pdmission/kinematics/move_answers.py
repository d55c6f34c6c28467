"""What the compiled move check (:func:`pdmission.kinematics.bodies.move_pass`) answers, and the slack it keeps: no
numba here, so that a plan running the install's compiled kernels reads them without loading the JIT."""

from __future__ import annotations

CLEAR, BLOCKED, UNDECIDED = 1, 0, 2
"""Every pose of the move clear; a pose not clear; a pose whose sensor's enclosing capsule overlaps a link, which
only the housing's exact shape (coal) decides."""
CERTIFY_SLACK_MM = 1e-6
"""How much of a measured pose's clearance the move check keeps back when it certifies the poses around it: far
more than the round-off of a distance or of a sample's joints (about 1e-12 mm), so that a pose it leaves out is
clear by the measure the clearance pass would give it."""
