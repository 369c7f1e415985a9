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
    return parser


def main(argv=None):
    """Entry point of the ``sktactile`` console script."""
    args = _build_parser().parse_args(argv)
    if args.command == "demo":
        from sktactile._demo import run_demo

        run_demo(output=args.output, random_state=args.random_state, plot=not args.no_plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
