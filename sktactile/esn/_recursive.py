"""The recursive strategy of ESNRegressor (the paper's): one-step readout, open-loop rollout.

The readout maps ``[1, x(t), u(t)]`` to the next frame (or its change), is fitted on
teacher-forced states, and is rolled out by feeding each prediction back as the next
input. :class:`RecursiveStrategy` holds the teacher-forced rows (shared with sequence
regression), the fit with its alpha chosen by the open-loop error, the rollout (with the
blending of known futures and of :class:`~sktactile.fusion.WeightedFusion`'s audio
forecasts) and the divergence guard; :class:`RecursiveStream` the real-time rollout.
"""

import warnings

import numpy as np

from sktactile.esn import _reservoir as reservoir
from sktactile.esn._stream import ESNStream
from sktactile.exceptions import ForecastDivergenceWarning
from sktactile.utils import _conformal as conformal
from sktactile.utils import _ridge as ridge

# A forecast farther than this many training standard deviations from the training mean
# is reported as diverged (ForecastDivergenceWarning).
_DIVERGENCE_STD = 10.0
# Held-out windows rolled out for the interval calibration, at most.
_MAX_ROLLOUTS = 1024


def peak(a):
    """Largest absolute value of each row (window) of ``a``: shape ``a.shape[:1]``."""
    flat = a.reshape(a.shape[0], -1)
    return np.maximum(flat.max(axis=1), -flat.min(axis=1))


def reach(primers, targets=None, weights=None):
    """How far each standardised primer (n, ...) went, or the blend (n, n_blend, C)
    pulls its forecast where ``weights`` (n_blend, C) are not 0: the divergence guard's
    reference (a forecast pulled far by its blend is no unstable loop)."""
    out = peak(primers)
    if targets is not None:
        out = np.maximum(out, peak(targets * (weights > 0)))
    return out


