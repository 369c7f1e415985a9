"""Tekscan tactile skin: where each taxel lies (:class:`TekscanLayout`), and the one check of a
layout argument (:func:`check_layout`) that every user of a layout calls.

A foundation type: this module imports numpy only, so that metrics, plotting, io, datasets
and the controller can use it without loading any estimator.
"""

import functools
import numbers

import numpy as np

ALLEGRO_SECTION_NAMES = (
    "palm",
    "index_proximal",
    "index_medial",
    "index_distal",
    "middle_proximal",
    "middle_medial",
    "middle_distal",
    "ring_proximal",
    "ring_medial",
    "ring_distal",
    "thumb_proximal",
    "thumb_medial",
    "thumb_distal",
)

# (rows along y, cols along x) of each section of the default Allegro layout.
_ALLEGRO_SHAPES = (
    (20, 24),  # palm: 92 mm (wrist -> finger bases) x 110.4 mm (thumb side -> little side),
    # as the Allegro palm, 95 mm long and 113 mm wide across the finger bases
    (11, 6),
    (8, 6),
    (5, 6),  # index: 50.6, 36.8, 23 mm long, 27.6 mm wide
    (11, 6),
    (8, 6),
    (5, 6),  # middle
    (11, 6),
    (8, 6),
    (5, 6),  # ring
    (10, 6),
    (8, 6),
    (5, 6),  # thumb: 46, 36.8, 23 mm long
)

# Top-left corner (sheet row, sheet col) of each section on the default flattened sheet of
# 44 x 30 cells: the thumb strip at cols 0-5, the palm at rows 0-19 / cols 6-29, the three
# fingers above the palm (rows 20-43), index nearest to the thumb.
_ALLEGRO_SHEET_SHAPE = (44, 30)
_ALLEGRO_SHEET_ORIGINS = (
    (0, 6),
    (20, 6),
    (31, 6),
    (39, 6),
    (20, 15),
    (31, 15),
    (39, 15),
    (20, 24),
    (31, 24),
    (39, 24),
    (0, 0),
    (10, 0),
    (18, 0),
)


def _rectangle(width, length):
    return np.array([[0.0, 0.0], [width, 0.0], [width, length], [0.0, length]])


def cell_outline(rr, cc):
    """Outer boundary of a union of unit grid cells, as polygon vertices ``(col, row)``.

    Cells are ``[c, c + 1] x [r, r + 1]``; the boundary edges (cell sides not shared with
    another cell of the set) are chained into loops and the loop of largest area is
    returned (holes are ignored), with collinear vertices removed.
    """
    cells = set(zip(rr.tolist(), cc.tolist(), strict=True))
    nxt = {}
    for r, c in cells:
        # counter-clockwise sides in (x=col, y=row)
        if (r - 1, c) not in cells:
            nxt.setdefault((c, r), []).append((c + 1, r))
        if (r, c + 1) not in cells:
            nxt.setdefault((c + 1, r), []).append((c + 1, r + 1))
        if (r + 1, c) not in cells:
            nxt.setdefault((c + 1, r + 1), []).append((c, r + 1))
        if (r, c - 1) not in cells:
            nxt.setdefault((c, r + 1), []).append((c, r))
    best, best_area = None, -1.0
    while nxt:
        start = next(iter(nxt))
        loop, v = [start], start
        while True:
            outs = nxt[v]
            w = outs.pop()
            if not outs:
                del nxt[v]
            if w == start:
                break
            loop.append(w)
            v = w
        pts = np.asarray(loop, dtype=float)
        x, y = pts[:, 0], pts[:, 1]
        area = abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2
        if area > best_area:
            best, best_area = pts, area
    prev, after = np.roll(best, 1, axis=0), np.roll(best, -1, axis=0)
    cross = (best[:, 0] - prev[:, 0]) * (after[:, 1] - best[:, 1]) - (best[:, 1] - prev[:, 1]) * (
        after[:, 0] - best[:, 0]
    )
    return best[cross != 0]


