"""Command line: ``python -m sktactile demo`` and ``python -m sktactile reproduce``."""

import argparse
import sys


def _audio_offset(text):
    """``--audio-offset``: ``files`` or a number of seconds (a clear error otherwise)."""
    if text == "files":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'files' or a number of seconds, got {text!r}"
        ) from None


# ``reproduce --data DIR``: each setting of the run on your recordings as (keyword of
# reproduce_recordings / load_recordings, option, argparse arguments). This one table
# builds the options, gives their values to the run, and tells the messages raised during
# the run how to name a setting (``sktactile.utils._options.spell``): "--frame-gaps
# interpolate", not "frame_gaps='interpolate'". The defaults are the functions' own.
DATA_OPTIONS = (
    ("data", "--data", {"metavar": "DIR", "default": None,
                        "help": "folder of recordings: Tekscan exports (.asf, .csv), audio "
                                "files of the same names (.wav, .flac), optionally mask.npy "
                                "and section_names.txt (see the user guide, 'Describing a "
                                "sensor')"}),
    ("split_seconds", "--split-seconds", {
        "type": float, "metavar": "S", "default": None,
        "help": "cut every recording into consecutive trials of S seconds (the frames "
                "left at the end, fewer than S, are dropped): runs the studies on one long "
                "recording"}),
    ("newtons_per_count", "--newtons-per-count", {
        "type": float, "metavar": "N", "default": None,
        "help": "calibration of raw-count exports (N per count): required for raw counts, "
                "none is assumed"}),
    ("sensel_area", "--sensel-area", {
        "type": float, "metavar": "MM2", "default": None,
        "help": "sensel area (mm²) of pressure exports, in place of their SENSEL_AREA"}),
    ("audio", "--no-audio", {"action": "store_false",
                             "help": "leave the audio files out (no audio study)"}),
    ("audio_offset", "--audio-offset", {
        "type": _audio_offset, "default": "files", "metavar": "SECONDS",
        "help": "seconds from the audio's start to the first tactile frame, or 'files' "
                "(the start times in the files; default)"}),
    ("audio_rate", "--audio-rate", {"type": float, "metavar": "HZ", "default": None,
                                    "help": "resample the audio to this rate (Hz)"}),
    ("tactile_rate", "--tactile-rate", {
        "type": float, "metavar": "HZ", "default": None,
        "help": "frame rate (Hz) of exports with neither SECONDS_PER_FRAME nor timestamps"}),
    ("frame_gaps", "--frame-gaps", {"choices": ["raise", "interpolate", "keep"],
                                    "default": "raise",
                                    "help": "dropped frames: an error (default), filled in "
                                            "by interpolation, or kept as read"}),
    ("shape_from", "--shape-from", {"choices": ["header", "data"], "default": "header",
                                    "help": "the grid's shape from the header's ROWS/COLS "
                                            "(default) or from the data"}),
    ("nan_policy", "--nan-policy", {"choices": ["raise", "zero"], "default": "raise",
                                    "help": "a taxel of the mask on a 'B' cell: an error "
                                            "(default) or 0 N"}),
    ("rate_tolerance", "--rate-tolerance", {
        "type": float, "metavar": "FRACTION", "default": 1e-3,
        "help": "largest relative difference between the trials' frame rates "
                "(default 0.001)"}),
    ("n_primer", "--n-primer", {"type": int, "default": None, "metavar": "FRAMES",
                                "help": "primer length (frames; default 150)"}),
    ("horizon", "--horizon", {"type": int, "default": None, "metavar": "FRAMES",
                              "help": "forecast length (frames; default 300)"}),
)
# keyword -> option, for the messages; ``folder`` is load_recordings' name for --data
OPTION_NAMES = {**{kw: option for kw, option, _ in DATA_OPTIONS},
                "folder": "--data", "studies": "--studies"}


def _default(kwargs):
    """The value an option of the table takes when it is not given."""
    return kwargs["action"] == "store_false" if "action" in kwargs else kwargs.get("default")


