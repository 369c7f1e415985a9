"""Search-space dimensions for particle swarm optimisation.

Every dimension maps the unit interval ``[0, 1]`` (where the swarm flies) to parameter
values and back:

* ``Real``: continuous, linear or log scale (searched in log space);
* ``Integer``: integers on a regular grid (``step``), linear or log scale; the unit interval
  is split into equal cells, one per admissible value, and a position is rounded to its cell;
* ``Categorical``: ``k`` unordered choices, one cell of width ``1 / k`` per choice.

Categorical dimensions are accepted but searched as if their choices were ordered (in the
order given): the swarm has no notion of distance between unordered values, so keep
categorical dimensions few and short, or fix them and give one space per choice
(``PSOSearchCV`` takes a list of spaces, one swarm each).

A parameter name of the form ``"name[i]"`` declares component ``i`` of a vector parameter:
``"time_constants[0]"``, ``"time_constants[1]"`` are searched as two scalars and passed to
the estimator as one tuple ``time_constants=(v0, v1)``.
"""

import math
import numbers
import re

import numpy as np

__all__ = ["Categorical", "Integer", "Real", "check_search_space"]

_VECTOR_KEY = re.compile(r"^(?P<name>.+)\[(?P<index>\d+)\]$")


def _unit(u):
    """Unit coordinates as a float array, clipped to ``[0, 1]``."""
    return np.clip(np.asarray(u, dtype=float), 0.0, 1.0)


class _Dimension:
    """The unit-interval arithmetic the dimensions share.

    A discrete dimension splits ``[0, 1]`` into ``_n`` equal cells, one per admissible
    value; a continuous (or log-cell) one maps ``[0, 1]`` linearly onto ``[_a, _b]``.
    """

    def decode(self, u):
        """Map unit coordinates ``u`` to values.

        Parameters
        ----------
        u : array-like of float
            Unit coordinates in ``[0, 1]`` (clipped).

        Returns
        -------
        values : ndarray
            Values in ``[low, high]``, on the ``step`` grid when there is one; integers
            (``int64``, rounded) for an :class:`Integer` dimension; the selected choices
            (an object array) for a :class:`Categorical` one.
        """
        return self._decode(_unit(u))

    def _cell(self, u):
        """Index (as float) of the cell holding each clipped unit coordinate ``u``."""
        return np.minimum(np.floor(u * self._n), self._n - 1)

    def _cell_centre(self, k):
        """Unit coordinate of the centre of cell ``k``."""
        return np.clip((k + 0.5) / self._n, 0.0, 1.0)

    def _step_cell_centre(self, value):
        """Centre of the cell of each value of the grid ``low + k * step``."""
        return self._cell_centre(np.round((value - self.low) / self.step))

    def _to_span(self, u):
        """``[0, 1]`` -> ``[_a, _b]``."""
        return self._a + u * (self._b - self._a)

    def _from_span(self, x):
        """``[_a, _b]`` -> ``[0, 1]`` (clipped)."""
        return np.clip((x - self._a) / (self._b - self._a), 0.0, 1.0)


class _NumericDimension(_Dimension):
    """``encode`` of arrays, and the ``repr``, of :class:`Real` and :class:`Integer`."""

    # the step that the repr leaves out
    _default_step = None

    def encode(self, value):
        """Map values to unit coordinates (the inverse of :meth:`decode`).

        A value on a grid (an :class:`Integer`, or a ``step``) maps to the centre of its
        cell.

        Parameters
        ----------
        value : array-like
            Values in ``[low, high]``.

        Returns
        -------
        u : ndarray
            Unit coordinates in ``[0, 1]``.
        """
        return self._encode(np.asarray(value, dtype=float))

    def __repr__(self):
        extra = ", log=True" if self.log else ""
        extra += f", step={self.step!r}" if self.step != self._default_step else ""
        return f"{type(self).__name__}({self.low!r}, {self.high!r}{extra})"


