"""Running the MuJoCo hand-bottle scene: one rotation trial, and the open-palm slip scene.

mujoco is imported inside the functions and methods only.
"""

import numpy as np

from sktactile.datasets import _scene
from sktactile.datasets._contents import G, get_content
from sktactile.datasets._skin import SkinSensor, quantise
from sktactile.preprocessing._layout import check_layout

TACTILE_RATE = 100  # Hz
TIMESTEP = 0.002  # s
STEPS_PER_FRAME = int(round(1 / (TACTILE_RATE * TIMESTEP)))
SETTLE_S = 1.0  # grasp closing and settling before the recording starts
GRASP_RAMP_S = 0.3
# Envelope grasp: the 1.5 Nm base torque is the hand's total flexion torque, shared by the
# four fingers and, within a finger, proximal : medial : distal = 0.55 : 0.30 : 0.15.
LINK_TORQUE_SHARE = (0.55, 0.30, 0.15)


def _ids(model, kind, names):
    import mujoco

    obj = getattr(mujoco.mjtObj, kind)
    out = np.array([mujoco.mj_name2id(model, obj, n) for n in names], dtype=np.intp)
    if (out < 0).any():
        raise RuntimeError(f"scene is missing one of {names}")
    return out


def flex_torques(grasp_torque_nm):
    """Torque of each flexion actuator (``_scene.FLEX_ACTUATORS`` order) for a total."""
    per_finger = grasp_torque_nm / 4
    return np.tile(np.asarray(LINK_TORQUE_SHARE) * per_finger, 4)