class TekscanLayout:
    """Which taxel of a Tekscan skin lies in which section, and where.

    A layout assigns each of the ``n_taxels`` entries of a raw frame vector to one section
    (palm or phalanx) and gives the taxel centre in millimetres in the section's own frame.
    It is a plain value object (not an estimator): :class:`TekscanSectioner` takes one as its
    ``layout`` parameter.

    Use :meth:`allegro` for the default 1050-taxel layout of the Allegro hand,
    :meth:`from_grids` for a layout of rectangular sections, :meth:`from_mask` for a layout
    drawn on a Tekscan sensor grid (as read by :func:`sktactile.io.read_tekscan`), or the
    constructor for arbitrary arrays.

    Parameters
    ----------
    section_names : sequence of str
        Unique name of each section, in output order.
    section_index : array-like of int, shape (n_taxels,)
        Section (index into ``section_names``) of each taxel. Every section must own at least
        one taxel.
    positions_mm : array-like of float, shape (n_taxels, 2)
        Taxel centre ``(x, y)`` in mm in the frame of its section.
    outlines_mm : list of array-like, shape (k, 2), default=None
        Outline polygon of each section in its frame (used for distances to the section's
        edge). ``None``: the bounding box of the section's taxel centres widened by half a
        pitch on each side.
    pitch_mm : float, default=4.6
        Taxel pitch in mm.
    section_shapes : array-like of int, shape (n_sections, 2), default=None
        Taxel ``(rows, cols)`` of each rectangular section, ``(-1, -1)`` for sections that
        are not full rectangles. ``None``: all ``(-1, -1)``.
    grid_shape : tuple of int (rows, cols), default=None
        Shape of the sensor grid (the flattened sheet) the taxels are cut from, if known.
    grid_index : array-like of int, shape (n_taxels,), default=None
        Row-major flat index of each taxel in that grid (required with ``grid_shape``).

    Attributes
    ----------
    section_names : tuple of str
    section_index : ndarray of int, shape (n_taxels,)
    positions_mm : ndarray of float, shape (n_taxels, 2)
    outlines_mm : list of ndarray, shape (k, 2)
    section_shapes : ndarray of int, shape (n_sections, 2)
    pitch_mm : float
    grid_shape : tuple of int or None
    grid_index : ndarray of int or None
    n_taxels : int
    n_sections : int

    Notes
    -----
    Frames of the default Allegro layout (:meth:`allegro`):

    - every section is a rectangle whose frame has its origin at a corner of the
      rectangle; ``x`` runs across the section's width and ``y`` along its length;
    - phalanges: ``y`` from the proximal joint towards the finger tip, ``x`` from the side
      facing the thumb;
    - palm: ``y`` from the wrist towards the finger bases, ``x`` from the thumb side towards
      the ring-finger side;
    - taxel centres sit at ``((j + 0.5) * pitch, (i + 0.5) * pitch)`` for taxel row ``i``
      (along ``y``) and column ``j`` (along ``x``); inside a section taxels are ordered
      row-major, and sections follow each other in ``section_names`` order.

    Examples
    --------
    >>> from sktactile.preprocessing import TekscanLayout
    >>> layout = TekscanLayout.allegro()
    >>> layout.n_taxels, layout.n_sections
    (1050, 13)
    >>> layout.section_names[:2]
    ('palm', 'index_proximal')
    >>> layout.positions_mm[0].tolist()
    [2.3, 2.3]
    """

    def __init__(
        self,
        section_names,
        section_index,
        positions_mm,
        *,
        outlines_mm=None,
        pitch_mm=4.6,
        section_shapes=None,
        grid_shape=None,
        grid_index=None,
    ):
        names = tuple(section_names)
        if len(names) == 0:
            raise ValueError("A TekscanLayout needs at least one section.")
        if not all(isinstance(n, str) and n for n in names):
            raise TypeError("section_names must be non-empty strings.")
        if len(set(names)) != len(names):
            raise ValueError(f"section_names must be unique, got {names}.")
        index = np.asarray(section_index)
        if index.ndim != 1 or index.size == 0:
            raise ValueError(
                f"section_index must be a non-empty 1-D array, got shape {index.shape}."
            )
        if not np.issubdtype(index.dtype, np.integer):
            raise TypeError(f"section_index must hold integers, got dtype {index.dtype}.")
        if index.min() < 0 or index.max() >= len(names):
            raise ValueError(
                f"section_index values must lie in [0, {len(names) - 1}] (one per section name)."
            )
        counts = np.bincount(index, minlength=len(names))
        if np.any(counts == 0):
            missing = [names[k] for k in np.flatnonzero(counts == 0)]
            raise ValueError(f"Sections without any taxel: {missing}.")
        positions = np.asarray(positions_mm, dtype=float)
        if positions.shape != (index.size, 2):
            raise ValueError(
                f"positions_mm must have shape (n_taxels, 2) = ({index.size}, 2), "
                f"got {positions.shape}."
            )
        if not np.all(np.isfinite(positions)):
            raise ValueError("positions_mm must be finite.")
        if not isinstance(pitch_mm, numbers.Real) or not pitch_mm > 0:
            raise ValueError(f"pitch_mm must be a positive number, got {pitch_mm!r}.")
        self.section_names = names
        self.section_index = index.astype(np.intp)
        self.positions_mm = positions
        self.pitch_mm = float(pitch_mm)

        if section_shapes is None:
            shapes = np.full((len(names), 2), -1, dtype=int)
        else:
            shapes = np.asarray(section_shapes, dtype=int)
            if shapes.shape != (len(names), 2):
                raise ValueError(
                    f"section_shapes must have shape (n_sections, 2) = ({len(names)}, 2), "
                    f"got {shapes.shape}."
                )
            for k, (r, c) in enumerate(shapes):
                if r > 0 and c > 0 and r * c != counts[k]:
                    raise ValueError(
                        f"section {names[k]!r} has shape {r} x {c} but {counts[k]} taxels."
                    )
        self.section_shapes = shapes

        if outlines_mm is None:
            half = self.pitch_mm / 2
            outlines = []
            for k in range(len(names)):
                p = positions[index == k]
                lo = p.min(axis=0) - half
                hi = p.max(axis=0) + half
                outlines.append(
                    np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
                )
        else:
            outlines = [np.asarray(o, dtype=float) for o in outlines_mm]
            if len(outlines) != len(names):
                raise ValueError(
                    f"outlines_mm needs one polygon per section ({len(names)}), got {len(outlines)}."
                )
            for name, o in zip(names, outlines, strict=True):
                if o.ndim != 2 or o.shape[1] != 2 or o.shape[0] < 3:
                    raise ValueError(
                        f"outline of section {name!r} must have shape (k>=3, 2), got {o.shape}."
                    )
        self.outlines_mm = outlines

        if (grid_shape is None) != (grid_index is None):
            raise ValueError("grid_shape and grid_index must be given together.")
        if grid_shape is not None:
            grid_shape = tuple(int(s) for s in grid_shape)
            gidx = np.asarray(grid_index)
            if len(grid_shape) != 2 or min(grid_shape) < 1:
                raise ValueError(f"grid_shape must be (rows, cols), got {grid_shape}.")
            if gidx.shape != index.shape or not np.issubdtype(gidx.dtype, np.integer):
                raise ValueError(f"grid_index must be {index.size} integers, got {gidx.shape}.")
            if gidx.min() < 0 or gidx.max() >= grid_shape[0] * grid_shape[1]:
                raise ValueError("grid_index values must lie inside the grid.")
            if np.unique(gidx).size != gidx.size:
                raise ValueError("grid_index must not map two taxels to one grid cell.")
            gidx = gidx.astype(np.intp)
        else:
            gidx = None
        self.grid_shape = grid_shape
        self.grid_index = gidx

    # ------------------------------------------------------------------ constructors
    @classmethod
    def allegro(cls):
        """Default 1050-taxel layout of the Allegro hand (13 rectangular sections).

        Palm 20 x 24 taxels (92 mm long x 110.4 mm wide), index/middle/ring phalanges 6
        taxels wide (27.6 mm) and 11, 8, 5 long (50.6, 36.8, 23 mm: Allegro links of about 54, 38.4 and
        27 mm), thumb phalanges 10, 8, 5 long. 480 + 3 x 144 + 138 = 1050 taxels at 4.6 mm.
        The layout also carries a schematic flattened sheet of 44 x 30 cells
        (``grid_shape``/``grid_index``): thumb strip in columns 0-5, palm in rows 0-19 of
        columns 6-29, fingers above it; it is this library's own drawing, not Tekscan's
        sensor map.

        Returns
        -------
        layout : TekscanLayout
            The Allegro hand's 13 sections.

        Examples
        --------
        >>> from sktactile.preprocessing import TekscanLayout
        >>> layout = TekscanLayout.allegro()
        >>> layout.section_shapes[0].tolist(), layout.grid_shape
        ([20, 24], (44, 30))
        """
        return cls.from_grids(
            _ALLEGRO_SHAPES,
            ALLEGRO_SECTION_NAMES,
            pitch_mm=4.6,
            grid_shape=_ALLEGRO_SHEET_SHAPE,
            grid_origins=_ALLEGRO_SHEET_ORIGINS,
        )

    @classmethod
    def from_grids(
        cls, shapes, section_names=None, *, pitch_mm=4.6, grid_shape=None, grid_origins=None
    ):
        """Layout of rectangular sections of ``rows x cols`` taxels.

        Parameters
        ----------
        shapes : sequence of (int, int)
            ``(rows, cols)`` of each section; rows run along ``y``, columns along ``x``.
        section_names : sequence of str, default=None
            ``None``: ``"section0"``, ``"section1"``, ...
        pitch_mm : float, default=4.6
            Taxel pitch.
        grid_shape : (int, int), default=None
            Shape of a sensor sheet holding all sections (optional).
        grid_origins : sequence of (int, int), default=None
            Sheet ``(row, col)`` of taxel ``(0, 0)`` of each section (with ``grid_shape``).

        Returns
        -------
        layout : TekscanLayout
            The sections, their taxel centres in row-major order.

        Examples
        --------
        >>> from sktactile.preprocessing import TekscanLayout
        >>> layout = TekscanLayout.from_grids([(2, 3)], ["pad"], pitch_mm=1.0)
        >>> layout.positions_mm.tolist()
        [[0.5, 0.5], [1.5, 0.5], [2.5, 0.5], [0.5, 1.5], [1.5, 1.5], [2.5, 1.5]]
        """
        shapes = [tuple(int(v) for v in s) for s in shapes]
        if len(shapes) == 0 or any(len(s) != 2 or min(s) < 1 for s in shapes):
            raise ValueError(
                f"shapes must be a non-empty list of positive (rows, cols), got {shapes}."
            )
        if section_names is None:
            section_names = [f"section{k}" for k in range(len(shapes))]
        if len(section_names) != len(shapes):
            raise ValueError(
                f"{len(section_names)} section names for {len(shapes)} section shapes."
            )
        pitch = float(pitch_mm)
        index, positions, outlines, gidx = [], [], [], []
        if (grid_shape is None) != (grid_origins is None):
            raise ValueError("grid_shape and grid_origins must be given together.")
        for k, (rows, cols) in enumerate(shapes):
            ii, jj = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
            ii, jj = ii.ravel(), jj.ravel()
            index.append(np.full(ii.size, k))
            positions.append(np.column_stack([(jj + 0.5) * pitch, (ii + 0.5) * pitch]))
            outlines.append(_rectangle(cols * pitch, rows * pitch))
            if grid_shape is not None:
                r0, c0 = grid_origins[k]
                if r0 < 0 or c0 < 0 or r0 + rows > grid_shape[0] or c0 + cols > grid_shape[1]:
                    raise ValueError(f"section {section_names[k]!r} does not fit in the grid.")
                gidx.append((r0 + ii) * grid_shape[1] + (c0 + jj))
        return cls(
            section_names,
            np.concatenate(index),
            np.concatenate(positions),
            outlines_mm=outlines,
            pitch_mm=pitch,
            section_shapes=shapes,
            grid_shape=grid_shape,
            grid_index=None if grid_shape is None else np.concatenate(gidx),
        )

    @classmethod
    def from_mask(cls, mask, section_names=None, *, row_spacing_mm=4.6, col_spacing_mm=None):
        """Layout drawn on a Tekscan sensor grid with a region mask.

        Parameters
        ----------
        mask : array-like of int, shape (rows, cols)
            Section of each grid cell (``0 .. n_sections - 1``), negative for cells that
            belong to no section (outside the outline, or unused such as finger sides).
        section_names : sequence of str, default=None
            One name per section label; ``None``: ``"section0"``, ...
        row_spacing_mm : float, default=4.6
            Distance between grid rows (the read file's ``row_spacing``).
        col_spacing_mm : float, default=None
            Distance between grid columns; ``None``: same as ``row_spacing_mm``.

        Returns
        -------
        layout : TekscanLayout
            Taxels ordered section by section, row-major inside a section; each section's
            frame has its origin at the corner (lowest row, lowest column) of the section's
            bounding box, ``x`` along grid columns and ``y`` along grid rows. Sections that
            fill their bounding box get their ``section_shapes``; others ``(-1, -1)``. Each
            outline traces the outer boundary of the section's cells (holes ignored).
            ``grid_shape``/``grid_index`` record where each taxel sits in the grid, so that
            :meth:`taxels_from_grid` cuts recorded frames into the layout's vector.

        Examples
        --------
        >>> import numpy as np
        >>> from sktactile.preprocessing import TekscanLayout
        >>> mask = np.array([[0, 0, -1], [1, 1, 1]])
        >>> layout = TekscanLayout.from_mask(mask, ["a", "b"], row_spacing_mm=2.0)
        >>> layout.section_index.tolist(), layout.grid_index.tolist()
        ([0, 0, 1, 1, 1], [0, 1, 3, 4, 5])
        >>> layout.positions_mm[2:].tolist()
        [[1.0, 1.0], [3.0, 1.0], [5.0, 1.0]]
        """
        mask = np.asarray(mask)
        if mask.ndim != 2 or mask.size == 0:
            raise ValueError(f"mask must be a non-empty 2-D grid, got shape {mask.shape}.")
        if not np.issubdtype(mask.dtype, np.integer):
            raise TypeError(f"mask must hold integer section labels, got dtype {mask.dtype}.")
        labels = np.unique(mask[mask >= 0])
        if labels.size == 0:
            raise ValueError("mask has no cell with a section label (all negative).")
        n_sections = int(labels.max()) + 1
        if section_names is None:
            section_names = [f"section{k}" for k in range(n_sections)]
        if len(section_names) != n_sections:
            raise ValueError(
                f"mask labels go up to {n_sections - 1} but {len(section_names)} names are given."
            )
        dy = float(row_spacing_mm)
        dx = dy if col_spacing_mm is None else float(col_spacing_mm)
        if not (dx > 0 and dy > 0):
            raise ValueError("grid spacings must be positive.")
        index, positions, outlines, gidx, shapes = [], [], [], [], []
        for k in range(n_sections):
            rr, cc = np.nonzero(mask == k)
            if rr.size == 0:
                raise ValueError(f"section {section_names[k]!r} (label {k}) has no cell in mask.")
            r0, c0 = rr.min(), cc.min()
            nr, nc = rr.max() - r0 + 1, cc.max() - c0 + 1
            index.append(np.full(rr.size, k))
            positions.append(np.column_stack([(cc - c0 + 0.5) * dx, (rr - r0 + 0.5) * dy]))
            outline = cell_outline(rr - r0, cc - c0)
            outlines.append(outline * [dx, dy])
            gidx.append(rr * mask.shape[1] + cc)
            shapes.append((nr, nc) if rr.size == nr * nc else (-1, -1))
        return cls(
            section_names,
            np.concatenate(index),
            np.concatenate(positions),
            outlines_mm=outlines,
            pitch_mm=min(dx, dy),
            section_shapes=shapes,
            grid_shape=mask.shape,
            grid_index=np.concatenate(gidx),
        )

    @classmethod
    def strip(cls, n_taxels, *, pitch_mm=4.6):
        """One rectangular section ``"strip"`` of ``1 x n_taxels`` taxels.

        Useful as a layout factory (``TekscanSectioner(layout=TekscanLayout.strip)``) when
        the width of the data is only known at fit time.

        Parameters
        ----------
        n_taxels : int
            Number of taxels, laid along ``x``.
        pitch_mm : float, default=4.6
            Taxel pitch.

        Returns
        -------
        layout : TekscanLayout

        Examples
        --------
        >>> from sktactile.preprocessing import TekscanLayout
        >>> TekscanLayout.strip(3, pitch_mm=1.0).positions_mm[:, 0].tolist()
        [0.5, 1.5, 2.5]
        """
        if int(n_taxels) < 1:
            raise ValueError(f"A strip needs at least one taxel, got n_taxels={n_taxels}.")
        return cls.from_grids([(1, int(n_taxels))], ["strip"], pitch_mm=pitch_mm)

    # ------------------------------------------------------------------ properties / helpers
    @property
    def n_taxels(self):
        """Number of taxels."""
        return self.section_index.size

    @property
    def n_sections(self):
        """Number of sections."""
        return len(self.section_names)

    def feature_names(self):
        """Name the sectioner's output channels, section-major.

        Returns
        -------
        names : ndarray of str, shape (3 * n_sections,)
            ``<section>_cop_x``, ``<section>_cop_y``, ``<section>_force`` for each section.
        """
        return np.asarray(
            [f"{s}_{q}" for s in self.section_names for q in ("cop_x", "cop_y", "force")],
            dtype=object,
        )

    def section_centers_mm(self):
        """Mean taxel centre of each section, shape ``(n_sections, 2)``."""
        sums = np.zeros((self.n_sections, 2))
        np.add.at(sums, self.section_index, self.positions_mm)
        return sums / np.bincount(self.section_index, minlength=self.n_sections)[:, None]

    def taxels_from_grid(self, frames):
        """Cut sensor-grid frames ``(..., rows, cols)`` into taxel vectors ``(..., n_taxels)``.

        Parameters
        ----------
        frames : array-like, shape (..., rows, cols)
            Frames on the layout's ``grid_shape`` (e.g. ``read_tekscan(path).frames``).

        Returns
        -------
        taxels : ndarray, shape (..., n_taxels)
            The value of each taxel's grid cell, in taxel order.
        """
        if self.grid_shape is None:
            raise ValueError("This layout has no grid_shape/grid_index: it cannot cut grids.")
        frames = np.asarray(frames)
        if frames.ndim < 2 or frames.shape[-2:] != self.grid_shape:
            raise ValueError(
                f"frames must end with the layout's grid shape {self.grid_shape}, "
                f"got shape {frames.shape}."
            )
        flat = frames.reshape(frames.shape[:-2] + (-1,))
        return flat[..., self.grid_index]

    def edge_distance_mm(self, points, section):
        """Distance (mm) from points to the outline of one section.

        Parameters
        ----------
        points : array-like, shape (..., 2)
            Points ``(x, y)`` in the section's frame (e.g. a centre of pressure).
        section : int or str
            Section index or name.

        Returns
        -------
        distance : ndarray, shape (...)
            Euclidean distance to the nearest outline edge (unsigned).

        Examples
        --------
        >>> from sktactile.preprocessing import TekscanLayout
        >>> layout = TekscanLayout.allegro()
        >>> float(layout.edge_distance_mm([10.0, 50.0], "palm"))
        10.0
        """
        k = self.section_names.index(section) if isinstance(section, str) else int(section)
        return self._edge_distance_inside(np.asarray(points, dtype=float), k)[0]

    def _edge_distance_inside(self, p, k):
        """(distance to the outline of section ``k``, whether inside it) of points p (..., 2).

        For a convex outline (every default one: rectangles) a point inside is as far from
        the outline as from the nearest edge's line: one product with the edges' inward
        normals, also telling inside from outside; the points outside (and every point
        of a concave outline) take the distance to the nearest segment and ray casting.
        """
        poly = self.outlines_mm[k]
        planes = self._convex_planes(k)
        if planes is not None:
            normals, offsets = planes
            signed = p @ normals.T - offsets  # (..., n_edges), >= 0 inside
            dist = signed.min(axis=-1)
            inside = dist >= 0
            if inside.all():
                return dist, inside
            dist = np.where(inside, dist, _segment_distance(p, poly))
            return dist, inside
        return _segment_distance(p, poly), _ray_inside(p, poly)

    def _convex_planes(self, k):
        """Inward unit normals and offsets of the edges of a convex outline ``k`` (or None)."""
        cache = self.__dict__.setdefault("_planes", {})
        if k not in cache:
            poly = self.outlines_mm[k]
            edge = np.roll(poly, -1, axis=0) - poly
            cross = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - \
                edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
            length = np.hypot(edge[:, 0], edge[:, 1])
            if np.all(length > 0) and (np.all(cross > 0) or np.all(cross < 0)):
                turn = 1.0 if np.all(cross > 0) else -1.0  # counter-clockwise: inward is left
                normals = turn * np.stack([-edge[:, 1], edge[:, 0]], axis=1) / length[:, None]
                cache[k] = (normals, np.sum(normals * poly, axis=1))
            else:
                cache[k] = None
        return cache[k]

    def __repr__(self):
        return f"TekscanLayout(n_sections={self.n_sections}, n_taxels={self.n_taxels})"

    def __eq__(self, other):
        if not isinstance(other, TekscanLayout):
            return NotImplemented
        return (
            self.section_names == other.section_names
            and np.array_equal(self.section_index, other.section_index)
            and np.array_equal(self.positions_mm, other.positions_mm)
            and self.pitch_mm == other.pitch_mm
            and self.grid_shape == other.grid_shape
        )

    __hash__ = None



