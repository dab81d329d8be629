"""The ``crowdwalk`` command line (see shared INTERFACES: names here are a public contract).

Exit codes: 0 done (whatever the episode's outcome), 2 bad input (one line on stderr naming
the option and what was expected; no output file left behind), 1 an internal error.
"""

from __future__ import annotations

import argparse
import json
import sys


class BadInput(Exception):
    """A user error: reported on one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        raise BadInput(f"{self.prog}: {message}")


def _episode_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--M", type=int, default=4, help="planning period [samples] (1..N)")
    p.add_argument("--Z", type=int, default=16, help="crowd size (0 = no crowd)")
    p.add_argument("--seed", type=int, default=0, help="crowd and perception seed")
    p.add_argument("--pos-unc", type=float, default=0.0, help="position uncertainty [m]")
    p.add_argument("--vel-unc", type=float, default=0.0, help="velocity uncertainty [m/s]")
    p.add_argument("--duration", type=float, default=20.0, help="episode length [s]")
    p.add_argument("--phase", type=int, default=0,
                   help="re-planning offset within the step [samples]")
    p.add_argument("--profile", default=None, help="robot profile (default: paper)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="crowdwalk", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    ep = sub.add_parser("episode", help="one episode (reduced model)")
    _episode_args(ep)
    ep.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ep.add_argument("--trace", metavar="PATH.npz", help="write the per-sample trace")

    bench = sub.add_parser("bench", help="performance figures")
    bench.add_argument("what", choices=["planner", "episode"])
    bench.add_argument("--repeats", type=int, default=None)
    return parser


def _cmd_episode(args: argparse.Namespace) -> int:
    from sims.episode import EpisodeConfig, run_episode
    from sims.files import check_writable, write_npz

    try:
        config = EpisodeConfig(M=args.M, Z=args.Z, seed=args.seed, pos_unc=args.pos_unc,
                               vel_unc=args.vel_unc, duration=args.duration, phase=args.phase,
                               profile=args.profile or "paper")
        if args.trace:
            check_writable(args.trace, "--trace")
    except ValueError as e:
        raise BadInput(f"crowdwalk episode: {_as_option(str(e))}") from None
    result = run_episode(config)
    if args.trace:
        write_npz(args.trace, result.trace)
    if args.json:
        print(json.dumps(result.summary))
    else:
        for key, value in result.summary.items():
            print(f"{key:>24}: {value}")
    return 0


def _as_option(message: str) -> str:
    """``"M: expected ..."`` -> ``"--M: expected ..."`` for the parameters that are options."""
    head, _, rest = message.partition(":")
    if head in {"M", "Z", "seed", "pos-unc", "vel-unc", "duration", "phase", "profile"}:
        return f"--{head}:{rest}"
    return message


def _cmd_bench(args: argparse.Namespace) -> int:
    from sims import bench

    if args.what == "planner":
        bench.bench_planner(args.repeats or 200)
    else:
        bench.bench_episode(args.repeats or 5)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        handlers = {"episode": _cmd_episode, "bench": _cmd_bench}
        return handlers[args.command](args)
    except BadInput as e:
        print(str(e).splitlines()[0], file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
