"""Lumped mechanical models of the bottle contents (one per material).

MuJoCo has no fluid or granular solver inside a container, so each content is an
*equivalent mechanical model*: its moving mass rides on slide joints along the bottle axis,
with a per-material spring (restoring force of the free surface / pile), viscous damping,
Coulomb friction (``frictionloss``) and soft end walls (joint limits). The rest of the mass
is fixed to the bottle. See ``descr/bottle_rotation.rst`` for the physics and its limits.
"""

from dataclasses import dataclass, field, replace

import numpy as np

G = 9.81


@dataclass(frozen=True)
class ContentModel:
    """Parameters of one content (SI units).

    Attributes
    ----------
    name : str
    mass_kg : float
        Total content mass.
    kind : {"lumped", "beads", "rigid", "empty"}
        ``lumped``: one moving mass on one slide joint; ``beads``: ``n_bodies`` soft spheres
        on slide joints colliding with each other; ``rigid``: all mass fixed at the bottle
        centre; ``empty``: no content.
    moving_fraction : float
        Part of the mass that moves (the rest is fixed to the bottle at its centre).
    stiffness : float
        Spring of each moving body towards the bottle centre (N/m).
    damping : float
        Viscous damping of each moving body relative to the bottle (N s/m).
    friction_angle_deg : float or tuple of float
        Coulomb friction of each moving body, as the tilt at which it starts to slide
        (``frictionloss = m g sin(angle)``); a ``(low, high)`` range draws one angle per body
        and trial.
    travel_m : float
        Half travel of the moving mass between the end walls.
    wall_solref : tuple of float
        ``(time constant, damping ratio)`` of the end walls (joint limits).
    bead_radius_m : float
        Radius of the beads (``kind="beads"``).
    bead_solref : tuple of float
        Softness of bead-bead contacts.
    sound : dict
        Timbre of the synthesised sound (see ``_sound.py``).
    """

    name: str
    mass_kg: float
    kind: str = "lumped"
    moving_fraction: float = 1.0
    n_bodies: int = 1
    stiffness: float = 0.0
    damping: float = 0.0
    friction_angle_deg: object = 0.0
    travel_m: float = 0.045
    wall_solref: tuple = (0.01, 1.0)
    bead_radius_m: float = 0.014
    bead_solref: tuple = (0.01, 0.5)
    sound: dict = field(default_factory=dict)

    @property
    def moving_mass_kg(self):
        return self.mass_kg * self.moving_fraction if self.kind in ("lumped", "beads") else 0.0

    def jittered(self, rng, scale=0.05):
        """A copy with stiffness, damping and friction varied by about ``scale`` (one trial)."""

        def jit(v):
            return float(v * (1.0 + scale * rng.uniform(-1, 1)))

        fa = self.friction_angle_deg
        fa = tuple(jit(a) for a in fa) if isinstance(fa, tuple) else jit(fa)
        return replace(self, stiffness=jit(self.stiffness), damping=jit(self.damping),
                       friction_angle_deg=fa)

    def friction_angles(self, rng):
        """One friction angle (deg) per moving body."""
        fa = self.friction_angle_deg
        if isinstance(fa, tuple):
            return rng.uniform(fa[0], fa[1], size=self.n_bodies)
        return np.full(self.n_bodies, float(fa))


def _natural_stiffness(mass, freq_hz):
    return mass * (2 * np.pi * freq_hz) ** 2


# water: first sloshing mode of a ~0.19 m long column (~1.6 Hz), lightly damped (2%),
# slams into the end walls at each reversal (bouncy walls).
_W_MOV = 0.70 * 0.8
WATER = ContentModel(
    name="water",
    mass_kg=0.70,
    moving_fraction=0.8,
    stiffness=_natural_stiffness(_W_MOV, 1.6),
    damping=2 * 0.05 * np.sqrt(_natural_stiffness(_W_MOV, 1.6) * _W_MOV),
    friction_angle_deg=0.0,
    travel_m=0.045,
    wall_solref=(0.04, 0.5),
    sound={"slosh": 1.0, "impact": 1.0, "grain": 0.0, "modes_hz": (310.0, 720.0, 1450.0),
           "decay_s": 0.06, "noise_band_hz": (150.0, 900.0)},
)

# slurry: over-damped (damping ratio ~3): follows the tilt with a lag of c/k ~ 0.45 s,
# never reaches the walls hard (dead walls).
_S_MOV = 0.75 * 0.9
_S_K = 120.0
SLURRY = ContentModel(
    name="slurry",
    mass_kg=0.75,
    moving_fraction=0.9,
    stiffness=_S_K,
    damping=0.45 * _S_K,
    friction_angle_deg=2.0,
    travel_m=0.045,
    wall_solref=(0.03, 2.0),
    sound={"slosh": 0.35, "impact": 0.15, "grain": 0.0, "modes_hz": (180.0, 420.0, 900.0),
           "decay_s": 0.02, "noise_band_hz": (60.0, 400.0)},
)

# rice: a granular pile sticks until the tilt passes its angle of repose (~27 deg), then
# slides across the bottle (Coulomb friction, weak restoring force) and hits the far wall.
RICE = ContentModel(
    name="rice",
    mass_kg=0.50,
    moving_fraction=0.85,
    stiffness=4.0,
    damping=1.5,
    friction_angle_deg=27.0,
    travel_m=0.05,
    wall_solref=(0.03, 1.0),
    sound={"slosh": 0.0, "impact": 0.6, "grain": 1.0, "modes_hz": (1900.0, 3300.0, 5200.0),
           "decay_s": 0.012, "noise_band_hz": (2500.0, 7000.0)},
)

# gummies: eight soft sticky bodies on two lanes; each sticks until its own tilt threshold
# (15-45 deg, drawn per trial) and then tumbles, bumping into the others: staircase-like
# shifts of the mass, different from rotation to rotation.
GUMMIES = ContentModel(
    name="gummies",
    mass_kg=0.45,
    kind="beads",
    moving_fraction=1.0,
    n_bodies=8,
    stiffness=0.0,
    damping=0.15,
    friction_angle_deg=(15.0, 45.0),
    travel_m=0.07,
    wall_solref=(0.015, 0.5),
    bead_radius_m=0.0125,
    bead_solref=(0.012, 0.5),
    sound={"slosh": 0.0, "impact": 1.0, "grain": 0.0, "modes_hz": (520.0, 1150.0, 2300.0),
           "decay_s": 0.03, "noise_band_hz": (300.0, 1500.0)},
)

# Reference fills for checks and figures (not part of the paper's four materials).
EMPTY = ContentModel(name="empty", mass_kg=0.0, kind="empty", sound={"slosh": 0.0,
                     "impact": 0.0, "grain": 0.0, "modes_hz": (600.0,), "decay_s": 0.02,
                     "noise_band_hz": (300.0, 900.0)})
RIGID = ContentModel(name="rigid", mass_kg=0.70, kind="rigid", sound=EMPTY.sound)

MATERIALS = ("water", "slurry", "rice", "gummies")
REFERENCE_FILLS = ("empty", "rigid")
CONTENTS = {c.name: c for c in (WATER, SLURRY, RICE, GUMMIES, EMPTY, RIGID)}


def get_content(material):
    """Content model of a material name, with a clear error listing what is allowed."""
    if not isinstance(material, str) or material not in CONTENTS:
        allowed = ", ".join(repr(m) for m in MATERIALS + REFERENCE_FILLS)
        raise ValueError(f"Unknown material {material!r}; allowed: {allowed}.")
    return CONTENTS[material]
