"""Command line: ``python -m sktactile demo`` (and ``sktactile demo``)."""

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
    demo.add_argument("--random-state", type=int, default=0)
    demo.add_argument("--no-plot", action="store_true", help="do not save a figure")
    rep = sub.add_parser(
        "reproduce", help="run the paper's studies on simulated data, write results.json"
    )
    rep.add_argument("--quick", action="store_true", help="the <= 30 min run (default: full)")
    rep.add_argument("--smoke", action="store_true", help="a seconds-long run (tests)")
    rep.add_argument("--output", default="sktactile-results", help="folder for the results")
    rep.add_argument("--random-state", type=int, default=0)
    rep.add_argument("--studies", nargs="+", default=None,
                     choices=["table3", "materials", "frequency", "audio", "slip"])
    rep.add_argument("--no-plot", action="store_true", help="do not save figures")
    own = rep.add_argument_group(
        "your recordings", "run the forecasting comparison (and the audio study where there is "
        "audio) on a folder of Tekscan exports and audio files of the same names")
    own.add_argument("--data", metavar="DIR", default=None,
                     help="folder of recordings (mask.npy and section_names.txt optional)")
    own.add_argument("--newtons-per-count", type=float, default=None,
                     help="calibration of raw-count exports (N per count)")
    own.add_argument("--audio-offset", default="files", type=_audio_offset,
                     help="seconds from the audio's start to the first tactile frame, or "
                          "'files' (start times in the files; default)")
    own.add_argument("--audio-rate", type=float, default=None,
                     help="resample the audio to this rate (Hz)")
    own.add_argument("--frame-gaps", choices=["raise", "interpolate", "keep"], default="raise",
                     help="what to do with dropped frames")
    own.add_argument("--n-primer", type=int, default=None, help="primer length (frames)")
    own.add_argument("--horizon", type=int, default=None, help="forecast length (frames)")
    return parser


def main(argv=None):
    """Entry point of the ``sktactile`` console script."""
    args = _build_parser().parse_args(argv)
    if args.command == "demo":
        from sktactile._demo import run_demo

        run_demo(output=args.output, random_state=args.random_state, plot=not args.no_plot)
    elif args.command == "reproduce":
        from sktactile.experiments import reproduce

        mode = "smoke" if args.smoke else "quick" if args.quick else "full"
        options = None
        if args.data is not None:
            options = {"newtons_per_count": args.newtons_per_count,
                       "audio_offset": args.audio_offset,
                       "audio_rate": args.audio_rate, "frame_gaps": args.frame_gaps,
                       "n_primer": args.n_primer, "horizon": args.horizon}
        try:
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