def _segment_distance(p, poly):
    """Distance of points p (..., 2) to the nearest segment of the polygon ``poly``."""
    p = p[..., None, :]
    a = poly
    ab = np.roll(poly, -1, axis=0) - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.sqrt(np.sum((p - closest) ** 2, axis=-1)).min(axis=-1)


def _ray_inside(points, poly):
    """Whether points ``(..., 2)`` lie inside the polygon ``poly`` (n, 2) (ray casting)."""
    x, y = points[..., 0, None], points[..., 1, None]
    a, b = poly, np.roll(poly, -1, axis=0)
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.count_nonzero(crosses & (x < at), axis=-1) % 2) == 1


@functools.cache
def _allegro():
    """The Allegro layout ``check_layout(None)`` gives: built once, its arrays read-only."""
    layout = TekscanLayout.allegro()
    for value in vars(layout).values():
        for arr in value if isinstance(value, list) else [value]:
            if isinstance(arr, np.ndarray):
                arr.setflags(write=False)
    return layout


def check_layout(layout, n_taxels=None, *, sections=(), name="layout"):
    """Check a ``layout`` argument: the one place where ``None`` means the Allegro layout.

    Parameters
    ----------
    layout : TekscanLayout, callable or None
        ``None``: :meth:`TekscanLayout.allegro`; a callable is called with ``n_taxels`` and
        must return a layout (e.g. :meth:`TekscanLayout.strip`).
    n_taxels : int, default=None
        Number of taxels the layout must have (the width of the data it will read); ``None``:
        any (a callable layout then cannot be built).
    sections : sequence of str, default=()
        Section names the layout must have (e.g. ``("palm",)`` for the slip rule).
    name : str, default="layout"
        Name of the argument, quoted in error messages.

    Returns
    -------
    layout : TekscanLayout
        The checked layout.

    Raises
    ------
    TypeError
        If ``layout`` is neither a layout, a callable nor ``None``.
    ValueError
        If the layout has another number of taxels than ``n_taxels`` or lacks a section.

    Examples
    --------
    >>> from sktactile.preprocessing._layout import check_layout
    >>> check_layout(None, 1050)
    TekscanLayout(n_sections=13, n_taxels=1050)
    >>> check_layout(TekscanLayout.strip, 4).section_names
    ('strip',)
    """
    if layout is None:
        layout = _allegro()
    elif callable(layout) and not isinstance(layout, TekscanLayout):
        if n_taxels is None:
            raise ValueError(f"The {name} factory {layout!r} needs the number of taxels.")
        built = layout(n_taxels)
        if not isinstance(built, TekscanLayout):
            raise ValueError(
                f"The {name} factory {layout!r} must return a TekscanLayout of {n_taxels} "
                f"taxels, got {built!r}."
            )
        layout = built
    elif not isinstance(layout, TekscanLayout):
        raise TypeError(
            f"{name} must be a TekscanLayout, a callable or None, got {type(layout).__name__}."
        )
    if n_taxels is not None and layout.n_taxels != n_taxels:
        raise ValueError(
            f"The data has {n_taxels} taxels on its last axis but the {name} has "
            f"{layout.n_taxels} (shape (..., {layout.n_taxels}))."
        )
    missing = [s for s in sections if s not in layout.section_names]
    if missing:
        raise ValueError(
            f"The {name} has no {missing[0]!r} section: {layout.section_names}."
        )
    return layout
