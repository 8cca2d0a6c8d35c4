"""``blockbridge view [CONFIG.toml]``: the config's run, live in the browser.

The page (127.0.0.1 only unless ``--host``; the printed URL carries the token
that lets a browser in) shows the mechanism, the scopes and the controls.
The run waits for the first page to open the URL and starts then, at t = 0
(``--no-wait``: at once, for scripts); a Start button would be one more thing
to find on a new page, and a run that went without a watcher would be gone
by the time one looked. The page and the terminal say when and why the run
ended. When the run ends the page stays up with its last state until Ctrl-C;
Reset there runs it again. ``--once`` ends the command with the run
(scripts, tests). ``--log FILE`` opens a recorded run
(``log.npz``/``.npy``/``.csv`` of ``blockbridge run``, or a sweep's sample
``--sample DIR:INDEX``) with a time slider instead.
"""

from __future__ import annotations

import argparse
import sys
import threading
from typing import Any

from .. import code_policy, config


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Adds ``view`` to the ``blockbridge`` command's subcommands."""
    view = sub.add_parser(
        "view", help="run CONFIG (or the case study) live in the browser: 3D, scopes, sliders"
    )
    view.add_argument("config", nargs="?", help="a TOML config (default: the built-in case study)")
    view.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to serve on (default 127.0.0.1: this machine only; 0.0.0.0: every interface, "
        "for a browser elsewhere: it needs the printed URL, token included)",
    )
    view.add_argument("--port", type=int, default=0, help="TCP port (default: a free one)")
    view.add_argument(
        "--realtime",
        type=float,
        default=1.0,
        metavar="FACTOR",
        help="pace to the wall clock (default 1; 0: flat out)",
    )
    view.add_argument(
        "--duration", type=float, default=None, metavar="S", help="simulated seconds (default: the config's)"
    )
    view.add_argument("--once", action="store_true", help="stop the server when the run ends")
    view.add_argument(
        "--no-wait",
        action="store_true",
        help="start the run at once (default: when the first page opens the URL; for scripts)",
    )
    view.add_argument(
        "--log", default=None, metavar="FILE", help="show a recorded run's log with a time slider"
    )
    view.add_argument(
        "--sample", default=None, metavar="DIR:INDEX", help="show a sweep's sample (give its CONFIG)"
    )
    code_policy.add_flag(view)
    view.set_defaults(command=main)


def main(args: argparse.Namespace) -> int:
    if args.log is not None or args.sample is not None:
        from .recording import show_recording

        return show_recording(args)
    if not args.realtime >= 0:
        raise config.ConfigError(f"--realtime: {args.realtime} must be >= 0")
    cfg = config.load(args.config)
    code_policy.announce(args, config.code_references(cfg))
    from .. import case_study  # the pipelines and their designs load when a view is asked for

    sim = case_study.build_simulation(cfg)
    duration = cfg.duration if args.duration is None else args.duration
    from .viewer import Viewer  # viser and the designs load when a view is asked for

    with Viewer(host=args.host, port=args.port) as viewer:
        if not args.no_wait:
            try:  # (the line too: a Ctrl-C as it is written closes as cleanly)
                print(
                    "blockbridge view: waiting for the page: the run starts when the URL above is opened "
                    "(--no-wait starts it at once; Ctrl-C ends)",
                    flush=True,
                )
                viewer.wait_for_page()
            except KeyboardInterrupt:
                print("blockbridge view: closed before a page opened", file=sys.stderr)
                return 0
        rerun = threading.Event()
        viewer.on_rerun = rerun.set
        while True:
            result = sim.run(duration, realtime=args.realtime or None, view=viewer)
            print(f"blockbridge view: {viewer.show_end(result, _verdict(cfg, sim, result))}", flush=True)
            if args.once:
                return 0
            print("  the page stays up: Reset there runs it again; Ctrl-C ends", flush=True)
            try:
                while not rerun.wait(0.2):
                    pass
            except KeyboardInterrupt:
                print("blockbridge view: closed", file=sys.stderr)
                return 0
            rerun.clear()


def _verdict(cfg: config.CaseConfig, sim: Any, result: Any) -> str | None:
    """The run's verdict ("goal reached", "goal not reached", "diverged"), or None: no goal to judge."""
    from .. import goal, mechanism_run, verdict

    judged = goal.judge(cfg, sim.plant, result, mechanism_run.goal_point)
    return None if judged.status == verdict.NO_GOAL else judged.line()