class Real(_NumericDimension):
    """A continuous dimension ``[low, high]``, linear or log scale.

    Parameters
    ----------
    low, high : float
        Bounds, ``low <= high`` (``low > 0`` on a log scale).
    log : bool, default=False
        Search ``log(value)`` uniformly instead of ``value``.
    step : float, default=None
        If given, values are restricted to ``low + k * step`` (a discrete grid).

    Examples
    --------
    >>> from sktactile.model_selection import Real
    >>> dim = Real(1e-3, 10.0, log=True)
    >>> round(float(dim.decode(0.5)), 12)
    0.1
    """

    def __init__(self, low, high, *, log=False, step=None):
        low, high = _check_bounds(low, high, log)
        if step is not None:
            if log:
                raise ValueError("a log-scale dimension cannot have a step.")
            if not step > 0:
                raise ValueError(f"step must be > 0, got {step!r}.")
        self.low, self.high, self.log, self.step = low, high, bool(log), step
        if step is not None:
            self._n = int(math.floor((high - low) / step + 1e-9)) + 1
        if log:
            self._a, self._b = math.log(low), math.log(high)
        else:
            self._a, self._b = low, high

    def _decode(self, u):
        if self.step is not None:
            return np.minimum(self.low + self._cell(u) * self.step, self.high)
        x = self._to_span(u)
        if self.log:
            x = np.exp(x)
        return np.clip(x, self.low, self.high)

    def _encode(self, value):
        if self.step is not None:
            return self._step_cell_centre(value)
        if self._b == self._a:
            return np.full_like(value, 0.5)
        return self._from_span(np.log(value) if self.log else value)


class Integer(_NumericDimension):
    """An integer dimension ``{low, low + step, ..., high}``, linear or log scale.

    Parameters
    ----------
    low, high : int
        Bounds, both included, ``low <= high`` (``low >= 1`` on a log scale).
    log : bool, default=False
        Cells of equal width in ``log(value)`` (``value`` in ``[low - 0.5, high + 0.5]``).
    step : int, default=1
        Grid spacing (must be 1 on a log scale).

    Examples
    --------
    >>> from sktactile.model_selection import Integer
    >>> dim = Integer(1, 4)
    >>> dim.decode([0.0, 0.3, 0.99]).tolist()
    [1, 2, 4]
    """

    _default_step = 1

    def __init__(self, low, high, *, log=False, step=1):
        for name, v in (("low", low), ("high", high), ("step", step)):
            if not isinstance(v, numbers.Integral) or isinstance(v, bool):
                raise TypeError(f"Integer dimension: {name} must be an integer, got {v!r}.")
        low, high = int(low), int(high)
        if low > high:
            raise ValueError(f"inverted bounds: low={low!r} > high={high!r}.")
        if log and low < 1:
            raise ValueError(f"a log-scale integer dimension needs low >= 1, got {low!r}.")
        if step < 1 or (log and step != 1):
            raise ValueError(f"step must be >= 1 (and 1 on a log scale), got {step!r}.")
        self.low, self.high, self.log, self.step = low, high, bool(log), int(step)
        self._n = (high - low) // self.step + 1
        if log:
            self._a, self._b = math.log(low - 0.5), math.log(high + 0.5)

    def _decode(self, u):
        if self.log:
            v = np.round(np.exp(self._to_span(u)))
            return np.clip(v, self.low, self.high).astype(np.int64)
        return (self.low + self._cell(u) * self.step).astype(np.int64)

    def _encode(self, value):
        if self.log:
            return self._from_span(np.log(value))
        return self._step_cell_centre(value)


class Categorical(_Dimension):
    """A dimension over ``k`` choices, searched in the order given (see module notes).

    Parameters
    ----------
    choices : sequence
        The admissible values (at least one).

    Examples
    --------
    >>> from sktactile.model_selection import Categorical
    >>> Categorical(["a", "b", "c"]).decode([0.1, 0.5, 1.0]).tolist()
    ['a', 'b', 'c']
    """

    def __init__(self, choices):
        choices = list(choices)
        if len(choices) == 0:
            raise ValueError("a categorical dimension needs at least one choice.")
        self.choices = choices
        self._n = len(choices)

    def index(self, u):
        """Index of the choice selected by unit coordinates ``u``.

        Parameters
        ----------
        u : array-like of float
            Unit coordinates, as for :meth:`decode`.

        Returns
        -------
        index : ndarray of int
            Index into ``choices`` (one cell of width ``1 / k`` per choice).
        """
        return self._cell(_unit(u)).astype(np.int64)

    def _decode(self, u):
        idx = self.index(u)
        out = np.empty(idx.shape, dtype=object)
        for pos, k in np.ndenumerate(idx):
            out[pos] = self.choices[k]
        return out

    def encode(self, value):
        """Map a choice to the centre of its cell.

        Parameters
        ----------
        value : object
            One of ``choices``.

        Returns
        -------
        u : float
            Unit coordinates in ``[0, 1]``.
        """
        for k, c in enumerate(self.choices):
            if c is value or c == value:
                return np.float64(self._cell_centre(k))
        raise ValueError(f"{value!r} is not one of the choices {self.choices!r}.")

    def __repr__(self):
        return f"Categorical({self.choices!r})"


