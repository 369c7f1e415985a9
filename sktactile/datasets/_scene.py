"""MuJoCo scene of an Allegro-like hand holding a bottle, built as MJCF text in code.

Frames (hand body, i.e. the palm): origin at the centre of the palm's skin surface,
``x`` across the palm from the thumb / index side (``-x``) to the ring side (``+x``), ``y``
from the wrist (``-y``) towards the finger bases (``+y``), ``z`` out of the palm. The wrist
is a hinge about the world ``y`` axis (the forearm); with the palm facing up, a positive
wrist angle lowers the ring side of the hand. The bottle lies across the palm, its axis along
``x``, so its content slides along the palm as the wrist rotates.

Nothing here imports mujoco: the module only writes the XML text.
"""

from dataclasses import dataclass

import numpy as np

# Allegro hand dimensions (m), from the Allegro model's collision geometry.
PALM_HALF = (0.0565, 0.0475, 0.0204)  # half width (x), half length (y), half thickness (z)
FINGER_SPACING = 0.0435
FINGER_NAMES = ("index", "middle", "ring")
FINGER_LINKS = (0.054, 0.0384, 0.027)
THUMB_LINKS = (0.050, 0.040, 0.027)
THUMB_X = -0.030  # thumb base offset towards the index side
LINK_RADIUS = 0.0115  # phalanx capsules: 23 mm wide skin strip
KNUCKLE_INSET = 0.004  # finger base joints sit this far inside the palm's edge
LINK_NAMES = ("proximal", "medial", "distal")

# Bottle: a PET bottle of ~0.7 l lying across the palm.
BOTTLE_RADIUS = 0.034
BOTTLE_HALF_LENGTH = 0.068  # capsule segment half-length (outer length 0.204 m)
BOTTLE_MASS = 0.15
BOTTLE_INNER_HALF = BOTTLE_HALF_LENGTH + BOTTLE_RADIUS - 0.012

HAND_HEIGHT = 0.30
# Soft skin (Tekscan on a foam pad), a compliant foundation: the constraint impedance rises
# from 0 at first touch to 0.95 at 2 mm of indentation, so a contact's force grows
# continuously with its indentation (about 1 mm under the grasp). With a high impedance at
# zero indentation (MuJoCo's default dmin 0.9) a contact carries its full share of the load
# the step it appears: each palm strip entering or leaving the line contact under the
# bottle then made the palm CoP jump by 2-6 mm, in a ~30 ms pattern as the bottle rocked.
SKIN_SOLREF = "0.01 1"
SKIN_SOLIMP = "0 0.95 0.002"
N_PALM_STRIPS = 16
PALM_STRIP_RADIUS = 0.004


def palm_strip_x():
    """x of the palm's skin strips (m), evenly spread across the palm face."""
    px = PALM_HALF[0] - PALM_STRIP_RADIUS
    return np.linspace(-px, px, N_PALM_STRIPS)

SECTION_NAMES = ("palm",) + tuple(
    f"{f}_{link}" for f in FINGER_NAMES + ("thumb",) for link in LINK_NAMES
)


@dataclass(frozen=True)
class SectionGeometry:
    """Where a skin section lies: body, length of its link and direction along the link."""

    name: str
    body: str
    geoms: tuple
    length_m: float
    y_sign: float  # +1: the link runs along +y of its body, -1: along -y (thumb)


def section_geometries():
    """Geometry of the 13 skin sections in ``SECTION_NAMES`` order."""
    strips = tuple(f"palm_{j}" for j in range(N_PALM_STRIPS))
    out = [SectionGeometry("palm", "hand", strips, 2 * PALM_HALF[1], 1.0)]
    for f in FINGER_NAMES + ("thumb",):
        links = THUMB_LINKS if f == "thumb" else FINGER_LINKS
        sign = -1.0 if f == "thumb" else 1.0
        for link, length in zip(LINK_NAMES, links, strict=True):
            out.append(SectionGeometry(f"{f}_{link}", f"{f}_{link}", (f"{f}_{link}",), length,
                                       sign))
    return out


def _fmt(v):
    return " ".join(f"{float(x):.6g}" for x in np.atleast_1d(v))


