"""The direct strategy of ESNRegressor: one readout from the primer to all forecast steps.

The readout's features are the reservoir state at ``state_delays_`` before the end of the
primer, the last ``n_readout_frames_`` frames and the plan of the ``known_future``
channels; its targets are the ``horizon * n_outputs`` future values (or their change
from the last frame). The ridge solution is reduced to ``readout_rank_`` components
(:func:`~sktactile.utils._ridge.reduced_rank`): ``readout_`` maps the features to the
components and ``readout_basis_`` the components to the forecast steps.

:class:`DirectStrategy` holds the fit and the forecast (a mixin of
:class:`~sktactile.esn.ESNRegressor`), :class:`DirectStream` the real-time forecast.
"""

import collections
from numbers import Integral

import numpy as np

from sktactile.esn import _reservoir as reservoir
from sktactile.esn._base import _RidgeChoice
from sktactile.esn._stream import ESNStream
from sktactile.linear_model._multistep import step_block_edges
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge
from sktactile.utils import _ridge_rows as ridge_rows

# Elements of the targets block accumulated at once by the direct readout.
_DIRECT_CHUNK = 4_000_000
# Readout rows (windows x steps) at most whose states the Numba kernel computes (a
# partial_fit call of a window or a few); more go through the batched NumPy kernel.
_FEW_ROWS = 8
# Steps of the plan of known future channels read by a direct readout (equally spaced over
# the horizon): enough to follow a motion over a few seconds, few enough to keep the
# readout small.
_PLAN_POINTS = 30
_INPUT_ALPHA_RATIOS = (1.0, 0.1, 0.01)


def _memory_budget():
    """Bytes a fit's readout may use: half the machine's physical memory."""
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):  # not POSIX: no limit known
        return float("inf")


def plan_features(plan, degree):
    """Readout features of the plan of known future channels (standardised).

    ``plan`` (m, H, n_known) is sampled at ``min(H, 30)`` equally spaced steps and
    expanded into its powers ``1 .. degree`` (so a readout can learn a smooth nonlinear
    response to the planned motion, e.g. to the sine of a planned angle); returns
    ``(m, n_points * n_known * degree)``.
    """
    m, H, _ = plan.shape
    idx = np.linspace(0, H - 1, min(H, _PLAN_POINTS)).round().astype(int)
    p = plan[:, idx].reshape(m, -1)
    return np.concatenate([p**d for d in range(1, degree + 1)], axis=1)


