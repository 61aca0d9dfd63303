"""The paper's data (Boryga et al. 2025, section 3), shared by the tests."""

import math

from headland_turns.core.steering import Vehicle

RMIN = 3.25
SPEED = 2.0 * math.pi / 3.0
VEHICLE_II = Vehicle('II', ltf=0.65, ltr=0.8, btf=1.65, btr=0.8)
VEHICLE_I = Vehicle('I', ltf=0.65, ltr=0.8, btf=1.65, btr=0.8)
