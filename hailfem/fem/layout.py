"""Slot names of the small arrays the kernels share, and the codes they return.

numba freezes module-level integers at compile time, so they cost nothing.
"""

# energy ledger (energy), J; the last slots carry half-step terms between calls and the
# (constant) kinetic energy of the free particles that no longer take part
E_KINETIC, E_ELASTIC, E_PLASTIC, E_VISCOUS, E_CONTACT, E_ERODED, E_EXTERNAL, E_INITIAL = range(8)
E_KINETIC_HALF, E_CONTACT_HALF, E_EXTERNAL_HALF, E_KINETIC_ASLEEP = 8, 9, 10, 11
N_ENERGY = 12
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

# element status: intact, failed (crushed ice, still in the mesh), floored (crushed ice past
# the distortion floor, kept as a compression-only plateau), or gone, and why
ACTIVE, FAILED, FLOORED, ERODED, ERODED_DISTORTED, ERODED_INVERTED, ERODED_DISPERSED = range(7)
GONE = ERODED  # status >= GONE: the element has left the mesh (its mass stays as debris)
STATUS_NAMES = (
    "intact",
    "failed",
    "floored",
    "eroded_tension",
    "eroded_distortion",
    "eroded_inverted",
    "eroded_dispersed",
)

# kernel return codes and info slots
OK, BUFFER_FULL, NOT_FINITE, INVERTED, STEP_COLLAPSED = 0, 1, 2, 3, 4
INFO_WRITTEN, INFO_ELEMENT, INFO_NODE, INFO_ERODED_NOW = 0, 1, 2, 3
N_INFO = 4