class DirectStrategy:
    """The direct strategy's fit and forecast (a mixin of ESNRegressor)."""

    def _check_state_delays(self, T):
        """The delays of ``state_delays`` (largest first), for training primers of T steps
        (T is only read by an int ``state_delays``)."""
        if isinstance(self.state_delays, Integral) and not isinstance(self.state_delays, bool):
            n = int(self.state_delays)
            return np.unique(np.arange(n) * T // n)[::-1].astype(np.intp)
        d = np.atleast_1d(np.asarray(self.state_delays))
        if (
            d.ndim != 1 or d.size == 0 or not np.issubdtype(d.dtype, np.integer)
            or d.min() < 0 or np.unique(d).size != d.size
        ):
            raise ValueError(
                f"state_delays must be distinct integers >= 0 (steps before the end of "
                f"the primer); got {self.state_delays!r}."
            )
        return np.sort(d)[::-1].astype(np.intp)

    def _check_primer_length(self, T, where):
        """Raise if primers of T steps are too short for the direct readout's reads."""
        k, d = self.n_readout_frames_, int(self.state_delays_[0])
        if T < k or T <= d:
            raise ValueError(
                f"The direct readout reads the last n_readout_frames={k} frames and the "
                f"state {d} steps before the end of each primer (state_delays); got "
                f"primers of {T} steps {where}: give longer primers or lower "
                "n_readout_frames / state_delays."
            )

    def _direct_start(self, P, L):
        """First and last step t at which a direct sample is cut from a sequence of L."""
        k = self.n_readout_frames
        H = self.horizon
        if P is None:
            # a list of delays is checked (and its largest read) before the start is known;
            # an int spreads over the steps before the first forecast
            spread = isinstance(self.state_delays, Integral) and not isinstance(
                self.state_delays, bool
            )
            d = 0 if spread else int(self._check_state_delays(None)[0])
            first = max(self.n_warmup, k, d + 1, 1)
        else:
            first = P
        self.state_delays_ = self._check_state_delays(first)
        self._check_primer_length(first, "in fit")
        if first + H > L:
            raise ValueError(
                f"The direct strategy learns from steps followed by horizon={H} steps; the "
                f"training sequences have {L} steps, {first} of which come before the first "
                "forecast (the primer, or n_warmup and n_readout_frames without y): give "
                "futures y of at least horizon steps, or longer sequences."
            )
        return first, L - H

    def _direct_features(self, x, U, t, plan):
        """Rows [1, x, last k frames, plan]; x (m, n_delays * N): the states read at t."""
        m = x.shape[0]
        k = self.n_readout_frames_
        C = U.shape[2]
        parts = [np.ones((m, 1)), x]
        if k:
            parts.append(U[:, t - k : t].reshape(m, k * C))
        if plan is not None and plan.size:
            parts.append(plan_features(plan, self.known_future_degree))
        return np.concatenate(parts, axis=1)

    def _direct_targets(self, U, t):
        outputs = self.output_channels_
        # a run of channels is a slice (a view), not a gather
        cols = (slice(int(outputs[0]), int(outputs[-1]) + 1)
                if outputs.size and np.array_equal(outputs, np.arange(outputs[0],
                                                                      outputs[-1] + 1))
                else outputs)
        fut = U[:, t : t + self.horizon, cols]
        if self.target == "delta":
            fut = fut - U[:, t - 1 : t, cols]
        else:
            fut = np.ascontiguousarray(fut)
        return fut.reshape(fut.shape[0], -1)

    def _fit_direct(self, U, P, rng, folds=None, keep_sums=False):
        n, L, C = U.shape
        H = self.horizon
        self.n_readout_frames_ = self.n_readout_frames
        first, last = self._direct_start(P, L)
        steps = np.arange(first, last + 1)
        self._check_readout_memory(n * steps.size, C, folds)
        # every fit keeps `cv` blocks (or the groups' folds): the held-out forecasts of
        # the interval calibration come from them, as alpha="auto"'s errors do
        n_rows = n * steps.size
        # without groups the blocks are contiguous runs of windows: those that share
        # samples with a held-out block (overlapping windows of one recording, or the
        # next horizon steps of one sequence) are purged from its training rows
        width = 0 if folds is not None else (H if steps.size > 1 else ridge.purge_width(U))
        held = ridge.HeldOutRows(n_rows, self.cv, folds, width, steps.size)
        if self._chooses_from_data() or self._chooses_readout_factors():
            held.warn(stacklevel=6)
        sums = held.block_sums()
        keep = conformal.calibration_rows(n_rows, H * self.n_outputs_)
        kept, rows_Z, rows_Y = [], [], []
        for s, Z, Y in self._direct_rows(U, first, last, rng):
            # the readout from the rows or from their Gram sums, whichever costs less
            # (the rows: up to about twice as many rows as features)
            if s == 0:
                from_rows = ridge_rows.use_rows(n_rows, Z.shape[1], Y.shape[1], self.cv)
            if from_rows:
                rows_Z.append(Z)
                rows_Y.append(Y)
                continue
            sums.add(Z, Y)
            r0 = s * steps.size
            mine = keep[(keep >= r0) & (keep < r0 + Z.shape[0])]
            kept.append(Z[mine - r0])
        n_features = Z.shape[1]
        row_fold = held.fold
        if from_rows:
            blocks = held.row_form(np.concatenate(rows_Z), np.concatenate(rows_Y))
            kept = keep
        else:
            blocks = held.folds_of(sums)
            kept = np.concatenate(kept)
        fold_kept = row_fold[keep]
        # the frames and the plan follow the bias and the states
        n_inputs = n_features - 1 - self.state_delays_.size * self.n_reservoir
        if isinstance(self.input_alpha_ratio, str):
            auto = isinstance(self.alpha, str) and n_inputs
            ratios = np.array(_INPUT_ALPHA_RATIOS if auto else (1.0,))
        else:
            ratios = np.array([float(self.input_alpha_ratio)])
        weights = np.ones((ratios.size, n_features))
        weights[:, n_features - n_inputs :] = ratios[:, None]
        groups = edges = None
        if self.alpha_per_step:
            edges = step_block_edges(H)
            n_out = self.n_outputs_
            groups = [np.arange(a * n_out, b * n_out)
                      for a, b in zip(edges[:-1], edges[1:], strict=True)]
        solve, choice = self._choose_ridge(
            blocks, "training windows", groups, penalty_weights=weights,
            zero_candidate=self.alpha_per_step and self.target == "delta",
        )
        readout = None if from_rows else solve(sum(b[0] for b in blocks),
                                               sum(b[1] for b in blocks))
        self.readout_, self.readout_basis_, self.horizon_basis_ = self._fit_factored_readout(
            blocks, solve, readout, "training windows", self.n_outputs_)
        rows = (keep // steps.size, steps[keep % steps.size])  # (sequence, forecast origin)
        self.calibration_ = (self._direct_calibration(U, rows, kept, blocks, fold_kept, solve)
                             if conformal.calibrating() else None)
        self.input_alpha_ratio_ = ratios[choice]
        if self.alpha_per_step:
            self.alpha_ = np.repeat(self.alpha_, np.diff(edges))
            # a step that repeats the last frame has no readout, so no penalty ratio
            self.input_alpha_ratio_ = np.where(
                np.isinf(self.alpha_), np.nan,
                np.repeat(self.input_alpha_ratio_, np.diff(edges)))
        else:
            self.input_alpha_ratio_ = float(self.input_alpha_ratio_)
        if not keep_sums:
            return None
        if from_rows:  # the rows themselves, on the targets' coordinates: smaller than sums
            return ridge.KeptRows(blocks.Z, self._targets_on_basis(blocks.Y, self.n_outputs_),
                                  row_fold)
        return self._direct_coordinates([b[:3] for b in blocks], U, first, last, row_fold)

    def _check_readout_memory(self, n_rows, C, folds):
        """Refuse, before any work, a readout whose arrays would not fit in memory.

        The estimate counts the readout's own arrays: from the rows (fewer rows than
        features) the rows and targets, their fitted values and the readout's
        coordinates; from the Gram sums, the sums of every held-out block (``D**2 + D
        K`` numbers each).
        """
        H = self.horizon
        K = H * self.n_outputs_
        D = (1 + self.state_delays_.size * self.n_reservoir + self.n_readout_frames_ * C
             + self.known_future_.size * min(H, _PLAN_POINTS) * self.known_future_degree)
        coords = K if self.horizon_rank is None else min(K, 32 * self.n_outputs_)
        n_blocks = self.cv if folds is None else int(folds.max()) + 1
        if ridge_rows.use_rows(n_rows, D, K, n_blocks):
            need = 8 * (n_rows * (D + 3 * K) + D * coords)
        else:
            need = 8 * ((n_blocks + 1) * (D * D + D * K) + 2 * _DIRECT_CHUNK)
        budget = _memory_budget()
        if need > budget:
            hint = (" The frames look like raw Tekscan taxels (1050 channels): put a "
                    "TekscanSectioner before the ESN (make_pipeline(TekscanSectioner(), "
                    "ESNRegressor(...))) to forecast the 39 section channels."
                    if C == 1050 else
                    " Forecast fewer channels or steps, or set horizon_rank (the targets' "
                    "coordinates on a few shapes over the steps).")
            raise ValueError(
                f"The direct readout of {n_rows} windows, {D} features and {K} target "
                f"values per window (horizon={H} x {self.n_outputs_} channels) needs about "
                f"{need / 2**30:.1f} GiB, more than the {budget / 2**30:.1f} GiB this fit "
                f"may use (half the machine's memory).{hint}"
            )

    def _direct_rows(self, U, first, last, rng):
        """``(s, Z, Y)``: the readout rows of the windows of sequences ``s, s + 1, ...``
        of U, cut at every step ``first .. last`` (sequence-major), in chunks."""
        n = U.shape[0]
        H = self.horizon
        steps = np.arange(first, last + 1)
        known = self.known_future_
        per_chunk = max(1, _DIRECT_CHUNK // (steps.size * H * max(1, self.n_outputs_)))
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        delays = self.state_delays_
        for s in range(0, n, per_chunk):
            Uc = U[s : s + per_chunk]
            if not self.noise and len(Uc) * steps.size <= _FEW_ROWS:
                # a few rows (a partial_fit call of one window): the states at the steps
                # the features read, by the Numba kernel (no noise to draw)
                ends = np.unique(steps[:, None] - delays[None, :])
                at = self._states_at(np.ascontiguousarray(Uc[:, :last]), ends)
                at = at.reshape(len(Uc), ends.size, -1)
                states = None
            elif steps.size == 1 and not delays[0]:
                states = reservoir.run_states_numpy(
                    Uc[:, :first], W, W_in, b, leak, noise=self.noise, rng=rng, last_only=True,
                    layers=self._layers())[:, None]
            else:
                states = reservoir.run_states_numpy(
                    Uc[:, :last], W, W_in, b, leak, noise=self.noise, rng=rng,
                    layers=self._layers())
            Z = []
            Y = []
            for t in steps:
                plan = Uc[:, t : t + H][:, :, known] if known.size else None
                if states is None:
                    x = at[:, np.searchsorted(ends, t - delays)].reshape(len(Uc), -1)
                elif states.shape[1] == 1:
                    x = states[:, 0]
                else:
                    x = states[:, t - 1 - self.state_delays_].reshape(len(Uc), -1)
                Z.append(self._direct_features(x, Uc, t, plan))
                Y.append(self._direct_targets(Uc, t))
            yield (s, np.stack(Z, axis=1).reshape(-1, Z[0].shape[1]),
                   np.stack(Y, axis=1).reshape(-1, Y[0].shape[1]))

    def _direct_coordinates(self, blocks, U, first, last, row_fold):
        """The fold sums of the first ``partial_fit`` call on the horizon basis just fitted
        (kept for the later calls, whose targets are projected on the same basis)."""
        if self.horizon_basis_ is None:
            return blocks
        phi = np.asarray(self.horizon_basis_, dtype=np.float64)
        C = self.n_outputs_
        steps = np.arange(first, last + 1)
        yty = [np.zeros(phi.shape[1] * C) for _ in blocks]
        for t_i, t in enumerate(steps):  # the targets again (no reservoir), projected
            Yc = self._targets_on_basis(self._direct_targets(U, t), C)
            fold = row_fold[np.arange(U.shape[0]) * steps.size + t_i]
            for k in np.unique(fold):
                yty[k] += np.einsum("ij,ij->j", Yc[fold == k], Yc[fold == k])
        return [(G_k, ridge.to_horizon_basis(Z_k, phi, C), y_k)
                for (G_k, Z_k, _), y_k in zip(blocks, yty, strict=True)]

    def _direct_partial_rows(self, U, P):
        """Check a later ``partial_fit`` call's sequences against the fitted reads; return
        the steps ``(first, last)`` of its windows."""
        L = U.shape[1]
        H = self.horizon
        if P is None:
            first = max(self.n_warmup, self.n_readout_frames_, int(self.state_delays_[0]) + 1, 1)
        else:
            first = P
            self._check_primer_length(P, "in partial_fit")
        if first + H > L:
            raise ValueError(
                f"The direct strategy learns from steps followed by horizon={H} steps; the "
                f"sequences given to partial_fit have {L} steps, {first} of which come "
                "before the first forecast: give futures y of horizon steps, or longer "
                "sequences."
            )
        return first, L - H

    def _partial_direct(self, U, steps, blocks_of_sequences, rng):
        """Add a later ``partial_fit`` call's windows (cut at the steps ``(first, last)``
        of :meth:`_direct_partial_rows`) to the kept sums, then solve.

        A call of few rows (at most ``D / 8``: one window has one) with the fitted ridge
        choice kept (no ``groups``, ``forgetting_factor=1``) and factors of a fixed
        size (no ``"auto"`` ranks) updates the ridge readout kept with its inverse Gram
        matrix (:class:`~sktactile.utils._ridge.RidgeUpdate`, the Woodbury identity:
        a fraction of a millisecond) instead of solving again; the first such call
        solves and keeps the inverse. A reduced rank (``readout_basis_``) is then
        reduced again from the updated readout (an eigendecomposition: tens of
        milliseconds; without one the call takes about a millisecond). Either way the
        readout is the solve on the sums with the call added (to round-off).
        """
        first, last = steps
        n_steps = last - first + 1
        online = self._online
        n_rows = U.shape[0] * n_steps
        small = (self.forgetting_factor == 1 and not online.rechoose
                 and n_rows <= self.readout_.shape[0] // 8)
        update = online.update if small else None
        row_blocks = np.repeat(blocks_of_sequences, n_steps)
        if update is not None:  # the rows into the kept sums one by one (buffered)
            for s, Z, Y in self._direct_rows(U, first, last, rng):
                Yc = self._targets_on_basis(Y, self.n_outputs_)
                for z, y, k in zip(Z, Yc, row_blocks[s * n_steps :], strict=False):
                    online.add_row(int(k), z, y, 1.0)  # drops online.update
                readout = update.add_rows(Z, Yc)
            online.update = update
            if self.readout_basis_ is None:
                self.readout_ = readout.astype(np.dtype(self.readout_dtype))
            else:  # the reduction to readout_rank_ made again on the updated readout
                self._set_online_readout(online.sums(), None, readout, self.n_outputs_)
            return
        sums = ridge.BlockSums(n_rows, 1, row_blocks)
        for _, Z, Y in self._direct_rows(U, first, last, rng):
            sums.add(Z, self._targets_on_basis(Y, self.n_outputs_))
        online.add_call(sums.by_block(), self.forgetting_factor)  # drops online.update
        readout, choice = self._solve_direct_online()
        if (small and not self._chooses_readout_factors()
                and choice.groups == [None] and np.isfinite(choice.alphas[0])):
            blocks = online.sums()
            online.update = ridge.RidgeUpdate(sum(b[0] for b in blocks), readout,
                                              choice.alphas[0], choice.weights[0])

    def _solve_direct_online(self):
        """The readout from the kept sums (``partial_fit``, the stream's learning): the
        ridge choice of ``fit`` on them; with a horizon basis (kept from the first call)
        in its coordinates, the reduction to ``readout_rank_`` made again there. Returns
        the ridge readout before its reduction (float64) and the choice (a
        ``_RidgeChoice``)."""
        blocks = self._online.sums()
        G = sum(b[0] for b in blocks)
        ZtY = sum(b[1] for b in blocks)
        D = G.shape[0]
        n_inputs = D - 1 - self.state_delays_.size * self.n_reservoir
        if isinstance(self.input_alpha_ratio, str):  # as fit chooses it
            auto = isinstance(self.alpha, str) and n_inputs
            ratios = np.array(_INPUT_ALPHA_RATIOS if auto else (1.0,))
        else:
            ratios = np.array([float(self.input_alpha_ratio)])
        weights = np.ones((ratios.size, D))
        weights[:, D - n_inputs :] = ratios[:, None]
        groups = edges = None
        if self.alpha_per_step:
            edges = step_block_edges(self.horizon)
            n_out = self.n_outputs_
            groups = [np.arange(a * n_out, b * n_out)
                      for a, b in zip(edges[:-1], edges[1:], strict=True)]
        if isinstance(self.alpha, str) and not self._online.rechoose:
            solve, choice = self._kept_direct_choice(D, n_inputs, groups, edges), None
        else:
            solve, choice = self._choose_ridge(
                blocks, "training windows", groups, penalty_weights=weights,
                zero_candidate=self.alpha_per_step and self.target == "delta")
        readout = solve(G, ZtY)
        self._set_online_readout(blocks, solve, readout, self.n_outputs_)
        if choice is not None:  # chosen again: the alpha and the penalty ratio
            ratio = ratios[choice]
            if self.alpha_per_step:
                self.alpha_ = np.repeat(self.alpha_, np.diff(edges))
                self.input_alpha_ratio_ = np.where(np.isinf(self.alpha_), np.nan,
                                                   np.repeat(ratio, np.diff(edges)))
            else:
                self.input_alpha_ratio_ = float(ratio)
        return readout, solve.__self__

    def _kept_direct_choice(self, D, n_inputs, groups, edges):
        """The fitted ridge choice (``alpha_``, ``input_alpha_ratio_``, per block of
        steps with ``alpha_per_step``), to solve a later call's readout with."""
        def weights(ratio):
            w = np.ones(D)
            w[D - n_inputs :] = 1.0 if np.isnan(ratio) else ratio
            return w

        if groups is None:
            return _RidgeChoice([None], [float(self.alpha_)],
                                [weights(float(self.input_alpha_ratio_))]).solve
        starts = edges[:-1]
        alphas = np.asarray(self.alpha_, dtype=float)[starts]
        ratios = np.asarray(self.input_alpha_ratio_, dtype=float)[starts]
        return _RidgeChoice(groups, list(alphas), [weights(r) for r in ratios]).solve

    def _direct_calibration(self, U, rows, Z, blocks, fold, solve):
        """Interval calibration from held-out forecasts of the kept training windows.

        Window ``j`` (sequence ``rows[0][j]``, forecast from step ``rows[1][j]``, features
        ``Z[j]``) is forecast by the readout of the blocks other than its own
        (``fold[j]``; :meth:`_held_out_readouts`). None with a single block.
        """
        if (blocks.n_blocks if isinstance(blocks, ridge_rows.RowForm) else len(blocks)) < 2:
            return None
        H, C = self.horizon, self.n_outputs_
        outputs = self.output_channels_
        residuals = self._held_out_readouts(Z, fold, blocks, solve, C).reshape(-1, H, C)
        if isinstance(blocks, ridge_rows.RowForm):  # the rows' targets are the truth
            truth = blocks.Y[Z].reshape(-1, H, C)
        else:
            seq, origin = rows
            steps = origin[:, None] + np.arange(H)
            truth = U[seq[:, None, None], steps[:, :, None], outputs]  # one gather
            if self.target == "delta":
                truth -= U[seq, origin - 1][:, None, outputs]
        np.subtract(truth, residuals, out=residuals)  # in place: the errors
        residuals *= self.scale_[outputs]
        return conformal.ConformalCalibration.from_residuals(residuals)

    def _forecast_direct(self, X3, plan):
        """Standardised-to-units forecast of the direct readout after each primer of X3."""
        outputs = self.output_channels_
        T = X3.shape[1]
        self._check_primer_length(T, "in predict")
        U = self._standardize(X3)
        x = self._states_at(U, T - self.state_delays_)
        Z = self._direct_features(x, U, T, plan)
        out = self._apply_readout(Z).reshape(U.shape[0], self.horizon, outputs.size)
        if self.target == "delta":
            out += U[:, -1:, outputs]
        # in place: the forecast is written once (374 MB for 4000 windows of 300 x 39)
        out *= self.scale_[outputs]
        out += self.center_[outputs]
        return out


class DirectStream(ESNStream):
    """The stream of the direct strategy: the readout of the features after each frame."""

    def __init__(self, estimator, horizon, intervals=None, learning_period=None, n_warmup=0):
        super().__init__(estimator, horizon, intervals, learning_period)
        # a window is learnt when its primer holds what the readout reads (and after the
        # stream's washout, n_warmup)
        self._n_learn_after = max(int(n_warmup), int(self._delays[0]), self._k - 1)
        self._set_readout()

    def reset(self):
        """Forget every frame: zero state (what the stream learnt stays)."""
        super().reset()
        # the learning stream's windows waiting for their future: (origin, features,
        # last frame), oldest first; a window's future is the `horizon` frames after it
        self._waiting = collections.deque()
        # the last `horizon` frames of the outputs, twice over (a contiguous read of them)
        H = self._est.horizon
        self._future = np.zeros((2 * H, self._est.n_outputs_))
        return self

    def _solve_learnt(self):
        self._est._solve_direct_online()

    def _set_readout(self):
        estimator, horizon = self._est, self.horizon
        # the readout's columns of the first `horizon` steps only (they are step-major)
        n_cols = horizon * estimator.n_outputs_
        left = estimator.readout_
        basis = getattr(estimator, "readout_basis_", None)
        phi = getattr(estimator, "horizon_basis_", None)
        self._phi = None if phi is None else np.ascontiguousarray(phi[:horizon])
        if phi is not None:  # the steps come from the shapes: every coordinate is needed
            self._left, self._basis = left, basis
        elif basis is None:
            self._left, self._basis = np.ascontiguousarray(left[:, :n_cols]), None
        else:
            self._left, self._basis = left, np.ascontiguousarray(basis[:, :n_cols])
        self._degree = estimator.known_future_degree
        self._delta = estimator.target == "delta"

    def _plan_steps(self):
        return self._est.horizon

    def _forecast(self, u, plan_std):
        x = self._x if self._past.shape[0] == 1 else self._past[-1 - self._delays].ravel()
        parts = [np.ones(1), x]
        if self._k:
            parts.append(self._frames[-self._k :].ravel())
        if plan_std is not None:
            parts.append(plan_features(plan_std[None], self._degree)[0])
        z = np.concatenate(parts)
        if self.learning_period is not None:
            self._learn(z, u)
        out = z.astype(self._left.dtype, copy=False) @ self._left
        if self._basis is not None:
            out = out @ self._basis
        outputs = self._outputs
        if self._phi is not None:
            out = self._phi @ out.reshape(-1, outputs.size)
        out = out.reshape(self.horizon, outputs.size).astype(np.float64, copy=False)
        if self._delta:
            out = out + u[outputs]
        return out * self._scale[outputs] + self._center[outputs]

    def _learn(self, z, u):
        """Feed the readout the window whose future the frame ``u`` completes; keep the
        features ``z`` of this frame's window; solve every ``learning_period`` windows."""
        est = self._est
        H = est.horizon
        outputs = self._outputs
        i = self.n_seen % H
        self._future[i] = self._future[i + H] = u[outputs]
        if self._waiting and self.n_seen - self._waiting[0][0] == H:
            _, z_old, last = self._waiting.popleft()
            y = self._future[i + 1 : i + 1 + H]  # the H frames after that window, in order
            if est.target == "delta":
                y = y - last
            self._learn_row(z_old, est._targets_on_basis(y.reshape(1, -1), est.n_outputs_)[0])
        if self.n_seen > self._n_learn_after:
            self._waiting.append((self.n_seen, z, u[outputs].copy()))
