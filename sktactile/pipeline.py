"""Pipelines whose fitted form streams: scikit-learn's ``Pipeline``, one method more.

:class:`Pipeline` is a subclass of :class:`sklearn.pipeline.Pipeline` (as
imbalanced-learn has its own) that offers, when its last step does, the forecaster's
``predict_interval`` and ``stream()``: the stream runs each frame through every step's
one-frame form (their ``stream()``: :meth:`TekscanSectioner.stream
<sktactile.preprocessing.TekscanSectioner.stream>`, :meth:`Differencer.stream
<sktactile.preprocessing.Differencer.stream>`, :meth:`MelSpectrogram.stream
<sktactile.preprocessing.MelSpectrogram.stream>`) and then through the forecaster's
stream, so a model fitted on raw taxels forecasts from raw taxels in real time, and
``MelSpectrogram -> AudioESNForecaster`` forecasts from the audio samples as they come.
Every other method is scikit-learn's.
"""

from sklearn.pipeline import Pipeline as _Pipeline
from sklearn.pipeline import _name_estimators
from sklearn.utils.metaestimators import available_if
from sklearn.utils.validation import check_is_fitted

from sktactile.utils._persistence import VersionedStateMixin

__all__ = ["Pipeline", "PipelineStream", "make_pipeline"]


def _final_estimator_has(attr):
    """Whether the final step has ``attr`` (its own ``AttributeError`` if not)."""

    def check(self):
        getattr(self._final_estimator, attr)
        return True

    return check


class Pipeline(VersionedStateMixin, _Pipeline):
    """A scikit-learn pipeline that also streams and gives intervals, as its forecaster.

    The same as :class:`sklearn.pipeline.Pipeline` (every parameter and method, cloning,
    searches, metadata routing), with two methods delegated to the last step when it has
    them, as scikit-learn's pipeline delegates ``predict_proba``:

    - ``predict_interval(X, coverage)``: the transformers' ``transform``, then the
      forecaster's intervals;
    - ``stream(**params)``: a :class:`PipelineStream` that passes each frame through the
      one-frame form of every transformer (its ``stream()``) and then the forecaster's
      stream. A step without a one-frame form is refused here, with its name.

    Read more in the :ref:`User Guide <realtime>`.

    Parameters
    ----------
    steps : list of tuples
        ``(name, estimator)`` pairs, as in :class:`sklearn.pipeline.Pipeline`.
    transform_input : list of str, default=None
        As in :class:`sklearn.pipeline.Pipeline`.
    memory : str or object with the joblib.Memory interface, default=None
        As in :class:`sklearn.pipeline.Pipeline`.
    verbose : bool, default=False
        As in :class:`sklearn.pipeline.Pipeline`.

    Attributes
    ----------
    named_steps : Bunch
        The steps by name.
    n_features_in_ : int
        Number of input features of the first step.

    See Also
    --------
    make_pipeline : Build one, naming the steps after their classes.
    sklearn.pipeline.Pipeline : The parent class.

    Examples
    --------
    >>> import numpy as np
    >>> from sktactile.esn import ESNRegressor
    >>> from sktactile.pipeline import make_pipeline
    >>> from sktactile.preprocessing import Differencer
    >>> rng = np.random.RandomState(0)
    >>> X, y = rng.normal(size=(20, 30, 2)), rng.normal(size=(20, 5, 2))
    >>> model = make_pipeline(Differencer(), ESNRegressor(20, horizon=5, random_state=0))
    >>> model = model.fit(X, y)
    >>> stream = model.stream()
    >>> for frame in X[0]:
    ...     forecast = stream.update(frame)
    >>> bool(np.allclose(forecast, model.predict(X[:1])[0]))
    True
    """

    @available_if(_final_estimator_has("predict_interval"))
    def predict_interval(self, X, coverage=0.9):
        """Transform ``X`` through the steps, then the forecaster's ``predict_interval``.

        Parameters
        ----------
        X : array-like
            Input of the first step.
        coverage : float, default=0.9
            Coverage of the intervals, as the forecaster takes it.

        Returns
        -------
        intervals : ndarray
            The forecaster's intervals (its ``predict_interval``).
        """
        check_is_fitted(self)
        Xt = X
        for _, _, transformer in self._iter(with_final=False):
            Xt = transformer.transform(Xt)
        return self.steps[-1][1].predict_interval(Xt, coverage=coverage)

    @available_if(_final_estimator_has("stream"))
    def stream(self, **params):
        """A real-time driver through every step: ``update(frame)`` -> forecast.

        Parameters
        ----------
        **params : dict
            Parameters of the forecaster's ``stream()`` (e.g. ``coverage``,
            ``adaptation_rate``, ``horizon`` for :meth:`ESNRegressor.stream
            <sktactile.esn.ESNRegressor.stream>`).

        Returns
        -------
        stream : PipelineStream
            Each frame goes through the one-frame form of every transformer, then
            the forecaster's stream.
        """
        check_is_fitted(self)
        transforms = []
        for _, name, transformer in self._iter(with_final=False):
            if not callable(getattr(transformer, "stream", None)):
                raise ValueError(
                    f"Step {name!r} ({type(transformer).__name__}) has no one-frame form (a "
                    "stream() method), so the pipeline cannot stream; steps that can: "
                    "TekscanSectioner, Differencer, MelSpectrogram. Transform the frames "
                    "yourself and use the last step's stream(), or drop the step."
                )
            transforms.append((name, transformer.stream()))
        return PipelineStream(transforms, self.steps[-1][1].stream(**params))


