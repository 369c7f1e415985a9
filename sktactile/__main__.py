"""Command line: ``python -m sktactile demo`` (and ``sktactile demo``)."""

import argparse
import sys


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
        reproduce(args.output, mode=mode, random_state=args.random_state,
                  studies=args.studies, plot=not args.no_plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
