"""The paper's slip experiment (Section III-E) as a controllable MuJoCo simulation."""

import numbers

import numpy as np

from sktactile.datasets._contents import get_content

_DIRECTIONS = ("thumb", "ring")


class OpenPalmSlipSimulation:
    """Bottle lying on the open palm while the wrist tilts it; the fingers close on command.

    The wrist program tilts the hand by ``first_deg`` towards ``first_direction`` and then
    by ``second_deg`` the other way (smooth cosine ramps with short holds,
    ``program_s`` in total). The fingers stay open until :meth:`close` is called; closing
    then ramps the grasp torque up over ``close_time_s`` while the fingers swing in, so a
    late command cannot catch a bottle that is already sliding off. A controller reads a
    tactile frame after each :meth:`step` (100 Hz) and decides when to close.

    Parameters
    ----------
    material : {"water", "slurry", "rice", "gummies", "empty", "rigid"}, default="water"
        Content of the bottle.
    first_direction : {"thumb", "ring"}, default="thumb"
        Side of the hand that goes down first.
    first_deg : float, default=10.0
        First (small) tilt; the bottle stays put.
    second_deg : float, default=45.0
        Second tilt, the other way: past the friction angle, the bottle slides off.
    program_s : float, default=5.0
        Duration of the wrist program (s).
    close_time_s : float, default=0.35
        Time the fingers take to close after :meth:`close` (torque ramp).
    friction : float, default=0.5
        Friction coefficient between skin and bottle (friction angle about 27 deg).
    hold_bottle : bool, default=False
        Weld the bottle to the palm (the paper's training recordings, which cannot slip).
    random_state : int, RandomState instance or None, default=None
        Seed of the small per-trial variations (placement, friction, content).

    Attributes
    ----------
    time_s : float
        Time since :meth:`reset`.
    wrist_angle_deg : float
        Measured wrist angle (deg; positive lowers the ring side).
    slipped : bool
        The bottle's centre has passed the palm's edge or dropped below the palm: it is lost
        (stays ``True``).
    closing : bool
        :meth:`close` was called.
    done : bool
        The wrist program has finished.

    Examples
    --------
    >>> from sktactile.datasets import OpenPalmSlipSimulation
    >>> sim = OpenPalmSlipSimulation("water", random_state=0)
    >>> frame = sim.reset()
    >>> frame.shape, frame.dtype
    ((1050,), dtype('uint8'))
    >>> for _ in range(10):
    ...     frame = sim.step()
    >>> round(sim.time_s, 2), sim.slipped
    (0.1, False)
    """

    tactile_rate = 100

    def __init__(self, material="water", *, first_direction="thumb", first_deg=10.0,
                 second_deg=45.0, program_s=5.0, close_time_s=0.35, friction=0.5,
                 hold_bottle=False, random_state=None):
        self.material = material
        self.first_direction = first_direction
        self.first_deg = first_deg
        self.second_deg = second_deg
        self.program_s = program_s
        self.close_time_s = close_time_s
        self.friction = friction
        self.hold_bottle = hold_bottle
        self.random_state = random_state
        self._trial = None

    def _check(self):
        get_content(self.material)
        if self.first_direction not in _DIRECTIONS:
            raise ValueError(f"first_direction must be one of {_DIRECTIONS}, got "
                             f"{self.first_direction!r}.")
        for name in ("first_deg", "second_deg", "program_s", "close_time_s", "friction"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not v > 0:
                raise ValueError(f"{name} must be a positive number, got {v!r}.")
        if self.first_deg >= 90 or self.second_deg >= 90:
            raise ValueError("first_deg and second_deg must be below 90 degrees.")

    def wrist_program(self, t):
        """Commanded wrist angle (deg) at time ``t`` (s).

        Parameters
        ----------
        t : float or array-like of float
            Time since the program started (s).

        Returns
        -------
        angle_deg : ndarray
            The commanded wrist angle, shaped like ``t``.
        """
        t = np.asarray(t, dtype=float)
        sign = -1.0 if self.first_direction == "thumb" else 1.0
        T = self.program_s
        a1, a2 = sign * self.first_deg, -sign * self.second_deg
        # 0 -> a1 over 30%, hold 10%, a1 -> a2 over 50%, hold 10%
        t1, t2, t3 = 0.3 * T, 0.4 * T, 0.9 * T

        def ramp(x):
            return 0.5 - 0.5 * np.cos(np.pi * np.clip(x, 0, 1))

        return np.where(t < t2, a1 * ramp(t / t1), a1 + (a2 - a1) * ramp((t - t2) / (t3 - t2)))

    def reset(self, seed=None):
        """Start a new trial; returns the first tactile frame.

        Parameters
        ----------
        seed : int, default=None
            Seed of this trial (overrides ``random_state``).

        Returns
        -------
        frame : ndarray of uint8, shape (1050,)
            Raw counts of the skin once the bottle has settled on the open palm.
        """
        from sklearn.utils import check_random_state

        from sktactile.datasets._simulation import _Trial

        self._check()
        if seed is None:
            seed = int(check_random_state(self.random_state).randint(0, 2**31 - 1))
        rng = np.random.default_rng(seed)
        content = get_content(self.material)
        trial = _Trial(content, rng, grasp_torque_nm=1.5, hold_bottle=self.hold_bottle)
        # the skin friction of the open palm
        import mujoco

        m = trial.model
        skin = trial.skin.geom_section >= 0
        bottle_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "bottle")
        mu = self.friction * trial.friction
        m.geom_friction[skin, 0] = mu
        m.geom_friction[bottle_geom, 0] = mu
        self._trial = trial
        self._grip = 0.0
        self.closing = False
        self.slipped = False
        self.time_s = 0.0
        self._x0 = None
        # let the bottle settle on the open palm; a held bottle is welded where it settled
        # (welding it at its spawn pose would hold it above the skin, carrying no load)
        if self.hold_bottle:
            trial.data.eq_active[0] = 0
        for _ in range(250):
            self._physics_step(0.0)
        if self.hold_bottle:
            self._weld_in_place()
        self.time_s = 0.0
        self._x0 = self.bottle_position_mm()
        return trial.tactile()

    def _weld_in_place(self):
        """Set the weld's relative pose (bottle in the hand's frame) to the current one."""
        import mujoco

        t = self._trial
        m, d = t.model, t.data
        hand = m.body("hand").id
        R = d.xmat[hand].reshape(3, 3)
        q_inv = np.zeros(4)
        mujoco.mju_negQuat(q_inv, d.xquat[hand])
        q_rel = np.zeros(4)
        mujoco.mju_mulQuat(q_rel, q_inv, d.xquat[t.bottle_body])
        m.eq_data[0, 3:6] = R.T @ (d.xpos[t.bottle_body] - d.xpos[hand])
        m.eq_data[0, 6:10] = q_rel
        d.eq_active[0] = 1

    def _physics_step(self, wrist_deg, wrist_velocity_deg=0.0):
        from sktactile.datasets._simulation import TIMESTEP

        trial = self._trial
        if self.closing:
            self._grip = min(1.0, self._grip + TIMESTEP / self.close_time_s)
        # open fingers are held against their stops by a small opening torque
        grip = self._grip if self.closing else -0.15
        trial.step(np.deg2rad(wrist_deg), grip=grip,
                   wrist_velocity=np.deg2rad(wrist_velocity_deg))
        self.time_s += TIMESTEP

    def _require(self):
        if self._trial is None:
            raise RuntimeError("Call reset() before step()/close().")

    def step(self):
        """Advance one tactile frame (10 ms); returns the frame (uint8 counts, (1050,))."""
        from sktactile.datasets._simulation import STEPS_PER_FRAME, TIMESTEP

        self._require()
        for _ in range(STEPS_PER_FRAME):
            t = self.time_s + TIMESTEP
            a = float(self.wrist_program(t))
            v = (a - float(self.wrist_program(t - TIMESTEP))) / TIMESTEP
            self._physics_step(a, v)
        if not self.slipped:
            x, _, z = self.bottle_position_mm()
            from sktactile.datasets._scene import PALM_HALF

            self.slipped = bool(abs(x) > PALM_HALF[0] * 1000 or z < 0)
        return self._trial.tactile()

    def close(self):
        """Command the fingers to close (an envelope grasp, taking ``close_time_s``)."""
        self._require()
        self.closing = True

    @property
    def done(self):
        """Whether the wrist program of the current trial has finished (bool)."""
        return self._trial is not None and self.time_s >= self.program_s

    @property
    def wrist_angle_deg(self):
        """The measured wrist angle now (float, deg)."""
        self._require()
        t = self._trial
        return float(np.rad2deg(t.data.qpos[t.wrist_qpos]))

    def bottle_position_mm(self):
        """Bottle centre in the palm frame (mm): x across the palm (ring side +), y, z up."""
        self._require()
        t = self._trial
        d = t.data
        hand = t.model.body("hand").id
        R = d.xmat[hand].reshape(3, 3)
        p = R.T @ (d.xpos[t.bottle_body] - d.xpos[hand])
        return p * 1000

