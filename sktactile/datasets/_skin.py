"""Simulated Tekscan skin: MuJoCo contact forces splatted onto the taxel grid.

Each contact between a skin geom (palm box, phalanx capsule) and another geom gives a
normal force at a point. The pressure it causes is spread over the taxels with a Gaussian
footprint (the soft skin and the bottle wall widen a contact to a patch of a few mm). A box
face touched by the bottle's capsule reports its line contact as two points at the ends of
the touching segment; those two forces are turned back into the linear pressure profile
along the segment that has the same resultant and moment (the rigid-line-contact solution),
so the centre of pressure moves smoothly along the line instead of jumping between corners.
Only contacts on the skin side of a section (normal within 60 degrees of the skin normal)
are sensed; force landing outside the taxel rectangle is lost, as on the real sensor.
"""

import numpy as np

NEWTONS_PER_COUNT = 0.007
MAX_COUNT = 255


class SkinSensor:
    """Turns the contacts of a MuJoCo ``MjData`` into one frame of taxel forces.

    Parameters
    ----------
    model : mujoco.MjModel
    layout : TekscanLayout
        Sections in the order of ``geometries``.
    geometries : list of SectionGeometry
        Body, geom and link length of each section (``_scene.section_geometries()``).
    footprint_mm : float
        Standard deviation of the Gaussian contact footprint.
    """

    def __init__(self, model, layout, geometries, *, footprint_mm=3.5):
        import mujoco

        if tuple(layout.section_names) != tuple(g.name for g in geometries):
            raise ValueError(
                "The layout's sections must be the scene's sections "
                f"{tuple(g.name for g in geometries)}, got {tuple(layout.section_names)}."
            )
        self.n_taxels = layout.n_taxels
        self.pitch_mm = float(layout.pitch_mm)
        self.sigma = float(footprint_mm)
        self.geom_section = np.full(model.ngeom, -1, dtype=np.intp)
        self.body_ids = np.empty(len(geometries), dtype=np.intp)
        self.offsets = np.empty((len(geometries), 2))
        self.y_sign = np.empty(len(geometries))
        self.taxels = []
        for k, g in enumerate(geometries):
            gids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in g.geoms]
            bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, g.body)
            if min(gids) < 0 or bid < 0:
                raise ValueError(f"Section {g.name!r}: geom or body missing from the model.")
            self.geom_section[gids] = k
            self.body_ids[k] = bid
            idx = np.flatnonzero(layout.section_index == k)
            pos = layout.positions_mm[idx]
            width = pos[:, 0].max() + pos[:, 0].min()  # rectangle width: centres are symmetric
            length = pos[:, 1].max() + pos[:, 1].min()
            # section frame (mm) = body frame (mm) + offset; the rectangle is centred on the
            # palm face / along the link, x from the -x side of the body.
            if g.name == "palm":
                self.offsets[k] = (width / 2, length / 2)
            else:
                self.offsets[k] = (width / 2, -(g.length_m * 1000 - length) / 2)
            self.y_sign[k] = g.y_sign
            self.taxels.append((idx, pos))
        self._area = self.pitch_mm**2 / (2 * np.pi * self.sigma**2)

    def contact_points(self, model, data):
        """Sensed contacts: list of (section, other geom, xy in section frame (mm), force)."""
        n = data.ncon
        if n == 0:
            return []
        con = data.contact
        g1 = np.asarray(con.geom1[:n])
        g2 = np.asarray(con.geom2[:n])
        s1 = self.geom_section[g1]
        s2 = self.geom_section[g2]
        keep = (s1 >= 0) ^ (s2 >= 0)
        if not keep.any():
            return []
        idx = np.flatnonzero(keep)
        sec = np.where(s1[idx] >= 0, s1[idx], s2[idx])
        other = np.where(s1[idx] >= 0, g2[idx], g1[idx])
        sign = np.where(s1[idx] >= 0, 1.0, -1.0)
        normal = np.asarray(con.frame[:n])[idx, :3] * sign[:, None]
        force = np.asarray(data.efc_force)[np.asarray(con.efc_address[:n])[idx]]
        pos = np.asarray(con.pos[:n])[idx]
        bodies = self.body_ids[sec]
        xpos = data.xpos[bodies]
        xmat = data.xmat[bodies].reshape(-1, 3, 3)
        local = np.einsum("kji,kj->ki", xmat, pos - xpos)  # R^T (p - x)
        nz = np.einsum("kj,kj->k", xmat[:, :, 2], normal)  # normal . skin normal (+z)
        ok = (nz > 0.5) & (force > 0)
        out = []
        for j in np.flatnonzero(ok):
            k = sec[j]
            xy = np.array([local[j, 0] * 1000 + self.offsets[k, 0],
                           self.y_sign[k] * local[j, 1] * 1000 + self.offsets[k, 1]])
            out.append((int(k), int(other[j]), xy, float(force[j])))
        return out

    def forces(self, model, data):
        """Force on each taxel (N), shape ``(n_taxels,)``."""
        out = np.zeros(self.n_taxels)
        groups = {}
        for k, other, xy, f in self.contact_points(model, data):
            groups.setdefault((k, other), []).append((xy, f))
        step = self.pitch_mm / 2
        for (k, _), items in groups.items():
            pts = [xy for xy, _ in items]
            fs = np.array([f for _, f in items])
            if len(items) == 2 and np.hypot(*(pts[1] - pts[0])) > 2 * step:
                samples, weights = _line_profile(pts[0], pts[1], fs[0], fs[1], step)
            else:
                samples, weights = np.array(pts), fs
            idx, tax = self.taxels[k]
            d2 = ((tax[None, :, :] - samples[:, None, :]) ** 2).sum(-1)
            out[idx] += weights @ np.exp(-d2 / (2 * self.sigma**2)) * self._area
        return out


def _line_profile(p1, p2, f1, f2, step):
    """Samples and weights of the linear pressure profile between two line-contact ends.

    The profile has the resultant ``f1 + f2`` and its centroid at the two-point centre of
    pressure; where that needs negative pressure it becomes a triangle ending short of the
    lighter end (partial lift-off).
    """
    length = float(np.hypot(*(p2 - p1)))
    n = max(2, int(np.ceil(length / step)))
    s = (np.arange(n) + 0.5) / n
    total = f1 + f2
    r = f2 / total
    if r > 2 / 3:
        s0 = 1 - 3 * (1 - r)
        q = np.clip(s - s0, 0, None)
    elif r < 1 / 3:
        s1 = 3 * r
        q = np.clip(s1 - s, 0, None)
    else:
        q = (4 - 6 * r) + (12 * r - 6) * s
    if q.sum() <= 0:  # degenerate: all on one end
        q = np.zeros(n)
        q[-1 if r > 0.5 else 0] = 1.0
    w = total * q / q.sum()
    return p1[None, :] + s[:, None] * (p2 - p1)[None, :], w


def quantise(forces_n):
    """Taxel forces (N) to Tekscan counts: ``round(F / 0.007)`` clipped to 0-255, uint8."""
    counts = np.rint(np.asarray(forces_n) / NEWTONS_PER_COUNT)
    return np.clip(counts, 0, MAX_COUNT).astype(np.uint8)