def _check_bounds(low, high, log):
    for name, v in (("low", low), ("high", high)):
        if not isinstance(v, numbers.Real) or isinstance(v, bool) or not math.isfinite(v):
            raise TypeError(f"{name} must be a finite real number, got {v!r}.")
    low, high = float(low), float(high)
    if low > high:
        raise ValueError(f"inverted bounds: low={low!r} > high={high!r}.")
    if log and low <= 0:
        raise ValueError(f"a log-scale dimension needs low > 0, got low={low!r}.")
    return low, high


def _from_scipy(name, dist):
    """Translate a frozen scipy.stats uniform / loguniform / randint."""
    dname = getattr(getattr(dist, "dist", None), "name", None)
    lo, hi = dist.support()
    if dname == "uniform":
        return Real(float(lo), float(hi))
    if dname in ("loguniform", "reciprocal"):
        return Real(float(lo), float(hi), log=True)
    if dname == "randint":
        return Integer(int(lo), int(hi))
    raise TypeError(
        f"parameter {name!r}: unsupported distribution scipy.stats.{dname}; use uniform, "
        "loguniform or randint (the swarm needs bounds), a tuple (low, high[, 'log']) or "
        "a list of choices."
    )


def _to_dimension(name, spec):
    if isinstance(spec, (Real, Integer, Categorical)):
        return spec
    if hasattr(spec, "rvs") and hasattr(spec, "support"):
        return _from_scipy(name, spec)
    if isinstance(spec, tuple):
        log = False
        if len(spec) == 3:
            if spec[2] != "log":
                raise ValueError(
                    f"parameter {name!r}: the third element of a bounds tuple must be 'log', "
                    f"got {spec[2]!r}."
                )
            log = True
        elif len(spec) != 2:
            raise ValueError(
                f"parameter {name!r}: a bounds tuple is (low, high) or (low, high, 'log'), "
                f"got {spec!r}."
            )
        low, high = spec[0], spec[1]
        try:
            if all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in spec[:2]):
                return Integer(low, high, log=log)
            return Real(low, high, log=log)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"parameter {name!r}: {exc}") from None
    if isinstance(spec, (list, np.ndarray)):
        try:
            return Categorical(spec)
        except ValueError as exc:
            raise ValueError(f"parameter {name!r}: {exc}") from None
    raise TypeError(
        f"parameter {name!r}: cannot search {spec!r}; give a tuple (low, high), "
        "(low, high, 'log'), a scipy.stats uniform/loguniform/randint, or a list of choices."
    )


class SearchSpace:
    """Ordered dimensions with the vector-parameter assembly (internal helper)."""

    def __init__(self, names, dimensions):
        self.names = list(names)
        self.dimensions = list(dimensions)
        # vector parameters: base name -> list of (index, column)
        groups = {}
        for col, key in enumerate(self.names):
            m = _VECTOR_KEY.match(key)
            if m is not None:
                groups.setdefault(m.group("name"), []).append((int(m.group("index")), col))
        for base, items in groups.items():
            idx = sorted(i for i, _ in items)
            if idx != list(range(len(idx))):
                raise ValueError(
                    f"vector parameter {base!r}: components must be numbered 0..{len(idx) - 1} "
                    f"without gaps, got {idx}."
                )
            if base in self.names:
                raise ValueError(f"parameter {base!r} is given both whole and by components.")
        self._vectors = {b: [c for _, c in sorted(items)] for b, items in groups.items()}
        self._scalars = [
            (key, col) for col, key in enumerate(self.names) if _VECTOR_KEY.match(key) is None
        ]

    @property
    def n_dims(self):
        return len(self.dimensions)

    @property
    def n_searchable(self):
        """Number of dimensions with more than one value (the others are fixed values)."""
        return sum(not _is_fixed(d) for d in self.dimensions)

    def fixed_params(self):
        """The one parameter dict of a space without a searchable dimension."""
        return self.decode(np.full((1, self.n_dims), 0.5))[0]

    def estimator_param_names(self):
        """Names passed to ``set_params`` (vector components merged)."""
        return [k for k, _ in self._scalars] + list(self._vectors)

    def _fast_columns(self):
        """Columns of continuous (stepless) Real dimensions, decoded in one vector op."""
        if not hasattr(self, "_fast"):
            cols = [
                j for j, d in enumerate(self.dimensions) if isinstance(d, Real) and d.step is None
            ]
            dims = [self.dimensions[j] for j in cols]
            self._fast = (
                np.array(cols, dtype=np.intp),
                np.array([d._a for d in dims]),
                np.array([d._b - d._a for d in dims]),
                np.array([d.log for d in dims], dtype=bool),
                np.array([d.low for d in dims]),
                np.array([d.high for d in dims]),
            )
        return self._fast

    def decode(self, U):
        """Unit positions ``(n, d)`` -> list of parameter dicts (Python scalars)."""
        U = np.clip(np.atleast_2d(np.asarray(U, dtype=float)), 0.0, 1.0)
        cols = [None] * self.n_dims
        fast, a, span, log, low, high = self._fast_columns()
        if fast.size:
            V = a + U[:, fast] * span
            if log.any():
                V[:, log] = np.exp(V[:, log])
            np.clip(V, low, high, out=V)
            for k, j in enumerate(fast.tolist()):
                cols[j] = V[:, k].tolist()
        for j, dim in enumerate(self.dimensions):
            if cols[j] is None:
                v = dim.decode(U[:, j])
                cols[j] = v.tolist() if v.dtype != object else list(v)
        scalars, vectors = self._scalars, self._vectors
        out = []
        for i in range(U.shape[0]):
            params = {key: cols[col][i] for key, col in scalars}
            for base, members in vectors.items():
                params[base] = tuple(cols[c][i] for c in members)
            out.append(params)
        return out

    def snap(self, U):
        """Move unit positions to the centre of their integer/categorical/step cells."""
        U = np.array(U, dtype=float, copy=True)
        for j, dim in enumerate(self.dimensions):
            if isinstance(dim, Categorical):
                U[:, j] = dim._cell_centre(dim.index(U[:, j]))
            elif isinstance(dim, Integer) or getattr(dim, "step", None) is not None:
                U[:, j] = dim.encode(dim.decode(U[:, j]))
        return U


