"""The ``crowdwalk`` command line.

Exit codes: 0 done (whatever the episode's outcome), 2 bad input (one line on stderr naming
the option and what was expected; no output file left behind), 1 an internal error.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import shutil
import sys
from pathlib import Path

from crowdwalk.sims.body.factory import full_body
from crowdwalk.sims.cli import bench
from crowdwalk.sims.episode.loop import run_episode
from crowdwalk.sims.output.files import check_writable, write_npz
from crowdwalk.sims.output.recording import EpisodeRecorder, write
from crowdwalk.sims.scenario.config import EpisodeConfig
from crowdwalk.sims.study.executors import executor_factory
from crowdwalk.sims.study.grid import Grid, grid_from_preset
from crowdwalk.sims.study.report import write_report
from crowdwalk.sims.study.sweep import run_sweep
from crowdwalk.sims.study.validate import run_validation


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
    ep.add_argument("--stop-at", type=float, default=None, help="stop walking at this time [s]")
    ep.add_argument("--fullbody", action="store_true",
                    help="walk the plans with Talos in MuJoCo (default profile: talos)")
    ep.add_argument("--no-stabilizer", action="store_true",
                    help="full body: no DCM feedback, the plan alone")
    ep.add_argument("--kinematic", action="store_true",
                    help="full body without physics: the IK on its own model")
    ep.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ep.add_argument("--trace", metavar="PATH.npz", help="write the per-sample trace")
    ep.add_argument("--rerun", metavar="PATH.rrd", help="write a rerun recording")

    vw = sub.add_parser("view", help="open a recording in the rerun viewer")
    vw.add_argument("path", help="a .rrd recording")

    sw = sub.add_parser("sweep", help="many episodes over a grid, into a results database")
    sw.add_argument("--preset", default=None, help="a grid by name (paper, smoke)")
    sw.add_argument("--M", type=_int_list, default=None, help="planning periods, e.g. 1,4,8")
    sw.add_argument("--Z", type=_int_list, default=None, help="crowd sizes, e.g. 8,16,32")
    sw.add_argument("--pos-unc", type=_float_list, default=None, help="e.g. 0,0.15,0.3 [m]")
    sw.add_argument("--vel-unc", type=_float_list, default=None, help="e.g. 0,0.05,0.1 [m/s]")
    sw.add_argument("--phase", type=_int_list, default=None, help="re-planning offsets")
    sw.add_argument("--crowds", type=int, default=None, help="crowds (seeds 0..crowds-1)")
    sw.add_argument("--duration", type=float, default=None, help="episode length [s]")
    sw.add_argument("--profile", default=None, help="robot profile (default: paper)")
    sw.add_argument("--workers", type=int, default=None, help="worker processes [all cores]")
    sw.add_argument("--db", default="logs/study.sqlite", help="results database")
    sw.add_argument("--backend", default="local", choices=["local", "ray"])
    sw.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    sw.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sw.add_argument("--rerun-every", type=int, default=None, metavar="K",
                    help="record every K-th episode, and every one that collided")
    sw.add_argument("--recordings", default="logs/recordings", help="folder for recordings")

    va = sub.add_parser("validate", help="full-body re-runs of a sample of a study's episodes")
    va.add_argument("--db", default="logs/study.sqlite", help="a study's results database")
    va.add_argument("--sample", type=_sample, default=60, help="scenarios to re-run, or 'all'")
    va.add_argument("--workers", type=int, default=None, help="worker processes [all cores]")
    va.add_argument("--backend", default="local", choices=["local", "ray"])
    va.add_argument("--address", default=None, help="Ray cluster address (default: local)")
    va.add_argument("--recordings", default="logs/validate",
                    help="folder for the traces of disagreements")
    va.add_argument("--quiet", action="store_true", help="no progress on stderr")

    rp = sub.add_parser("report", help="tables and plots from a results database")
    rp.add_argument("--db", default="logs/study.sqlite")
    rp.add_argument("--out", default=None, help="folder for Markdown, CSV and PNG files")

    bench = sub.add_parser("bench", help="performance figures")
    bench.add_argument("what", choices=["planner", "episode", "wbc", "fullbody"])
    bench.add_argument("--repeats", type=int, default=None)
    return parser


def _list_of(cast, what: str):
    def parse(text: str) -> list:
        try:
            return [cast(v) for v in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} separated by commas, "
                                             f"received {text!r}") from None
    return parse


_int_list = _list_of(int, "integers")
_float_list = _list_of(float, "numbers")


def _sample(text: str) -> int | None:
    if text == "all":
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1 or 'all', received {text!r}")
    return value


def _cmd_view(args: argparse.Namespace) -> int:
    if not Path(args.path).is_file():
        raise BadInput(f"crowdwalk view: no recording at {args.path!r}")
    viewer = shutil.which("rerun")
    if viewer is None:
        raise BadInput("crowdwalk view: the rerun viewer is not installed (pip install rerun-sdk)")
    os.execv(viewer, [viewer, args.path])
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    if not Path(args.db).is_file():
        raise BadInput(f"crowdwalk validate: --db: no database at {args.db!r}")
    try:
        factory = executor_factory(args.backend, args.workers, args.address)
        result = run_validation(args.db, args.sample, factory, quiet=args.quiet,
                                recordings_dir=args.recordings)
    except ValueError as e:
        raise BadInput(f"crowdwalk validate: {e}") from None
    print(json.dumps(dataclasses.asdict(result)))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    explicit = {"M": args.M, "Z": args.Z, "pos_unc": args.pos_unc, "vel_unc": args.vel_unc,
                "phase": args.phase, "crowds": args.crowds, "duration": args.duration,
                "profile": args.profile}
    try:
        if args.preset:
            grid = grid_from_preset(args.preset, **explicit)
        else:
            missing = [f"--{k.replace('_', '-')}" for k in ("M", "Z", "crowds")
                       if explicit[k] is None]
            if missing:
                raise ValueError(f"expected --preset or explicit lists; missing "
                                 f"{', '.join(missing)}")
            defaults = {"pos_unc": [0.0], "vel_unc": [0.0], "phase": [0], "duration": 20.0,
                        "profile": "paper"}
            grid = Grid(**{k: v if v is not None else defaults[k] for k, v in explicit.items()})
        factory = executor_factory(args.backend, args.workers, args.address)
        if not Path(args.db).exists():
            check_writable(args.db, "--db")
        if args.rerun_every is not None and args.rerun_every < 1:
            raise ValueError(f"--rerun-every: expected an integer >= 1, "
                             f"received {args.rerun_every!r}")
    except ValueError as e:
        raise BadInput(f"crowdwalk sweep: {_as_option(str(e))}") from None
    configs = grid.configs()
    result = run_sweep(configs, args.db, factory, quiet=args.quiet,
                       rerun_every=args.rerun_every, recordings_dir=args.recordings)
    print(json.dumps(dataclasses.asdict(result)))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    if not Path(args.db).is_file():
        raise BadInput(f"crowdwalk report: --db: no database at {args.db!r}")
    print(write_report(args.db, args.out))
    return 0


def _cmd_episode(args: argparse.Namespace) -> int:
    try:
        if args.no_stabilizer and not args.fullbody:
            raise ValueError("--no-stabilizer: expected together with --fullbody")
        if args.kinematic and not args.fullbody:
            raise ValueError("--kinematic: expected together with --fullbody")
        default_profile = "talos" if args.fullbody else "paper"
        config = EpisodeConfig(M=args.M, Z=args.Z, seed=args.seed, pos_unc=args.pos_unc,
                               vel_unc=args.vel_unc, duration=args.duration, phase=args.phase,
                               profile=args.profile or default_profile, stop_at=args.stop_at)
        if args.trace:
            check_writable(args.trace, "--trace")
        if args.rerun:
            check_writable(args.rerun, "--rerun")
        body = (full_body(config, stabilizer=not args.no_stabilizer, kinematic=args.kinematic)
                if args.fullbody else None)
    except ValueError as e:
        raise BadInput(f"crowdwalk episode: {_as_option(str(e))}") from None
    recorder = EpisodeRecorder() if args.rerun else None
    result = run_episode(config, body=body, observer=recorder)
    if args.trace:
        write_npz(args.trace, result.trace)
    if recorder is not None:
        write(args.rerun, result, recorder, config.settings.sample_s,
              config.settings.perception_range_m)
    summary = result.summary.to_dict()
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        for key, value in summary.items():
            print(f"{key:>32}: {value}")
    return 0


def _as_option(message: str) -> str:
    """``"M: expected ..."`` -> ``"--M: expected ..."`` for the parameters that are options."""
    head, _, rest = message.partition(":")
    head = head.replace("_", "-")
    if head in {"M", "Z", "seed", "pos-unc", "vel-unc", "duration", "phase", "profile",
                "crowds", "preset", "stop-at"}:
        return f"--{head}:{rest}"
    return message


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.what == "planner":
        bench.bench_planner(args.repeats or 200)
    elif args.what == "episode":
        bench.bench_episode(args.repeats or 5)
    elif args.what == "wbc":
        bench.bench_wbc()
    else:
        bench.bench_fullbody()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        handlers = {"episode": _cmd_episode, "sweep": _cmd_sweep, "report": _cmd_report,
                    "validate": _cmd_validate, "view": _cmd_view, "bench": _cmd_bench}
        return handlers[args.command](args)
    except BadInput as e:
        print(str(e).splitlines()[0], file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
