"""One controller on the linear model, the nonlinear model and the ODE plant."""

from __future__ import annotations

import math

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

import blockbridge as bb
from blockbridge import design
from blockbridge.comparison import PLANT_LABELS, compare

matplotlib.use("Agg")


def pid() -> bb.NativeBlock:
    return bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0)


def kicked(impulse: float, **options: object) -> dict[tuple[str, str], float]:
    c = compare(pid, disturbances=[bb.impulse(1.0, impulse)], duration=5.0, **options)
    peak = abs(c["ode"]["phi"]).max()
    return {pair: diff / peak for pair, diff in c.differences("phi").items()}


def test_small_disturbance_ode_and_nonlinear_model_agree() -> None:
    # 0.1 N*s at the tip: peak |phi| ~0.04-0.05 rad. With 10 physics sub-steps
    # the ODE plant stays within 1 % of the peak of the RK4 model; at 1 ms
    # ODE's first-order step (the impulse lands in one step) gives ~5 %.
    assert kicked(0.1, substeps=10)[("nonlinear", "ode")] < 0.01
    assert kicked(0.1)[("nonlinear", "ode")] < 0.06


def test_linear_model_departs_as_the_disturbance_grows() -> None:
    rel = [kicked(j, substeps=10) for j in (0.1, 0.3, 0.6)]
    linear_vs_ode = [r[("linear", "ode")] for r in rel]
    assert linear_vs_ode[0] < linear_vs_ode[1] < linear_vs_ode[2]
    assert linear_vs_ode[2] > 0.02  # >2 % of the peak at 0.6 N*s
    assert rel[2][("nonlinear", "ode")] < 0.5 * linear_vs_ode[2]  # the physics follows the nonlinear model


def test_comparison_plots_and_rejects_a_block_instance() -> None:
    c = compare(pid, disturbances=[bb.impulse(0.5, 0.2)], duration=1.0, lpf_hz=20.0, phi0=0.05)
    assert set(c.results) == {"linear", "nonlinear", "ode"} and all(r.completed for r in c.results.values())
    fig = c.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["phi (rad)", "x (m)", "force (N)"]
    plants = [line for line in fig.axes[0].lines if line.get_label() in PLANT_LABELS.values()]
    assert len(plants) == 3
    plt.close(fig)
    with pytest.raises(TypeError, match="factory"):
        compare(pid())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown plants"):
        compare(pid, plants=["webots"])


def test_compare_is_reachable_as_design_compare() -> None:
    from blockbridge import design

    assert design.compare is compare


def test_one_failed_run_keeps_the_others_and_is_marked_with_its_error() -> None:
    # Issue 10.4: one run fails while running (here the nonlinear model's: its
    # controller, the second one made, raises at t = 1.2 s); the linear model
    # and the ODE plant complete, and all three are kept.
    made: list[bb.Block] = []

    def factory() -> bb.Block:
        made.append(Exploding(at=1.2) if len(made) == 1 else Exploding(at=math.inf))
        return made[-1]

    c = bb.compare(factory, None, [bb.impulse(1.0, 0.05)], duration=2.0, phi0=0.05)
    assert c.failed == ["nonlinear"]
    assert isinstance(c.errors["nonlinear"], ValueError)
    assert c["linear"].completed and c["ode"].completed and len(c["ode"].t) == 2001
    partial = c["nonlinear"]  # the log up to the failure, marked as an error
    assert partial.stop == "error" and "controller bug at t = 1.201" in str(c.errors["nonlinear"]), partial
    assert len(partial.t) == 1201 and abs(partial.t[-1] - 1.2) < 1e-9

    fig = c.plot()
    labels = [text.get_text() for text in fig.axes[0].get_legend().get_texts()]
    assert "linear model" in labels and "ODE plant" in labels
    assert any(label.startswith("nonlinear model (failed at t = 1.2 s: ValueError") for label in labels), (
        labels
    )
    # Where it failed is drawn on every axis, and the y range follows the runs that completed.
    for ax in fig.axes:
        assert any(list(line.get_xdata()) == [partial.t[-1]] * 2 for line in ax.lines)
    low, high = fig.axes[0].get_ylim()
    kept = [c[p]["phi"] for p in ("linear", "ode")]
    assert low <= min(k.min() for k in kept) and high >= max(k.max() for k in kept)
    assert high - low < 10 * max(abs(k).max() for k in kept)  # not stretched by the diverging run
    plt.close(fig)