def _is_fixed(dim):
    """Whether a dimension admits one value only (a list of one choice, equal bounds)."""
    if isinstance(dim, Real) and dim.step is None:
        return dim.low == dim.high
    return dim._n == 1


def check_search_spaces(param_distributions):
    """Validate one space (a dict) or a list of spaces; return a list of
    :class:`SearchSpace` (internal helper of ``PSOSearchCV``).

    A list holds one dict per space, as scikit-learn's searches take a list of grids. An
    empty dict is a space without parameters (the estimator as it is); an error in item
    ``k`` of a list names ``param_distributions[k]``.
    """
    listed = isinstance(param_distributions, list)
    if isinstance(param_distributions, dict):
        items, where = [param_distributions], ["param_distributions"]
    elif listed:
        if len(param_distributions) == 0:
            raise ValueError(
                "param_distributions is an empty list: give at least one space (a dict "
                "mapping parameter names to bounds, distributions or lists of choices)."
            )
        items = param_distributions
        where = [f"param_distributions[{k}]" for k in range(len(items))]
    else:
        raise TypeError(
            "param_distributions must be a dict (one space) or a list of dicts (several "
            f"spaces), got {type(param_distributions).__name__}."
        )
    spaces = []
    for item, name in zip(items, where, strict=True):
        if not isinstance(item, dict):
            raise TypeError(
                f"{name} must be a dict mapping parameter names to bounds, distributions or "
                f"lists of choices (one space), got {type(item).__name__}: {item!r}."
            )
        if not item:
            spaces.append(SearchSpace([], []))
            continue
        if not listed:  # one dict: the messages of check_search_space
            spaces.append(check_search_space(item))
            continue
        try:
            spaces.append(check_search_space(item))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name}: {exc}") from None
    return spaces


def check_search_space(param_distributions):
    """Validate ``param_distributions`` and return a :class:`SearchSpace`.

    Accepts a dict mapping parameter names to a tuple ``(low, high)`` (integers if both
    bounds are integers), ``(low, high, "log")``, a frozen ``scipy.stats.uniform``,
    ``loguniform`` or ``randint``, a list of choices, or a :class:`Real`,
    :class:`Integer`, :class:`Categorical` instance.

    Parameters
    ----------
    param_distributions : dict
        Parameter name (``"name"`` or ``"name[i]"`` for component ``i`` of a vector
        parameter) -> bounds, distribution, list of choices or dimension.

    Returns
    -------
    space : SearchSpace
        The checked dimensions, in the dict's order.
    """
    if not isinstance(param_distributions, dict):
        raise TypeError(
            "param_distributions must be a dict mapping parameter names to bounds or "
            f"distributions, got {type(param_distributions).__name__} (a list of dicts is "
            "a list of spaces, which PSOSearchCV takes: check each dict on its own)."
        )
    if len(param_distributions) == 0:
        raise ValueError("param_distributions is empty: nothing to search.")
    names, dims = [], []
    for name, spec in param_distributions.items():
        if not isinstance(name, str):
            raise TypeError(f"parameter names must be str, got {name!r}.")
        names.append(name)
        dims.append(_to_dimension(name, spec))
    return SearchSpace(names, dims)