class PipelineStream:
    """The stream of a fitted :class:`Pipeline`: each frame through every step.

    Made by :meth:`Pipeline.stream`.

    Parameters
    ----------
    steps : list of (str, object)
        The one-frame form of each transformer (``update(frame)``, ``reset()``), by step
        name, in order.
    final : object
        The forecaster's stream.

    Attributes
    ----------
    steps : list of (str, object)
        The one-frame form of each transformer, by step name.
    final : object
        The forecaster's stream (e.g. an :class:`~sktactile.esn.ESNStream`); its
        attributes (``horizon``, ``n_seen``, ``coverage``, ``miscoverage``, ``state``)
        are also this stream's.
    """

    def __init__(self, steps, final):
        self.steps = steps
        self.final = final

    def update(self, frame, *args, **kwargs):
        """Pass one frame through every step; return the forecaster stream's output.

        Parameters
        ----------
        frame : array-like
            One frame of the pipeline's input (e.g. the 1050 taxels of a Tekscan
            frame before a :class:`~sktactile.preprocessing.TekscanSectioner`).
        *args, **kwargs
            What the forecaster stream's ``update`` takes besides the frame (e.g.
            ``return_interval=True``).

        Returns
        -------
        forecast : ndarray, or (forecast, interval)
            The forecaster stream's ``update`` output.
        """
        for _, step in self.steps:
            frame = step.update(frame)
        return self.final.update(frame, *args, **kwargs)

    def reset(self):
        """Forget every frame, in every step."""
        for _, step in self.steps:
            step.reset()
        self.final.reset()

    def __getattr__(self, name):
        if name in ("steps", "final") or name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.final, name)


def make_pipeline(*steps, memory=None, transform_input=None, verbose=False):
    """Build a :class:`Pipeline` from the estimators, named after their classes.

    As :func:`sklearn.pipeline.make_pipeline`, with this module's :class:`Pipeline`.

    Parameters
    ----------
    *steps : list of estimators
        The transformers, then the forecaster.
    memory : str or object with the joblib.Memory interface, default=None
        As in :func:`sklearn.pipeline.make_pipeline`.
    transform_input : list of str, default=None
        As in :func:`sklearn.pipeline.make_pipeline`.
    verbose : bool, default=False
        As in :func:`sklearn.pipeline.make_pipeline`.

    Returns
    -------
    p : Pipeline
        The pipeline, its steps named after their classes in lower case.

    Examples
    --------
    >>> from sktactile.esn import ESNRegressor
    >>> from sktactile.pipeline import make_pipeline
    >>> from sktactile.preprocessing import TekscanSectioner
    >>> make_pipeline(TekscanSectioner(), ESNRegressor(30, horizon=300))
    Pipeline(steps=[('tekscansectioner', TekscanSectioner()),
                    ('esnregressor', ESNRegressor(horizon=300, n_reservoir=30))])
    """
    return Pipeline(_name_estimators(steps), memory=memory,
                    transform_input=transform_input, verbose=verbose)