def test_a_diagram_that_cannot_run_still_raises() -> None:
    # Only failures while running are kept; a controller with no output for the plant's force
    # (two outputs, neither named force) fails every plant alike.
    class TwoOutputs(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"a": 1, "b": 1})

    with pytest.raises(bb.DiagramError, match=r"inputs \['force'\] are fed by no output"):
        compare(TwoOutputs, duration=0.1)


class Exploding(bb.Block):
    """Balances like a PD controller until t > `at`, then raises."""

    def __init__(self, at: float = 0.1) -> None:
        super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})
        self.at = at

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        if ctx.t > self.at:
            raise ValueError(f"controller bug at t = {ctx.t:.3f}")
        y["force"][0] = -100.0 * u["phi"].item() - 20.0 * u["phi_dot"].item()


def test_when_every_run_fails_the_first_error_is_raised() -> None:
    # Nothing to compare, and a broken controller must not pass silently.
    with pytest.raises(ValueError, match="controller bug") as caught:
        compare(Exploding, duration=0.5, phi0=0.05)
    partial = caught.value.partial_result  # type: ignore[attr-defined]
    # The linear model's run (the first), up to the failure.
    assert partial.stop == "error" and abs(partial.t[-1] - 0.1) < 2e-3


def test_a_cascade_pair_runs_on_every_plant_and_its_reference_is_logged() -> None:
    # The case study's controller is two blocks: the factory returns (position loop, angle loop).
    tuned = design.tune_cascade(
        impulse=0.05, disturbance="tip", force_limit=15.0, track_limit=0.4, lpf_hz=20.0
    )
    runs = compare(
        lambda: tuned.blocks(u_min=-15.0, u_max=15.0),
        None,
        [bb.impulse(1.0, 0.05)],
        duration=4.0,
        lpf_hz=20.0,
        substeps=10,
        force_limit=15.0,
    )
    assert not runs.failed
    for plant in ("linear", "nonlinear", "ode"):
        result = runs[plant]
        assert result.stop == "completed"
        assert "phi_ref" in result and abs(result["phi_ref"]).max() > 0.01  # the outer loop acted
        assert abs(result["x"][-1]) < 0.05  # and brought the cart back to the centre
    # the prediction the tuner made on the linear model is what the linear run shows
    assert abs(runs["linear"]["x"]).max() == pytest.approx(tuned.peak_x, rel=0.05)
    assert runs.difference("ode", "nonlinear") < 1e-3


def test_runs_of_different_length_are_compared_on_their_common_time_span() -> None:
    # One plant stops early (its track limit), the other runs on at twice the step: the
    # difference is taken where both ran, each run read at the other's sample times.
    kick = [bb.impulse(0.5, 1.0)]
    runs = compare(
        pid,
        plants={
            "short": lambda: bb.CartPole(phi0=0.05, track_limit=0.3, disturbances=kick),
            "coarse": lambda: bb.CartPole(phi0=0.05, dt=2e-3, disturbances=kick),
        },
        duration=3.0,
    )
    short, coarse = runs["short"], runs["coarse"]
    assert short.stop == "stop condition" and coarse.completed
    end = short.t[-1]
    assert 0.5 < end < 2.9 and len(short.t) != len(coarse.t)
    # the reference: the coarse run interpolated onto the short run's times, and back
    within = coarse.t <= end
    expected = max(
        np.max(np.abs(short["phi"] - np.interp(short.t, coarse.t, coarse["phi"]))),
        np.max(np.abs(np.interp(coarse.t[within], short.t, short["phi"]) - coarse["phi"][within])),
    )
    assert runs.span("short", "coarse") == (0.0, pytest.approx(end))
    assert runs.difference("short", "coarse") == pytest.approx(expected, rel=1e-12)
    assert runs.difference("short", "coarse") < 0.02  # the same plant: close where both ran
    # which run stopped, when and why
    assert list(runs.stopped) == ["short"]
    assert runs.stopped["short"].t == pytest.approx(end)
    assert runs.stopped["short"].reason == short.reason and "track limit" in short.reason

    fig = runs.plot()
    for ax in fig.axes:  # a marker where it stopped, at its last value, on every axis
        markers = [line for line in ax.lines if line.get_marker() not in ("None", None, "")]
        assert [list(m.get_xdata()) for m in markers] == [[end]]
    labels = [text.get_text() for text in fig.axes[0].get_legend().get_texts()]
    assert f"stopped: {short.reason}" in labels, labels
    plt.close(fig)