class RecursiveStrategy:
    """The recursive strategy's fit, rollout and divergence guard (a mixin of ESNRegressor)."""

    def _teacher_forced_rows(self, U, targets, rng, sums):
        """Add the rows ``[1, x(t), u(t)] -> target(t)`` of every sequence to ``sums``."""
        n, T, C = U.shape
        N = self.n_reservoir
        w = self.n_warmup
        if w >= T:
            raise ValueError(
                f"n_warmup={self.n_warmup} must be smaller than the number of training steps "
                f"of each sequence, which is {T} (n_samples = {T}); lower n_warmup or give "
                "longer sequences."
            )
        K = targets.shape[2]
        D = 1 + N + (C if self.skip_connections else 0)
        per_chunk = max(1, reservoir._CHUNK_ROWS // T)
        for start in range(0, n, per_chunk):
            Uc = U[start : start + per_chunk]
            states = reservoir.run_states_numpy(
                Uc, self.W_, self.W_in_, self.bias_, self.leak_rates_,
                noise=self.noise, rng=rng, layers=self._layers(),
            )
            m = Uc.shape[0] * (T - w)
            Z = np.empty((m, D))
            Z[:, 0] = 1.0
            Z[:, 1 : 1 + N] = states[:, w:].reshape(m, N)
            if self.skip_connections:
                Z[:, 1 + N :] = Uc[:, w:].reshape(m, C)
            sums.add(Z, targets[start : start + per_chunk, w:].reshape(m, K))

    def _fit_recursive(self, U, P, rng, folds=None, keep_sums=False):
        n, L, C = U.shape
        inputs, nxt = U[:, :-1], U[:, 1:]
        targets = nxt - inputs if self.target == "delta" else nxt
        rows_per_sequence = max(L - 1 - self.n_warmup, 0)
        if isinstance(self.alpha, str) and P is not None and n >= 2:
            # held-out error of the open-loop forecast: blocks of whole sequences; without
            # groups, contiguous blocks whose overlapping neighbours (windows of one
            # recording) are purged from each block's training sums (purged folds
            # (G_k, ZtY_k, yty_k, G_purged, ZtY_purged), from the sums of the sub-blocks)
            held = ridge.HeldOutRows(n, self.cv, folds,
                                     0 if folds is not None else ridge.purge_width(U))
            held.warn(errors="held-out open-loop errors", stacklevel=6)
            members = [np.flatnonzero(held.fold == k) for k in range(held.n_blocks)]
            labels = held.labels
            if labels is not None:
                sub_blocks = {j: self._sequence_sums(inputs[labels == j],
                                                     targets[labels == j], rng,
                                                     rows_per_sequence)
                              for j in np.unique(labels).tolist()}
                fold_sums = ridge.purged_folds(sub_blocks)
            else:
                fold_sums = [self._sequence_sums(inputs[rows], targets[rows], rng,
                                                 rows_per_sequence) for rows in members]
            seq_fold = held.fold
            readout = self._recursive_alpha_by_forecast(
                U, P, list(zip(members, fold_sums, strict=True)))
            blocks = fold_sums
            row_fold = np.repeat(seq_fold, rows_per_sequence)
        else:
            if P is not None and n >= 2 and folds is None:
                # the calibration's held-out forecasts need whole sequences in each block
                edges = ridge.BlockSums(n, self.cv).edges
                folds = np.repeat(np.arange(edges.size - 1), np.diff(edges))
            sums = self._block_sums(n, rows_per_sequence, folds, n_blocks=self.cv)
            self._teacher_forced_rows(inputs, targets, rng, sums)
            blocks = sums.sums()
            readout = self._solve_readout(blocks, "training steps")
            row_fold = sums.fold_of(np.arange(n * rows_per_sequence))
        self.readout_ = self._with_identity(readout)
        self.calibration_ = (self._recursive_calibration(U, P, blocks, row_fold)
                             if conformal.calibrating() else None)
        self._check_closed_loop(U, P)
        return [b[:3] for b in blocks] if keep_sums else None

    def _sequence_sums(self, inputs, targets, rng, rows_per_sequence):
        """(G, ZtY, yty) of the teacher-forced rows of some sequences."""
        part = ridge.BlockSums(len(inputs) * rows_per_sequence, 1)
        self._teacher_forced_rows(inputs, targets, rng, part)
        return part.sums()[0]

    def _teacher_forced_sums(self, U, blocks_of_sequences, rng):
        """``{block: sums}`` of the teacher-forced rows of the sequences of U, each
        sequence's rows in its block (a later ``partial_fit`` call)."""
        n, L, _ = U.shape
        inputs, nxt = U[:, :-1], U[:, 1:]
        targets = nxt - inputs if self.target == "delta" else nxt
        rows = max(L - 1 - self.n_warmup, 0)
        sums = ridge.BlockSums(n * rows, 1, np.repeat(blocks_of_sequences, rows))
        self._teacher_forced_rows(inputs, targets, rng, sums)
        return sums.by_block()

    def _solve_recursive_online(self):
        """The readout from the kept sums. The open-loop choice of ``alpha="auto"`` reads
        the training forecasts, which the sums do not hold: the first call's ``alpha_``
        is kept."""
        blocks = self._online.sums()
        online = self._online
        if online.fixed_alpha or not online.rechoose or not isinstance(self.alpha, str):
            readout = ridge.ridge_solve(sum(b[0] for b in blocks),
                                        sum(b[1] for b in blocks), self.alpha_)
        else:
            readout = self._solve_readout(blocks, "training steps")
        self.readout_ = self._with_identity(readout)

    def _recursive_calibration(self, U, P, blocks, row_fold):
        """Interval calibration from open-loop forecasts of held-out training windows.

        Each block's readout is solved on the other blocks' sums (a purged fold: without
        those of its overlapping neighbours; with the fitted ``alpha_``) and rolled out
        from the primers of its own windows, the plan of the
        ``known_future`` channels fed as in :meth:`predict`. The windows: each training
        primer with its future (``fit(X, y)``); without futures, origins in the
        sequences whose ``horizon`` following rows all lie in one block (evenly spaced,
        a bounded number). None where there are fewer than two blocks or no such window.
        """
        n, L, C = U.shape
        H, w = self.horizon, self.n_warmup
        rps = max(L - 1 - w, 0)
        if len(blocks) < 2 or not rps:
            return None
        outputs, known = self.output_channels_, self.known_future_
        if P is not None:
            if L - P < H:
                return None
            seq, origin = np.arange(n), np.full(n, P)
        else:
            # origin t reads the rows of the states after steps t-1 .. t+H-2
            t = np.arange(w + 1, L - H + 1)
            if not t.size:
                return None
            seq = np.repeat(np.arange(n), t.size)
            origin = np.tile(t, n)
            first = seq * rps + origin - 1 - w
            same = row_fold[first] == row_fold[first + H - 1]
            seq, origin = seq[same], origin[same]
        pick = conformal.calibration_rows(seq.size, H * outputs.size)
        pick = pick[:: max(1, -(-pick.size // _MAX_ROLLOUTS))]
        seq, origin = seq[pick], origin[pick]
        if not seq.size:
            return None
        fold = row_fold[seq * rps + origin - 1 - w]
        # primed states (noise-free, as in predict): one pass over each sequence
        N = self.n_reservoir
        x = np.empty((seq.size, N))
        for i in np.unique(seq):
            mine = np.flatnonzero(seq == i)
            order = mine[np.argsort(origin[mine], kind="stable")]
            ends = origin[order]
            x[order] = self._states_at(np.ascontiguousarray(U[i : i + 1]), ends).reshape(-1, N)
        steps = origin[:, None] + np.arange(H)
        future = U[seq[:, None], steps]
        plan = future[:, :, known] if known.size else None
        G_all = sum(b[0] for b in blocks)
        Z_all = sum(b[1] for b in blocks)
        alpha = float(np.max(self.alpha_))
        residuals = np.empty((seq.size, H, outputs.size))
        for k, block in enumerate(blocks):
            held = np.flatnonzero(fold == k)
            if not held.size:
                continue
            readout = self._with_identity(
                ridge.ridge_solve(*ridge.training_sums(G_all, Z_all, block), alpha))
            targets, weights = self._plan_blend(None if plan is None else plan[held], H)
            with np.errstate(over="ignore", invalid="ignore"):
                pred = self._rollout_from(x[held], U[seq[held], origin[held] - 1], H, readout,
                                          targets, weights)
            residuals[held] = future[held][:, :, outputs] - pred[:, :, outputs]
        residuals = np.where(np.isfinite(residuals), residuals, 1e20)  # a diverged rollout
        return conformal.ConformalCalibration.from_residuals(residuals * self.scale_[outputs])

    def _with_identity(self, readout):
        """Add the last frame to a delta readout (rows for the inputs are made if needed)."""
        if self.target != "delta":
            return readout
        N = self.n_reservoir
        C = self.n_features_in_
        if readout.shape[0] == 1 + N:
            readout = np.vstack([readout, np.zeros((C, readout.shape[1]))])
        readout = readout.copy()
        readout[1 + N :] += np.eye(C)
        return readout

    def _recursive_alpha_by_forecast(self, U, P, seq_blocks):
        """Choose alpha by the open-loop error on held-out blocks of whole sequences
        (``(rows, fold)`` pairs: each fitted without its block and, for a purged fold,
        without the neighbours that overlap it)."""
        grid = self._alpha_grid()
        if len(seq_blocks) < 2:
            raise ValueError(
                'alpha="auto" holds out blocks of training sequences to choose the ridge '
                f"strength, but there is only {len(seq_blocks)}; give more sequences or set "
                "alpha to a number."
            )
        G_all = sum(b[1][0] for b in seq_blocks)
        Z_all = sum(b[1][1] for b in seq_blocks)
        H = min(self.horizon, U.shape[1] - P)
        outputs = self.output_channels_
        errors = np.zeros(grid.size)
        for rows, block in seq_blocks:
            G_train, Z_train = ridge.training_sums(G_all, Z_all, block)
            primer, truth = U[rows, :P], U[rows, P : P + H][:, :, outputs]
            plan = U[rows, P : P + H][:, :, self.known_future_]
            for i, a in enumerate(grid):
                readout = self._with_identity(ridge.ridge_solve(G_train, Z_train, a))
                with np.errstate(over="ignore", invalid="ignore"):
                    pred = self._rollout(primer, H, readout, plan)[:, :, outputs]
                    err = float(np.sum((pred - truth) ** 2))
                errors[i] += err if np.isfinite(err) else np.inf
        best = int(np.argmin(errors))
        self.alpha_ = float(grid[best])
        self.alpha_errors_ = errors
        return ridge.ridge_solve(G_all, Z_all, self.alpha_)

    def _check_closed_loop(self, U, P):
        """Warn at fit when the rollout from training primers diverges."""
        m = min(U.shape[0], reservoir._NUMBA_MAX_BATCH)
        start = P if P is not None else max(1, U.shape[1] // 2)
        plan = None
        if self.known_future_.size:
            H = min(self.horizon, U.shape[1] - start)
            plan = U[:m, start : start + H][:, :, self.known_future_]
        else:
            H = self.horizon
        if H < 1:
            return
        with np.errstate(over="ignore", invalid="ignore"):
            pred = self._rollout(U[:m, :start], H, self.readout_, plan)
        self._warn_if_diverged(pred, "on its training primers", peak(U[:m, :start]))

    def _plan_blend(self, plan, horizon):
        """Blend targets and weights that feed the plan of the known channels (or None)."""
        if plan is None or not plan.shape[-1]:
            return None, None
        n, C = plan.shape[0], self.n_features_in_
        targets = np.zeros((n, horizon, C))
        targets[:, :, self.known_future_] = plan[:, :horizon]
        weights = np.zeros((horizon, C))
        weights[:, self.known_future_] = 1.0
        return targets, weights

    def _rollout(self, U, horizon, readout=None, plan=None, *, targets=None, weights=None):
        """Standardised recursive forecast (n, horizon, C) after each standardised primer.

        The ESN family's one open-loop rollout: the readout of a step ``h`` below
        ``targets.shape[1]`` is pulled to ``targets[:, h]`` by ``weights[h]`` (per channel,
        in ``[0, 1]``) before it is fed back (see
        :func:`~sktactile.esn._reservoir.rollout_numpy`); the plan of the
        ``known_future`` channels is fed so (weight 1), and
        :class:`~sktactile.fusion.WeightedFusion` blends its audio forecasts so.
        """
        readout = self._readout_2d() if readout is None else readout
        if targets is None:
            targets, weights = self._plan_blend(plan, horizon)
        x = self._final_states(np.ascontiguousarray(U))
        return self._rollout_from(x, U[:, -1], horizon, readout, targets, weights)

    def _rollout_from(self, x, u, horizon, readout=None, targets=None, weights=None):
        """The rollout of :meth:`_rollout` from primed states ``x`` after inputs ``u``."""
        W, W_in, leak = self.W_, self.W_in_, self.leak_rates_
        readout = self._readout_2d() if readout is None else readout
        F, f = reservoir.closed_loop_matrix(W, W_in, self.bias_, readout)
        n, C = u.shape
        out = np.empty((n, horizon, C))
        if targets is None:
            targets = np.empty((n, 0, C))
            weights = np.empty((0, C))
        kernels = reservoir.blend_kernels()
        if kernels is not None and n <= reservoir._NUMBA_MAX_BATCH:
            for i in range(n):
                kernels["blend_rollout"](x[i], np.ascontiguousarray(u[i]), F, f, leak, W_in,
                                         np.ascontiguousarray(targets[i]), weights, out[i])
            return out
        for s in range(0, n, reservoir._BATCH):
            sl = slice(s, s + reservoir._BATCH)
            reservoir.rollout_numpy(x[sl], u[sl], F, f, leak, horizon, out=out[sl],
                                    targets=targets[sl], weights=weights, W_in=W_in)
        return out

    def _warn_if_diverged(self, pred_std, where, primer_peak):
        """Warn when a standardised forecast went far out: more than 10 training std from
        the training mean, and more than twice as far as its own primer went.

        ``primer_peak`` (n_windows,): how far each primer went (see :func:`peak`), so that
        a primer measured far from the training data (a re-grasp, a heavier load) is not
        taken for divergence when its forecast stays there. Reductions per window, a small
        cost next to the rollout; NaN warns.
        """
        if not pred_std.size:
            return
        far = peak(pred_std.reshape(primer_peak.size, -1))
        limit = np.maximum(_DIVERGENCE_STD, 2.0 * primer_peak)
        bad = ~(far <= limit)
        if bad.any():
            worst = float(np.max(far[bad]))
            warnings.warn(
                f"The recursive forecast {where} reaches {worst:.3g} training standard "
                f"deviations from the training mean (more than {_DIVERGENCE_STD:g}, and more "
                "than twice as far as its primer): the closed loop is unstable. Use "
                "alpha='auto' or a larger alpha, a smaller "
                "spectral_radius or input_scaling, target='delta', or strategy='direct' "
                "(no feedback loop).",
                ForecastDivergenceWarning,
                stacklevel=3,
            )

    def _forecast_recursive(self, X3, plan):
        """The rollout of ``horizon`` steps after each primer of X3, in the input's units."""
        H = self.horizon
        outputs = self.output_channels_
        if plan is None and X3.shape[0] > reservoir._NUMBA_MAX_BATCH:
            return self._forecast_large_batch(X3, H)
        U = self._standardize(X3)
        pred = self._rollout(U, H, self.readout_, plan)
        self._warn_if_diverged(pred, "in predict", peak(U))
        out = pred[:, :, outputs]
        return out * self.scale_[outputs] + self.center_[outputs]

    def _forecast_large_batch(self, X3, horizon):
        # The standardisation is folded into the input weights, so the primers are read
        # once; the rollout writes standardised forecasts (checked for divergence), mapped
        # to the input's units in place.
        W, W_in, b, leak = self.W_, self.W_in_, self.bias_, self.leak_rates_
        F, f = reservoir.closed_loop_matrix(W, W_in, b, self.readout_)
        n, _, C = X3.shape
        out = np.empty((n, horizon, C))
        W_in_raw = W_in / self.scale_
        b_raw = b - W_in_raw @ self.center_
        for s in range(0, n, reservoir._BATCH):
            Xc = X3[s : s + reservoir._BATCH]
            x = reservoir.run_states_numpy(Xc, W, W_in_raw, b_raw, leak, last_only=True)
            u = (Xc[:, -1] - self.center_) / self.scale_
            reservoir.rollout_numpy(x, u, F, f, leak, horizon, out=out[s : s + reservoir._BATCH])
        # how far each primer went, from its per-channel extremes (no standardised copy)
        hi = (X3.max(axis=1) - self.center_) / self.scale_
        lo = (X3.min(axis=1) - self.center_) / self.scale_
        self._warn_if_diverged(out, "in predict", np.maximum(hi.max(axis=1), -lo.min(axis=1)))
        out *= self.scale_
        out += self.center_
        return out


class RecursiveStream(ESNStream):
    """The stream of the recursive strategy: the open-loop rollout after each frame."""

    def __init__(self, estimator, horizon, intervals=None, learning_period=None, n_warmup=0):
        super().__init__(estimator, horizon, intervals, learning_period)
        # a frame's row is learnt after the estimator's washout (and the stream's)
        self._n_learn_after = max(int(estimator.n_warmup), int(n_warmup))
        self._set_readout()

    def _solve_learnt(self):
        self._est._solve_recursive_online()

    def _set_readout(self):
        self._F, self._f = reservoir.closed_loop_matrix(
            self._W, self._W_in, self._b, self._est._readout_2d()
        )

    def _advance(self, frame):
        if self.learning_period is None or not self.n_seen:
            return super()._advance(frame)
        # the teacher-forced row of the last frame: its state and itself -> this frame
        x, last, t = self._x.copy(), self._frames[-1].copy(), self.n_seen - 1
        u = super()._advance(frame)
        if t >= self._n_learn_after:
            est = self._est
            z = np.concatenate([[1.0], x, last] if est.skip_connections else [[1.0], x])
            self._learn_row(z, u - last if est.target == "delta" else u)
        return u

    def _rollout(self, u, targets=None, weights=None):
        """Standardised recursive forecast (horizon, C) from the current state.

        ``targets`` (n_blend, C) and ``weights`` (n_blend, C) blend the first steps as in
        :meth:`ESNRegressor._rollout` (used by the plan and by
        :class:`~sktactile.fusion.FusionStream`).
        """
        C = self._n_features
        out = np.empty((self.horizon, C))
        if targets is None:
            self._kernels["rollout"](self._x, u, self._F, self._f, self._leak, out)
        else:
            reservoir.blend_kernels()["blend_rollout"](
                self._x, u, self._F, self._f, self._leak, self._W_in, targets, weights, out
            )
        self._est._warn_if_diverged(
            out, "in stream", reach(u[None], None if targets is None else targets[None],
                                    weights))
        return out

    def _check_stream_blend(self, blend, blend_weights, plan_std):
        if plan_std is not None:
            raise ValueError("blend and a known_future plan cannot be given together.")
        if blend is None or blend_weights is None:
            raise ValueError("blend and blend_weights go together: give both or neither.")
        targets, weights = self._est._check_blend(blend, blend_weights, 1, self._n_features,
                                                  was_2d=True)
        if targets.shape[1] > self.horizon:
            raise ValueError(
                f"blend has {targets.shape[1]} steps, more than the stream's "
                f"horizon={self.horizon}."
            )
        return targets[0], weights

    def _forecast_blended(self, u, targets, weights):
        outputs = self._outputs
        out = self._rollout(u, targets, weights)[:, outputs]
        return out * self._scale[outputs] + self._center[outputs]

    def _forecast(self, u, plan_std):
        targets = weights = None
        if plan_std is not None:
            blend_targets, weights = self._est._plan_blend(plan_std[None], self.horizon)
            targets = blend_targets[0]
        outputs = self._outputs
        out = self._rollout(u, targets, weights)[:, outputs]
        return out * self._scale[outputs] + self._center[outputs]
