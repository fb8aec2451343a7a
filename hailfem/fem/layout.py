"""Index names of the flat parameter, energy and status arrays the kernels share.

The compiled loop takes plain arrays; these constants name their slots (numba
freezes module-level integers at compile time, so they cost nothing).
"""

# float parameters (par)
BULK, SHEAR, DENSITY, YIELD, HARDENING, TENSION = 0, 1, 2, 3, 4, 5
Q_QUAD, Q_LIN, PENALTY_K, DAMPING, FRICTION, GRAVITY = 6, 7, 8, 9, 10, 11
FAIL_DELAY, DISTORTION, MIN_STEP, SAFETY, DT_REF, DT_CONTACT = 12, 13, 14, 15, 16, 17
N_PAR = 18

# integer parameters (ipar)
FAILURE_MODE, CONTACT_MODE, NODAL_PRESSURE, ERODE_DISTORTED = 0, 1, 2, 3
N_IPAR = 4
FAIL_NONE, FAIL_ERODE, FAIL_CRUSH = 0, 1, 2
CONTACT_PENALTY, CONTACT_KINEMATIC = 0, 1

# energy ledger (energy), J; the last three slots carry half-step terms between calls
E_KINETIC, E_ELASTIC, E_PLASTIC, E_VISCOUS, E_CONTACT, E_ERODED, E_EXTERNAL, E_INITIAL = range(8)
E_KINETIC_HALF, E_CONTACT_HALF, E_EXTERNAL_HALF = 8, 9, 10
N_ENERGY = 11
N_LEDGER = 8
ENERGY_NAMES = (
    "kinetic",
    "elastic",
    "plastic",
    "viscous",
    "contact",
    "eroded",
    "external_work",
    "initial",
)

# clock: time, previous step, next step, steps taken, smallest step, largest step
T_NOW, DT_OLD, DT_NEW, STEP, DT_SMALLEST, DT_LARGEST = range(6)
N_CLOCK = 6

# element status
ACTIVE, FAILED, ERODED = 0, 1, 2

# kernel return codes and info slots
OK, BUFFER_FULL, NOT_FINITE, INVERTED, STEP_COLLAPSED = 0, 1, 2, 3, 4
INFO_WRITTEN, INFO_ELEMENT, INFO_NODE, INFO_ERODED_NOW = 0, 1, 2, 3
N_INFO = 4
