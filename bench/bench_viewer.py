"""The viewer's cost to the loop: the case study at 1 kHz with and without ``view=``.

Two measures, each in interleaved rounds (the median of `repeats`):

1. per-step cost flat out (realtime off): wall time per step of a 20 s run,
   without the viewer and with one (its LiveLink publishing at 50 Hz of
   simulated time, its thread updating the page), and with a headless
   chromium showing the page when ``--browser`` is given and chromium runs;
2. real time at 1 kHz (realtime=1.0, 5 s), by the loop's own clock
   (``result.metadata["pacing"]``, the run's set-up and teardown aside: the
   page is built in between): the achieved real-time factor, how late steps
   woke for their slot (median and 99th percentile, worst) and the overruns
   (steps that ended after their deadline), without and with the viewer.

The case study's diagram holds C++ blocks only, so the engine runs without
the GIL and the viewer's Python thread runs beside it.

    python bench/bench_viewer.py [repeats] [--browser]
"""

from __future__ import annotations

import shutil
import statistics
import sys
import time
from typing import Any

import blockbridge as bb
from blockbridge import case_study, config

FLAT_OUT_SECONDS = 20.0
REALTIME_SECONDS = 5.0


def run(sim: bb.Simulation, view: Any, seconds: float, realtime: float | None) -> tuple[float, bb.Result]:
    start = time.perf_counter()
    result = sim.run(seconds, realtime=realtime, view=view)
    return time.perf_counter() - start, result


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    repeats = int(args[0]) if args else 5
    browser = "--browser" in sys.argv and shutil.which("chromium") is not None
    with bb.Viewer(quiet=True) as viewer:
        page = _open_page(viewer.url) if browser else None
        try:
            # The same diagram both ways; built (and the page built for it) before the timed runs.
            sim = _case()
            cases = {"without": (sim, False), "with viewer": (sim, viewer)}
            for case, view in cases.values():
                run(case, view, 0.1, None)
            flat: dict[str, list[float]] = {label: [] for label in cases}
            for _ in range(repeats):
                for label, (case, view) in cases.items():
                    wall, result = run(case, view, FLAT_OUT_SECONDS, None)
                    flat[label].append(wall / result.steps)
            paced: dict[str, list[dict[str, float]]] = {label: [] for label in cases}
            for _ in range(max(1, repeats // 2)):
                for label, (case, view) in cases.items():
                    wall, result = run(case, view, REALTIME_SECONDS, 1.0)
                    paced[label].append(dict(result.metadata["pacing"], overruns=result.metadata["overruns"]))
            frames = viewer.frames
        finally:
            if page is not None:
                page[1].close()
                page[0].stop()
    client = "a headless chromium on the page" if browser else "no browser on the page"
    print(f"case study, 1 kHz, C++ blocks; {repeats} interleaved rounds; {client}; {frames} page updates")
    print(f"flat out, {FLAT_OUT_SECONDS:g} s runs (median per-step cost):")
    base = statistics.median(flat["without"])
    for label, costs in flat.items():
        cost = statistics.median(costs)
        print(f"  {label:12s} {cost * 1e6:7.3f} us/step  ({cost / base:.3f}x)")
    print(
        f"real time (realtime=1.0), {REALTIME_SECONDS:g} s runs, the loop's own clock "
        "(medians over rounds; worst: over all):"
    )
    steps = int(REALTIME_SECONDS * 1000) + 1
    for label, rows in paced.items():
        factor = statistics.median(r["achieved_factor"] for r in rows)
        p50 = statistics.median(r["wake_lateness_p50"] for r in rows)
        p99 = statistics.median(r["wake_lateness_p99"] for r in rows)
        worst = max(r["worst_wake_lateness"] for r in rows)
        overruns = statistics.median(r["overruns"] for r in rows)
        print(
            f"  {label:12s} RTF {factor:.5f}; wake-up late by p50 {p50 * 1e6:.0f} us, "
            f"p99 {p99 * 1e6:.0f} us, worst {worst * 1e3:.1f} ms; overruns {overruns:.0f} of {steps} steps"
        )


def _case() -> bb.Simulation:
    return case_study.build(config.load(None))[0]


def _open_page(url: str) -> Any:
    from playwright.sync_api import sync_playwright

    p = sync_playwright().start()
    chromium = p.chromium.launch(
        executable_path=shutil.which("chromium"),
        args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"],
    )
    page = chromium.new_page()
    page.goto(url)
    page.wait_for_selector("canvas", timeout=30_000)
    return p, chromium


if __name__ == "__main__":
    main()