def _finger_xml(name, base_pos, links, sign, open_angle):
    """Finger chain: a held side joint, then three flexion joints with capsule links."""
    r = LINK_RADIUS
    axis = "1 0 0" if sign > 0 else "-1 0 0"
    side_axis = "0 0 1" if sign > 0 else "0 1 0"
    parts = [
        f'<body name="{name}_base" pos="{_fmt(base_pos)}">',
        f'<joint name="{name}_side" type="hinge" axis="{side_axis}" stiffness="3" '
        'damping="0.05" range="-0.3 0.3" armature="0.0005"/>',
        '<inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>',
    ]
    closes = 0
    for k, (link, length) in enumerate(zip(LINK_NAMES, links, strict=True)):
        pos = "0 0 0" if k == 0 else f"0 {sign * links[k - 1]:.6g} 0"
        a0, a1 = sign * 0.004, sign * (length - 0.004)
        parts.append(f'<body name="{name}_{link}" pos="{pos}">')
        parts.append(
            f'<joint name="{name}_{link}_flex" type="hinge" axis="{axis}" range="-0.1 1.75" '
            f'damping="0.03" armature="0.0005"/>'
        )
        parts.append(
            f'<geom name="{name}_{link}" type="capsule" size="{r}" '
            f'fromto="0 {a0:.6g} 0 0 {a1:.6g} 0" mass="{0.02 if k < 2 else 0.012}" '
            'class="skin"/>'
        )
        closes += 1
    parts.append("</body>" * closes)
    parts.append("</body>")
    return "\n".join(parts)


def hand_xml(*, open_angle=0.0):
    """MJCF bodies of the hand (inside the wrist body)."""
    px, py, pz = PALM_HALF
    # The palm's skin is a row of capsule strips across its face (along y): a capsule
    # bottle touching them gives one contact per strip, whose forces the soft contact
    # model shares smoothly as the load shifts (a box face gives two corner contacts that
    # jump as the bottle pivots).
    out = [f'<geom name="palm_block" type="box" size="{px} {py} {pz}" pos="0 0 {-pz}" '
           'mass="0.6" contype="0" conaffinity="0" group="1"/>']
    r = PALM_STRIP_RADIUS
    for j, x in enumerate(palm_strip_x()):
        out.append(f'<geom name="palm_{j}" type="capsule" size="{r}" '
                   f'fromto="{x:.6g} {-py + r:.6g} {-r} {x:.6g} {py - r:.6g} {-r}" mass="0" '
                   'class="skin"/>')
    for i, f in enumerate(FINGER_NAMES):
        base = ((i - 1) * FINGER_SPACING, py - KNUCKLE_INSET, -LINK_RADIUS)
        out.append(_finger_xml(f, base, FINGER_LINKS, 1.0, open_angle))
    out.append(_finger_xml("thumb", (THUMB_X, -py + KNUCKLE_INSET, -LINK_RADIUS), THUMB_LINKS, -1.0,
                           open_angle))
    return "\n".join(out)


def content_xml(content, *, bead_friction_n=None, bead_init=None):
    """MJCF of the content inside the bottle body (bottle frame: axis along ``x``)."""
    out = []
    kind = content.kind
    if kind == "empty":
        return ""
    m_fix = content.mass_kg * (1.0 - content.moving_fraction) if kind != "rigid" else (
        content.mass_kg)
    if m_fix > 0:
        i = _inertia_cylinder(m_fix, BOTTLE_RADIUS * 0.8, BOTTLE_INNER_HALF)
        out.append(f'<body name="content_fixed"><inertial pos="0 0 0" mass="{m_fix:.6g}" '
                   f'diaginertia="{_fmt(i)}"/></body>')
    if kind == "rigid":
        return "\n".join(out)
    ts, dr = content.wall_solref
    if kind == "lumped":
        m = content.moving_mass_kg
        i = _inertia_cylinder(m, BOTTLE_RADIUS * 0.8, 0.04)
        fl = bead_friction_n[0]
        out.append(
            f'<body name="content_0"><inertial pos="0 0 0" mass="{m:.6g}" diaginertia="{_fmt(i)}"/>'
            f'<joint name="content_0" type="slide" axis="1 0 0" limited="true" '
            f'range="{-content.travel_m:.6g} {content.travel_m:.6g}" '
            f'stiffness="{content.stiffness:.6g}" damping="{content.damping:.6g}" '
            f'frictionloss="{fl:.6g}" solreflimit="{ts:.6g} {dr:.6g}" '
            'solimplimit="0.95 0.99 0.001" solreffriction="0.004 1" '
            'solimpfriction="0.999 0.999 0.001" armature="0"/></body>'
        )
        return "\n".join(out)
    # beads: two lanes of soft spheres on slide joints
    r = content.bead_radius_m
    m = content.moving_mass_kg / content.n_bodies
    bts, bdr = content.bead_solref
    lim = BOTTLE_INNER_HALF - r
    for b in range(content.n_bodies):
        lane = b % 2
        x0 = bead_init[b]
        y0 = (-1) ** lane * 0.4 * BOTTLE_RADIUS
        z0 = -0.3 * BOTTLE_RADIUS
        out.append(
            f'<body name="content_{b}" pos="{x0:.6g} {y0:.6g} {z0:.6g}">'
            f'<joint name="content_{b}" type="slide" axis="1 0 0" limited="true" '
            f'range="{-lim - x0:.6g} {lim - x0:.6g}" damping="{content.damping:.6g}" '
            f'frictionloss="{bead_friction_n[b]:.6g}" solreflimit="{ts:.6g} {dr:.6g}" '
            'solimplimit="0.9 0.99 0.002" solreffriction="0.004 1" '
            'solimpfriction="0.999 0.999 0.001"/>'
            f'<geom name="bead_{b}" type="sphere" size="{r:.6g}" mass="{m:.6g}" '
            f'contype="2" conaffinity="2" condim="1" solref="{bts:.6g} {bdr:.6g}" '
            f'solimp="0.9 0.98 0.004" group="3"/></body>'
        )
    return "\n".join(out)