class _Trial:
    """One compiled scene with its random trial variation (grasp, placement, content)."""

    def __init__(self, content, rng, *, grasp_torque_nm=1.5, open_hand=False,
                 hold_bottle=False, bottle_y=0.0, vary=True, layout=None):
        import mujoco

        self.content = content.jittered(rng) if vary else content
        c = self.content
        v = 1.0 if vary else 0.0
        n_b = max(c.n_bodies, 1)
        m_b = c.moving_mass_kg / n_b
        self.friction_n = m_b * G * np.sin(np.deg2rad(c.friction_angles(rng)))
        bead_init = None
        if c.kind == "beads":
            half = n_b // 2 + n_b % 2
            lane = np.linspace(-0.05, 0.05, half)
            bead_init = np.empty(n_b)
            bead_init[0::2] = lane[: (n_b + 1) // 2]
            bead_init[1::2] = lane[: n_b // 2]
            bead_init += v * rng.uniform(-0.004, 0.004, n_b)
        self.bottle_offset = v * np.array([rng.uniform(-0.005, 0.005), rng.uniform(-0.002, 0.002)])
        self.grasp_torque_nm = grasp_torque_nm * (1 + v * rng.uniform(-0.08, 0.08))
        self.friction = 1.0 + v * rng.uniform(-0.1, 0.1)
        pos = (self.bottle_offset[0], bottle_y + self.bottle_offset[1],
               _scene.HAND_HEIGHT + _scene.BOTTLE_RADIUS + 0.001)
        self.xml = _scene.scene_xml(c, bottle_pos=pos, friction=self.friction,
                                    bead_friction_n=self.friction_n, bead_init=bead_init,
                                    timestep=TIMESTEP, hold_bottle=hold_bottle)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.layout = check_layout(layout)
        self.skin = SkinSensor(m, self.layout, _scene.section_geometries())
        self.flex_act = _ids(m, "mjOBJ_ACTUATOR", _scene.FLEX_ACTUATORS)
        self.wrist_act = _ids(m, "mjOBJ_ACTUATOR", ["wrist"])[0]
        self.wrist_vel_act = _ids(m, "mjOBJ_ACTUATOR", ["wrist_velocity"])[0]
        self.wrist_dof = m.jnt_dofadr[_ids(m, "mjOBJ_JOINT", ["wrist"])[0]]
        self.wrist_qpos = m.jnt_qposadr[_ids(m, "mjOBJ_JOINT", ["wrist"])[0]]
        names = [f"content_{b}" for b in range(n_b)] if c.kind in ("lumped", "beads") else []
        self.content_jnt = _ids(m, "mjOBJ_JOINT", names) if names else np.zeros(0, np.intp)
        self.content_dof = m.jnt_dofadr[self.content_jnt]
        beads = [f"bead_{b}" for b in range(n_b)] if c.kind == "beads" else []
        self.bead_geoms = _ids(m, "mjOBJ_GEOM", beads) if beads else np.zeros(0, np.intp)
        self.is_bead = np.zeros(m.ngeom, bool)
        self.is_bead[self.bead_geoms] = True
        self.bottle_body = _ids(m, "mjOBJ_BODY", ["bottle"])[0]
        self.torques = flex_torques(self.grasp_torque_nm)
        self._limit_type = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT)
        self.is_content_jnt = np.zeros(m.njnt, bool)
        self.is_content_jnt[self.content_jnt] = True
        self.hand_body = _ids(m, "mjOBJ_BODY", ["hand"])[0]

    def step(self, wrist_angle, grip=1.0, wrist_velocity=0.0):
        """One physics step: wrist servo to an angle (rad) and velocity (rad/s), grip."""
        import mujoco

        d = self.data
        d.ctrl[self.flex_act] = self.torques * grip
        d.ctrl[self.wrist_act] = wrist_angle
        d.ctrl[self.wrist_vel_act] = wrist_velocity
        mujoco.mj_step(self.model, d)

    def events(self):
        """(wall impulse N s, bead impulse N s, mean content speed m/s) of the last step."""
        d = self.data
        wall = 0.0
        if self.content_jnt.size and d.nefc:
            t = d.efc_type[: d.nefc]
            rows = np.flatnonzero(t == self._limit_type)
            if rows.size:
                ids = d.efc_id[rows]
                sel = rows[self.is_content_jnt[ids]]
                wall = float(np.abs(d.efc_force[sel]).sum()) * TIMESTEP
        bead = 0.0
        if self.bead_geoms.size and d.ncon:
            n = d.ncon
            g1 = d.contact.geom1[:n]
            g2 = d.contact.geom2[:n]
            both = self.is_bead[g1] & self.is_bead[g2]
            if both.any():
                adr = d.contact.efc_address[:n][both]
                bead = float(np.abs(d.efc_force[adr]).sum()) * TIMESTEP
        speed = float(np.abs(d.qvel[self.content_dof]).mean()) if self.content_dof.size else 0.0
        return wall, bead, speed

    def tactile(self):
        return quantise(self.skin.forces(self.model, self.data))

    def contact_moments(self):
        """Moments about the hand's ``y`` axis (N m) that the hand's contacts carry.

        The moment of the contact forces the skin exerts on the bottle about the palm
        centre's ``y`` axis (the axis the content's shift along the bottle tips it about),
        sign flipped (what the hand *carries*), split four ways: ``(palm normal, fingers
        normal, palm shear, fingers shear)``. The normal parts are what a pressure sensor
        sees (the palm's CoP, the fingers' forces); the shear (friction) parts are not.
        """
        import mujoco

        m, d = self.model, self.data
        rot = d.xmat[self.hand_body].reshape(3, 3)
        origin = d.xpos[self.hand_body]
        out = np.zeros(4)
        f6 = np.zeros(6)
        sec = self.skin.geom_section
        for k in range(d.ncon):
            c = d.contact[k]
            s1, s2 = sec[c.geom1], sec[c.geom2]
            if (s1 >= 0) == (s2 >= 0):
                continue  # no skin, or skin on skin
            mujoco.mj_contactForce(m, d, k, f6)
            frame = c.frame.reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            sign = 1.0 if s1 >= 0 else -1.0  # force on the bottle from the skin
            p = rot.T @ (c.pos - origin)
            finger = int(max(s1, s2) > 0)
            for part, f in ((0, f6[0] * frame[0]), (2, f6[1] * frame[1] + f6[2] * frame[2])):
                fx, _, fz = rot.T @ (sign * f)
                out[part + finger] -= p[2] * fx - p[0] * fz
        return out


def rotation_program(t, period, amplitude_rad):
    """Wrist angle (rad) of the sinusoidal rotation at time ``t`` (s) from the start."""
    return amplitude_rad * np.sin(2 * np.pi * np.asarray(t) / period)


def simulate_rotation_trial(material, seed, *, n_rotations, period, amplitude_deg,
                            grasp_torque_nm=1.5, content=None, contact_moments=False):
    """Simulate one trial; returns tactile (uint8), wrist angle (deg) and audio events.

    ``content`` (a ``ContentModel``) overrides ``material`` (used for reference fills of a
    chosen mass). ``content_x_mm`` is the ground truth of the content's own motion: the
    mean displacement of its moving bodies along the bottle axis (mm) at each frame (zeros
    for the reference fills); it is not part of the dataset's Bunch. ``contact_moments=True``
    adds ``"contact_moments"``, ``(n_frames, 4)``: :meth:`_Trial.contact_moments` at each
    frame (palm normal, fingers normal, palm shear, fingers shear; N m).
    """
    rng = np.random.default_rng(seed)
    content = get_content(material) if content is None else content
    trial = _Trial(content, rng, grasp_torque_nm=grasp_torque_nm)
    amp = np.deg2rad(amplitude_deg)
    n_settle = int(round(SETTLE_S / TIMESTEP))
    for i in range(n_settle):
        trial.step(0.0, grip=min(1.0, i * TIMESTEP / GRASP_RAMP_S))
    n_frames = int(round(n_rotations * period * TACTILE_RATE))
    n_steps = n_frames * STEPS_PER_FRAME
    tactile = np.empty((n_frames, trial.layout.n_taxels), dtype=np.uint8)
    wrist = np.empty(n_frames)
    content_x = np.zeros(n_frames)
    moments = np.zeros((n_frames, 4)) if contact_moments else None
    content_qpos = trial.model.jnt_qposadr[trial.content_jnt]
    ev = np.empty((n_steps, 4))
    d = trial.data
    for i in range(n_steps):
        t = (i + 1) * TIMESTEP
        w = 2 * np.pi / period
        trial.step(rotation_program(t, period, amp), wrist_velocity=amp * w * np.cos(w * t))
        wall, bead, speed = trial.events()
        ev[i] = (wall, bead, speed, abs(d.qvel[trial.wrist_dof]))
        if i % STEPS_PER_FRAME == STEPS_PER_FRAME - 1:
            k = i // STEPS_PER_FRAME
            tactile[k] = trial.tactile()
            wrist[k] = np.rad2deg(d.qpos[trial.wrist_qpos])
            if content_qpos.size:
                content_x[k] = 1000 * d.qpos[content_qpos].mean()
            if contact_moments:
                moments[k] = trial.contact_moments()
    out = {
        "tactile": tactile,
        "wrist_angle": wrist,
        "content_x_mm": content_x,
        "events": ev,
        "params": {
            "grasp_torque_nm": trial.grasp_torque_nm,
            "friction": trial.friction,
            "bottle_offset_mm": (trial.bottle_offset * 1000).tolist(),
        },
        "sound": trial.content.sound,
    }
    if contact_moments:
        out["contact_moments"] = moments
    return out