def _build_parser():
    parser = argparse.ArgumentParser(
        prog="sktactile", description="Long-horizon tactile force prediction with ESNs."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo",
        help="fit a tactile ESN on built-in data, forecast 3 s ahead, compare with a baseline",
    )
    demo.add_argument("--output", default="sktactile-demo", help="folder for the figure")
    demo.add_argument("--random-state", type=int, default=0,
                      help="seed of the simulated data and of the models (default 0)")
    demo.add_argument("--no-plot", action="store_true", help="do not save a figure")
    rep = sub.add_parser(
        "reproduce", help="run the paper's studies on simulated data (or, with --data, on "
                          "your recordings), write results.json"
    )
    rep.add_argument("--quick", action="store_true", help="the smaller run: 4 trials x 4 rotations, 12 x 8 PSO (about 6.5 min on 2 cores; default: the full run)")
    rep.add_argument("--smoke", action="store_true", help="a seconds-long run (tests)")
    rep.add_argument("--output", default="sktactile-results", help="folder for the results")
    rep.add_argument("--random-state", type=int, default=0,
                     help="seed of the data, the models and the searches (default 0)")
    rep.add_argument("--studies", nargs="+", default=None,
                     choices=["table3", "materials", "frequency", "audio", "slip"],
                     help="the simulated studies to run (default: all; not with --data)")
    rep.add_argument("--no-plot", action="store_true", help="do not save figures")
    srv = sub.add_parser(
        "serve", help="forecast live: read frames from a Lab Streaming Layer stream, publish "
                      "the forecasts on another (needs pylsl: pip install 'sktactile[lsl]')")
    srv.add_argument("model", help="a fitted forecaster or pipeline saved by "
                                   "sktactile.io.save_model (.joblib or .skops)")
    srv.add_argument("--input", required=True, metavar="NAME",
                     help="name of the input LSL stream (one sample a frame)")
    srv.add_argument("--output", default=None, metavar="NAME",
                     help="name of the output stream (default: NAME-forecast)")
    srv.add_argument("--rate", type=float, default=None, metavar="HZ", dest="rate_hz",
                     help="the frame rate the model was fitted at: the input's must match "
                          "(default: not checked)")
    srv.add_argument("--interval", action="store_true",
                     help="also publish the interval's lower and upper bounds")
    srv.add_argument("--coverage", type=float, default=0.9,
                     help="coverage of the intervals (default 0.9)")
    srv.add_argument("--slip", action="store_true",
                     help="also publish the slip rule's decision (1 or 0) as the last value")
    srv.add_argument("--nan-policy", choices=["hold", "drop"], default="hold",
                     help="a frame with NaN: hold each channel's last value (default) or "
                          "drop the frame; counted either way")
    srv.add_argument("--duration", type=float, default=None, metavar="S",
                     help="seconds to serve (default: until Ctrl-C)")
    srv.add_argument("--resolve-timeout", type=float, default=10.0, metavar="S",
                     help="seconds to wait for the input stream (default 10)")
    own = rep.add_argument_group(
        "your recordings", "run the forecasting comparison (and the audio study where there is "
        "audio) on a folder of Tekscan exports and audio files of the same names; --quick, "
        "--smoke or neither sets the run's size")
    for keyword, option, kwargs in DATA_OPTIONS:
        own.add_argument(option, dest=keyword, **kwargs)
    return parser


def main(argv=None):
    """Entry point of the ``sktactile`` console script."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command == "demo":
        from sktactile._demo import run_demo

        run_demo(output=args.output, random_state=args.random_state, plot=not args.no_plot)
    elif args.command == "serve":
        from sktactile.lsl import serve

        try:
            serve(args.model, args.input, output=args.output, duration=args.duration,
                  rate_hz=args.rate_hz, interval=args.interval, coverage=args.coverage,
                  slip=args.slip, nan_policy=args.nan_policy,
                  resolve_timeout=args.resolve_timeout)
        except (ValueError, FileNotFoundError, ImportError) as exc:
            print(f"sktactile serve: {exc}", file=sys.stderr)
            return 2
    elif args.command == "reproduce":
        from sktactile.experiments import reproduce
        from sktactile.utils._options import option_spelling

        mode = "smoke" if args.smoke else "quick" if args.quick else "full"
        options = {kw: getattr(args, kw) for kw, _, _ in DATA_OPTIONS if kw != "data"}
        if args.data is None:
            given = [option for kw, option, kwargs in DATA_OPTIONS
                     if kw != "data" and options[kw] != _default(kwargs)]
            if given:
                parser.error(f"{', '.join(given)}: options of --data DIR (your recordings)")
            options = None
        try:
            with option_spelling(OPTION_NAMES):
                reproduce(args.output, mode=mode, random_state=args.random_state,
                          studies=args.studies, plot=not args.no_plot, data=args.data,
                          data_options=options)
        except ValueError as exc:
            if args.data is None:
                raise
            print(f"sktactile reproduce --data: {exc}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