def _inertia_cylinder(m, r, half):
    ix = 0.5 * m * r * r
    iy = m * (3 * r * r + 4 * half * half) / 12
    return (ix, iy, iy)


def scene_xml(content, *, bottle_pos, bottle_euler_deg=(0.0, 0.0, 0.0), friction=1.0,
              bead_friction_n=(0.0,), bead_init=None, open_angle=0.0, timestep=0.002,
              hold_bottle=False):
    """Full MJCF text: floor-less world, wrist hinge, hand, free bottle with its content.

    ``hold_bottle=True`` welds the bottle to the palm (the slip study's training data).
    """
    bpos = np.asarray(bottle_pos, dtype=float)
    weld = ('<equality><weld body1="hand" body2="bottle" solref="0.004 1"/></equality>'
            if hold_bottle else "")
    return f"""<mujoco model="allegro_bottle">
<compiler angle="radian" autolimits="true"/>
<option timestep="{timestep}" integrator="implicitfast" cone="elliptic" solver="Newton"
        iterations="30" ls_iterations="20" tolerance="1e-8" impratio="10" noslip_iterations="4" gravity="0 0 -9.81"/>
<default>
  <default class="skin">
    <geom contype="1" conaffinity="0" condim="3" friction="{friction:.6g} 0.005 0.0001"
          solref="{SKIN_SOLREF}" solimp="{SKIN_SOLIMP}"/>
  </default>
</default>
<worldbody>
<body name="wrist_mount" pos="0 0 {HAND_HEIGHT}">
<body name="hand">
<joint name="wrist" type="hinge" axis="0 1 0" armature="0.01" damping="0.2"/>
<inertial pos="0 0 -0.03" mass="1.0" diaginertia="0.004 0.003 0.003"/>
{hand_xml(open_angle=open_angle)}
</body>
</body>
<body name="bottle" pos="{_fmt(bpos)}" euler="{_fmt(np.deg2rad(bottle_euler_deg))}">
<freejoint name="bottle"/>
<geom name="bottle" type="capsule" size="{BOTTLE_RADIUS}"
      fromto="{-BOTTLE_HALF_LENGTH} 0 0 {BOTTLE_HALF_LENGTH} 0 0" mass="{BOTTLE_MASS}"
      shellinertia="true" contype="1" conaffinity="1" condim="3"
      friction="{friction:.6g} 0.005 0.0001" solref="{SKIN_SOLREF}" solimp="{SKIN_SOLIMP}"/>
{content_xml(content, bead_friction_n=bead_friction_n, bead_init=bead_init)}
</body>
</worldbody>
{weld}
<actuator>
<position name="wrist" joint="wrist" kp="300"/>
<velocity name="wrist_velocity" joint="wrist" kv="8"/>
{_flex_actuators()}
</actuator>
</mujoco>"""


def _flex_actuators():
    out = []
    for f in FINGER_NAMES + ("thumb",):
        for link in LINK_NAMES:
            out.append(f'<motor name="{f}_{link}" joint="{f}_{link}_flex" ctrlrange="-2 2"/>')
    return "\n".join(out)


FLEX_ACTUATORS = tuple(f"{f}_{link}" for f in FINGER_NAMES + ("thumb",) for link in LINK_NAMES)
