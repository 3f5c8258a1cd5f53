"""Contact mechanics of wheel and rail (seed §1.3, §1.4.3): pure numpy, batched over contacts.

creepages (1.27-1.29), Hertz ellipses, Kalker coefficients, creep-force laws (linear (1.30),
Shen-Hedrick-Elkins, Johnson-Vermeulen, FASTSIM, Polach), flange contact, wear number, Y/Q.
Conventions: docs/conventions.md.
"""

from wheelrail_mj.kernels.mechanics import contact_mechanics
from wheelrail_mj.mechanics.creepage import V_MIN, Creepages, creepages
from wheelrail_mj.mechanics.flange import FlangeForce, flange_force, y_over_q
from wheelrail_mj.mechanics.hertz import HertzContact, hertz_contact
from wheelrail_mj.mechanics.kalker import kalker_coefficients
from wheelrail_mj.mechanics.laws import LAWS, CreepForces, creep_forces, friction_work

__all__ = [
    "LAWS", "V_MIN", "CreepForces", "Creepages", "FlangeForce", "HertzContact",
    "contact_mechanics", "creep_forces",
    "creepages", "flange_force", "friction_work", "hertz_contact", "kalker_coefficients",
    "y_over_q",
]
