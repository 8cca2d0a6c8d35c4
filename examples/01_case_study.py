"""1. the seed paper's case study on a lab rig, the same run as `make run` / `blockbridge run`.

The ODE pendulum from 0.1 rad on a cart with +-0.4 m of track and 15 N of force, a
cascade (an outer loop on the cart position around the paper's angle PID) tuned on
the linear model for the taps it gets, a 20 Hz low-pass on the actuator, 0.05 N*s
taps at the pendulum tip at t = 2 s and 6 s. Then the paper's angle-only loop on the
same rig (examples/paper_angle_only.toml), which lets the cart run off the track.
Writes ./out/ and ./out/paper/ (log.csv, log.npz, summary.json, angle.png, actuator.png,
cart.png).

    python examples/01_case_study.py
"""

from __future__ import annotations

from pathlib import Path

from blockbridge import case_study, config, outputs


def report(case: case_study.CaseRun, out: Path) -> None:
    written = outputs.write_outputs(case, out)
    s = case.summary
    print(case.controller_note)
    print(
        f"  peak |x| = {s['peak_abs_x_m']:.3f} m ({100 * s['track_used']:.0f} % of the track), "
        f"peak force asked = {s['peak_abs_controller_force_n']:.1f} N ({100 * s['force_used']:.0f} % of the "
        f"limit); within the rig's limits: {s['within_rig_limits']}"
    )
    for d in s["disturbances"]:
        if not d["reached"]:
            print(f"  tap at t = {d['time']:g} s: the run had ended ({s['reason']})")
            continue
        settled = "never" if d["settling_time"] is None else f"after {d['settling_time']} s"
        print(
            f"  tap at t = {d['time']:g} s: |phi| back under {s['settle_band_rad']:g} rad {settled}, "
            f"peak |x| {d['peak_abs_x_m']:.3f} m, recovered: {d['recovered']}"
        )
    print(f"  wrote {', '.join(p.name for p in written)} to {out}/")


def main() -> None:
    report(case_study.run(config.load()), Path("out"))  # the built-in case study
    paper = Path(__file__).resolve().parent / "paper_angle_only.toml"
    report(case_study.run(config.load(paper)), Path("out") / "paper")


if __name__ == "__main__":
    main()
