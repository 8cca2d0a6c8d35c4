"""``blockbridge view --log FILE`` / ``--sample DIR:INDEX``: a recorded run in the viewer's page.

The mechanism comes from the config (the built-in case study unless CONFIG is
given), the signals from the log: ``log.csv`` of ``blockbridge run``, a
``.npy`` streamed by ``Simulation.run(stream_to=...)``, or a sweep's sample
run again (``--sample``; give the sweep's CONFIG).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .. import case_study, code_policy, config
from ..result import Result
from .viewer import Viewer


def show_recording(args: argparse.Namespace) -> int:
    """Serves the page with the recorded run until Ctrl-C (``--once``: returns at once, for scripts)."""
    if args.log is not None and args.sample is not None:
        raise config.ConfigError("view: give --log FILE or --sample DIR:INDEX, not both")
    if args.sample is not None:
        from .. import sweep

        if args.config is None:
            raise config.ConfigError(
                "--sample DIR:INDEX shows a sweep's sample: give the sweep's CONFIG.toml too"
            )
        code_policy.announce(args, sweep.spec.code_references(sweep.load(args.config)))
        case, row, _ = sweep.replay(args.config, args.sample)
        if case is None:
            raise config.ConfigError(
                f"--sample {args.sample}: the sample failed before it ran: {row['error']}"
            )
        sim = case_study.build_simulation(case.config)
        result = case.result
    else:
        path = Path(args.log)
        if not path.is_file():
            raise config.ConfigError(f"--log {args.log!r}: no such file")
        try:
            result = Result.load(path)
        except ValueError as err:
            raise config.ConfigError(f"--log {args.log!r}: {err}") from None
        cfg = config.load(args.config)
        code_policy.announce(args, config.code_references(cfg))
        sim = case_study.build_simulation(cfg)
    with Viewer(host=args.host, port=args.port) as viewer:
        viewer.show_log(sim, result)
        if args.once:
            return 0
        print("blockbridge view: the recording is up; Ctrl-C ends", flush=True)
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            print("blockbridge view: closed", file=sys.stderr)
    return 0
