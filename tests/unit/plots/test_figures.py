"""Figures: titles and axis labels are what they should be, and the plotted data ARE the
analysis's data (spectrum lines, harmonics, envelopes that contain the signal, the zoom on the
last periods, pendulum names, phase boundaries). Synthetic signals, no simulation."""
from __future__ import annotations

import dataclasses
import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cpva_mbs.analysis import attenuation, spectrum_of  # noqa: E402
from cpva_mbs.run.results import Result  # noqa: E402
from tests.helpers.group_models import group_model  # noqa: E402

SPEED = 875.0 * math.pi / 30  # rad/s
PERIOD = 2 * math.pi / SPEED  # s, order 1


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _result(acc, t, *, swing=None, labels=(), absorbers=(), orders=(1.0,), title="synthetic rotor", band=4.0):
    """A Result whose rotor acceleration is ``acc`` (rad/s^2) and whose swing columns are
    ``swing``, of a model whose groups are ``absorbers`` (AbsorberGroup objects)."""
    n = len(t)
    swing = np.zeros((n, 0)) if swing is None else np.asarray(swing, float)
    q = np.column_stack([SPEED * t, swing])  # the rotor turns at the nominal speed
    q_tt = np.column_stack([acc, np.zeros_like(swing)])
    names = ["rotor", *labels]
    channels = {name: {"terms": [[k, 1.0]], "unit": "rad"} for k, name in enumerate(names)}
    meta = {"speed": SPEED, "excitation_orders": list(orders), "steady_from": 0.6 * t[-1], "band_max_order": band,
            "bins": "harmonics", "title": title, "status": "complete"}
    model = group_model(*absorbers, orders=orders)
    return Result(t, q, np.zeros_like(q), q_tt, names, channels, {"swing": list(labels)}, meta, model=model)


def _pair(duration=12.0, dt=1e-3):
    """With and without absorbers: a ramped order-1 tone, and order 1 + 2 + 3 residuals."""
    t = np.arange(0.0, duration + dt / 2, dt)
    ramp = np.minimum(t / 3.0, 1.0)
    w = SPEED
    without = ramp * 95.0 * np.sin(w * t)
    with_ = ramp * (0.5 * np.sin(w * t) + 4.0 * np.sin(2 * w * t + 0.3) + 1e-6 * np.sin(3 * w * t))
    return t, with_, without


def _by_gid(ax, gid):
    found = [a for a in [*ax.lines, *ax.collections] if a.get_gid() == gid]
    assert len(found) == 1, (gid, [a.get_gid() for a in [*ax.lines, *ax.collections]])
    return found[0]


def _by_label(ax, label):
    found = [line for line in ax.lines if line.get_label() == label]
    assert len(found) == 1, (label, [line.get_label() for line in ax.lines])
    return found[0]


def _hz_axis(ax):
    (sec,) = [c for c in ax.child_axes if c.get_xlabel()]
    return sec


def _check_envelope(ax, label, t, signal):
    """The step edges drawn for ``label`` contain every sample, each bound is attained by a
    sample of its bin, and the bins are one excitation period wide."""
    lower = _by_gid(ax, f"envelope-lower:{label}")
    upper = _by_gid(ax, f"envelope-upper:{label}")
    edges = np.asarray(upper.get_xdata(), float)
    lo, hi = np.asarray(lower.get_ydata(), float)[:-1], np.asarray(upper.get_ydata(), float)[:-1]
    assert upper.get_drawstyle() == "steps-post"
    assert np.allclose(np.diff(edges)[:-1], PERIOD, rtol=1e-9)
    k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(lo) - 1)
    assert np.all(lo[k] <= signal) and np.all(signal <= hi[k])
    for j in range(len(lo)):
        inside = signal[k == j]
        assert inside.max() == hi[j] and inside.min() == lo[j]
    band = _by_gid(ax, f"envelope:{label}")
    vertices = np.concatenate([path.vertices for path in band.get_paths()])
    assert vertices[:, 1].max() == pytest.approx(signal.max()) and vertices[:, 1].min() == pytest.approx(signal.min())


def test_spectrum_is_plotted_against_engine_order_with_hz_on_top():
    dt = 1e-3
    t = np.arange(0, 10 + dt / 2, dt)
    y = 10.0 * np.sin(SPEED * t) + 2.0 * np.sin(3 * SPEED * t)
    s = spectrum_of(t, y, speed=SPEED, base=1.0, steady_from=5.0, label="test signal")
    ax = s.plot(max_order=5.0)
    (line,) = ax.lines
    keep = s.order <= 5.0
    assert np.array_equal(line.get_xdata(), s.order[keep]) and np.array_equal(line.get_ydata(), s.amplitude[keep])
    peaks = np.asarray(line.get_xdata())[np.argsort(line.get_ydata())[-2:]]
    assert sorted(peaks) == pytest.approx([1.0, 3.0])  # the tones sit at their orders
    assert ax.get_xlabel().startswith("engine order") and "875 rpm" in ax.get_xlabel()
    assert ax.get_ylabel() == "amplitude [rad/s$^{2}$]"
    sec = _hz_axis(ax)
    assert sec.get_xlabel() == "frequency [Hz]"
    ax.figure.canvas.draw()
    hz_per_order = s.frequency[1] / s.order[1]  # the spectrum's own Hz of each line
    assert hz_per_order == pytest.approx(SPEED / (2 * math.pi))
    assert np.allclose(sec.get_xlim(), np.array(ax.get_xlim()) * hz_per_order)
    s.plot(ax, max_order=5.0)  # a second spectrum on the same axes adds no second Hz axis
    assert len([c for c in ax.child_axes if c.get_xlabel()]) == 1


def test_attenuation_figure_plots_the_analysis_data():
    t, with_, without = _pair()
    att = attenuation(_result(with_, t, title="synthetic rotor"), _result(without, t, title="synthetic rotor"))
    fig = att.plot()
    assert fig._suptitle.get_text() == f"synthetic rotor: rotor angular acceleration, %Att = {att.percent:.1f} %"
    titled = {ax.get_title(): ax for ax in fig.axes if ax.get_title()}
    ax_e = next(ax for title, ax in titled.items() if title.startswith("per-period max/min"))
    ax_z = titled["last 4 excitation periods"]
    ax_f = next(ax for title, ax in titled.items() if title.startswith("spectrum over the steady window"))
    for ax in (ax_e, ax_z):
        assert ax.get_xlabel() == "time [s]" and ax.get_ylabel() == "rotor acceleration [rad/s$^{2}$]"
    # envelope over the whole run: contains each signal, bounds attained
    for label, signal in (("with absorbers", with_), ("without absorbers", without)):
        _check_envelope(ax_e, label, t, signal)
    # the zoom: the actual samples of the last four order-1 periods
    keep = t >= t[-1] - 4 * PERIOD - 1e-12
    for label, signal in (("with absorbers", with_), ("without absorbers", without)):
        line = _by_label(ax_z, label)
        assert np.array_equal(line.get_xdata(), t[keep]) and np.array_equal(line.get_ydata(), signal[keep])
    # the spectra are the analysis's spectra, against order; the markers its harmonics
    top = att.band[1] * 1.1
    for label, spec in (("with absorbers", att.spectrum_with), ("without absorbers", att.spectrum_without)):
        line = _by_label(ax_f, label)
        keep = spec.order <= top
        assert np.array_equal(line.get_xdata(), spec.order[keep])
        assert np.array_equal(line.get_ydata(), spec.amplitude[keep])
    marks = _by_gid(ax_f, "harmonics:with absorbers")
    assert np.array_equal(marks.get_xdata(), [1.0, 2.0, 3.0, 4.0])  # every harmonic of order 1 in (0, 4]
    assert np.array_equal(marks.get_ydata(), att.harmonic_with)
    assert marks.get_ydata()[1] == pytest.approx(4.0, rel=1e-4)  # the synthesised order-2 residual
    assert ax_f.get_xlabel().startswith("engine order") and _hz_axis(ax_f).get_xlabel() == "frequency [Hz]"
    # the shaded steady window is the analysed one
    (window,) = [p for p in ax_e.patches if p.get_label() == "steady window (analysed)"]
    xs = window.get_path().transformed(window.get_patch_transform()).vertices[:, 0]
    assert (xs.min(), xs.max()) == pytest.approx(att.spectrum_with.window)


def test_table_lists_every_harmonic_of_the_band():
    """Orders 1 and 1.5: base order 0.5, band (0, 6]: twelve harmonics, however small."""
    dt = 1e-3
    t = np.arange(0.0, 16 + dt / 2, dt)
    w = SPEED
    without = 95.0 * np.sin(w * t) + 20.0 * np.sin(1.5 * w * t)
    with_ = 0.5 * np.sin(w * t) + 0.2 * np.sin(1.5 * w * t) + 1e-7 * np.sin(5.5 * w * t)
    att = attenuation(_result(with_, t, orders=(1.0, 1.5), band=6.0), _result(without, t, orders=(1.0, 1.5), band=6.0))
    rows = [line.split() for line in att.table().splitlines()[3:-1]]
    assert [float(r[0]) for r in rows] == pytest.approx(0.5 * np.arange(1, 13))
    by_order = {float(r[0]): r for r in rows}
    assert by_order[1.0][-1] == f"{100 * (1 - 0.5 / 95):.2f}%"
    assert by_order[1.5][-1] == f"{100 * (1 - 0.2 / 20):.2f}%"
    assert by_order[5.5][-1] == "(harmonic)" and float(by_order[5.5][2]) == pytest.approx(0.0, abs=1e-4)
    assert all(r[-1] == "(harmonic)" for o, r in by_order.items() if o not in (1.0, 1.5))


def test_swing_plot_names_the_pendula_and_draws_identical_ones_once():
    from cpva_mbs.components.morphologies import PointMassGroup, TrapezoidalGroup
    from cpva_mbs.design.trapezoidal import linear_order, paper_table2
    from cpva_mbs.plots import plot_swing

    dt = 1e-3
    t = np.arange(0.0, 6 + dt / 2, dt)
    pm = 0.09 * np.sin(SPEED * t) * np.minimum(t, 1.0)
    tz = 0.05 * np.sin(2 * SPEED * t)
    geom = paper_table2()["convergent_order2"]
    absorbers = [PointMassGroup(count=2, mass=0.5, pivot_radius=0.04, length=0.01),  # order sqrt(4) = 2
                 TrapezoidalGroup(count=3, geometry=geom, link_mass=0.0)]
    labels = ["point_mass[0].0", "point_mass[0].1", "trapezoidal[1].0"]
    run = _result(np.zeros_like(t), t, swing=np.column_stack([pm, pm, tz]), labels=labels, absorbers=absorbers,
                  title="two groups")
    fig = plot_swing(run, window=(3.0, 6.0))
    assert fig._suptitle.get_text() == "two groups: pendulum swing"
    ax_e, ax_z = fig.axes
    expected = ["pendulum 1 (PM group 0, order 2)",
                f"T group 1 representative (pendula 3–5, order {linear_order(geom):.4g})"]
    assert [line.get_label() for line in ax_z.lines] == expected  # two curves for three columns
    keep = t >= t[-1] - 4 * PERIOD - 1e-12
    for line, column in zip(ax_z.lines, (pm, tz)):
        assert np.array_equal(line.get_ydata(), column[keep])
    notes = [text.get_text() for text in fig.legends[0].get_texts()]
    assert f"{expected[0]}\n2 identical pendula (1–2), drawn once" in notes
    assert f"{expected[1]}\n3 identical pendula simulated as one, drawn once" in notes
    for label in notes[:2]:
        _check_envelope(ax_e, label, t, pm if label.startswith("pendulum 1") else tz)
    assert ax_e.get_ylabel() == ax_z.get_ylabel() == "swing angle [rad]"
    assert ax_e.get_xlabel() == ax_z.get_xlabel() == "time [s]"
    assert np.array_equal(ax_z.lines[0].get_xdata(), t[keep])
    # pendula of one group that move differently are drawn each, under their own numbers
    run = _result(np.zeros_like(t), t, swing=np.column_stack([pm, -pm, tz]), labels=labels, absorbers=absorbers)
    fig = plot_swing(run)
    assert [line.get_label() for line in fig.axes[1].lines][:2] == ["pendulum 1 (PM group 0, order 2)",
                                                                      "pendulum 2 (PM group 0, order 2)"]


def test_startup_figures_are_titled_and_label_the_phases():
    from cpva_mbs.analysis.startup import Phases, startup_metrics

    rate = 4000.0
    t = np.arange(0.0, 3.0 + 0.5 / rate, 1.0 / rate)
    speed = 40.0 + 30.0 * t  # rad/s
    angle = 40.0 * t + 15.0 * t**2
    acc1 = 300.0 * np.cos(2 * angle)
    acc2 = 60.0 * np.cos(2 * angle + 0.5)
    phases = Phases(0.5, 2.0, float(t[-1]), detected=False)
    report = startup_metrics(t, angle, (speed, acc1), (speed, acc2), 0.01 * np.sin(angle), phases)
    report.title = "synthetic driveline"
    figures = report.plot()
    titles = [fig.axes[0].get_title() for fig in figures]
    assert titles == ["synthetic driveline: speeds of the DMF primary and secondary",
                      "synthetic driveline: DMF relative angle",
                      "synthetic driveline: order-2 amplitude of the angular acceleration vs time",
                      "synthetic driveline: order-2 amplitude vs speed (markers: phase boundaries)"]
    for fig in figures[:3]:
        ax = fig.axes[0]
        a_b = _by_label(ax, "A|B at 0.500 s (given)")
        b_c = _by_label(ax, "B|C at 2.000 s (given)")
        assert list(a_b.get_xdata()) == [0.5, 0.5] and list(b_c.get_xdata()) == [2.0, 2.0]
        assert {"A: starter", "B: run-up", "C: idle"} <= {text.get_text() for text in ax.texts}
    labels = [(fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) for fig in figures]
    assert labels == [("time [s]", "speed [rpm]"), ("time [s]", "DMF relative angle [pi rad]"),
                      ("time [s]", "amplitude [rad/s$^{2}$]"), ("speed [rpm]", "amplitude [rad/s$^{2}$]")]
    speed_ax = figures[0].axes[0]
    assert np.allclose(_by_label(speed_ax, "primary").get_ydata(), speed * 30 / math.pi, rtol=1e-14, atol=0)
    relative = _by_label(figures[1].axes[0], "secondary - primary")  # the given DMF angle, in units of pi rad
    assert np.array_equal(relative.get_xdata(), t)
    assert np.allclose(relative.get_ydata(), 0.01 * np.sin(angle) / math.pi, rtol=1e-14, atol=0)
    for name, amplitude in (("primary", 300.0), ("secondary", 60.0)):
        track = report.tracks[name]
        line = _by_label(figures[2].axes[0], f"{name} order 2")
        assert np.array_equal(line.get_xdata(), track.time) and np.array_equal(line.get_ydata(), track.order(2.0))
        # the synthesised order-2 amplitudes; the chirp's speed change within a tracking
        # window leaks a little (measured 3.5e-4 of the amplitude): 1e-3
        assert np.allclose(line.get_ydata(), amplitude, rtol=1e-3)
    track = report.tracks["secondary"]
    line = _by_label(figures[3].axes[0], "secondary order 2")
    assert np.array_equal(line.get_xdata(), track.speed_rpm) and np.array_equal(line.get_ydata(), track.order(2.0))
    # the boundary markers sit on the curve at the windows nearest to the phase bounds
    marks = [m for m in figures[3].axes[0].lines if m.get_marker() in ("s", "D") and m.get_color() == line.get_color()]
    for mark, bound in zip(marks, (0.5, 2.0)):
        k = int(np.argmin(np.abs(track.time - bound)))
        assert (mark.get_xdata()[0], mark.get_ydata()[0]) == (track.speed_rpm[k], track.order(2.0)[k])


def test_study_comparison_figure_plots_the_case_curves(tmp_path):
    from cpva_mbs.workflows.studies.paper_tables import plot_comparison

    t, with_, without = _pair(duration=10.0)
    att = attenuation(_result(with_, t), _result(without, t))
    sw, so = att.spectrum_with, att.spectrum_without
    keep = sw.order <= 5.0
    np.savez(tmp_path / "case_a_curves.npz", time=t, acceleration=with_, time_without=t, acceleration_without=without,
             spectrum_order=sw.order[keep], spectrum_frequency=sw.frequency[keep],
             spectrum_amplitude=sw.amplitude[keep],
             spectrum_order_without=so.order[keep], spectrum_amplitude_without=so.amplitude[keep],
             window=np.asarray(sw.window))
    summary = {"name": "case_a", "title": "Synthetic PM model", "attenuation_percent": att.percent,
               "order_amplitudes": att.order_amplitudes()}
    fig = plot_comparison("Fig. X", [("PM", summary)], tmp_path)
    assert fig._suptitle.get_text() == "Fig. X: rotor angular acceleration"
    titled = {ax.get_title(loc="left") or ax.get_title(): ax for ax in fig.axes}
    ax_e = titled["Synthetic PM model: per-period max/min"]
    _check_envelope(ax_e, f"PM: %Att {att.percent:.1f} %", t, with_)
    _check_envelope(ax_e, "without CPVA", t, without)
    assert ax_e.get_xlabel() == "time [s]" and ax_e.get_ylabel() == "[rad/s$^2$]"
    ax_z = titled["last 4 excitation periods"]
    last = t >= t[-1] - 4 * PERIOD - 1e-12  # the samples of the last four order-1 periods
    assert ax_z.get_xlabel() == "time [s]"
    assert [(np.array_equal(line.get_xdata(), t[last]), np.array_equal(line.get_ydata(), signal[last]))
            for line, signal in zip(ax_z.lines, (without, with_))] == [(True, True)] * 2
    ax_f = next(ax for title, ax in titled.items() if title.startswith("rotor acceleration spectra"))
    line = _by_label(ax_f, "PM")
    assert np.array_equal(line.get_xdata(), sw.order[keep]) and np.array_equal(line.get_ydata(), sw.amplitude[keep])
    assert ax_f.get_xlabel().startswith("engine order") and _hz_axis(ax_f).get_xlabel() == "frequency [Hz]"
    assert ax_f.get_ylabel() == "amplitude [rad/s$^2$]"
    line = _by_label(ax_f, "without CPVA")
    assert np.array_equal(line.get_xdata(), so.order[keep]) and np.array_equal(line.get_ydata(), so.amplitude[keep])


@pytest.mark.parametrize("model_file, shown, absent", [
    ("cs_conv_order1.toml", "CS-CPVA slot path (four-bar, rollers excluded) vs circular path", "T-CPVA"),
    ("t_dive_orders12.toml", "T-CPVA vs circular path", "CS"),
])
def test_design_figures_are_titled_for_their_morphology(models_dir, tmp_path, monkeypatch, model_file, shown, absent):
    from matplotlib.figure import Figure

    import cpva_mbs as cm
    from scipy.special import ellipk

    from cpva_mbs.cli.design import _design_figures
    from cpva_mbs.design.trapezoidal import order_amplitude_curve

    saved, lines = {}, {}
    original = Figure.savefig

    def record(fig, path, *args, **kwargs):
        ax = fig.axes[0]
        saved[str(path).rsplit("/", 1)[-1]] = (ax.get_title(), [t.get_text() for t in ax.get_legend().get_texts()])
        lines[str(path).rsplit("/", 1)[-1]] = (ax.get_xlabel(), ax.get_ylabel(),
                                               {line.get_label(): (np.asarray(line.get_xdata(), float),
                                                                   np.asarray(line.get_ydata(), float))
                                                for line in ax.lines})
        return original(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    model = cm.load_model(models_dir / "cirelli_morphologies" / model_file)
    _design_figures(model, tmp_path, "m")
    title, legend = saved["m_order_vs_amplitude.png"]
    assert title == f"{model.meta.title}\norder vs amplitude: {shown}" and absent not in title
    for i, group in enumerate(model.absorbers):
        design = group.design()
        if group.morphology == "roller_slot":  # the legend gives both orders: without and with rollers
            assert any(f"n = {design.extra['linear_order_without_rollers']:.4g}; with rollers "
                       f"{design.linear_order:.4g}" in text for text in legend)
            assert saved["m_group0_slots.png"][0].startswith(model.meta.title)
        else:
            assert f"group {i}: {design.extra['configuration']} T (n = {design.linear_order:.4g})" in legend
    xlabel, ylabel, curves = lines["m_order_vs_amplitude.png"]
    assert (xlabel, ylabel) == ("equivalent swing amplitude Φ (rad)", "n(Φ)/n(0)")
    amplitude, circular = curves["circular (PM)"]
    assert np.allclose(amplitude, np.linspace(0.0, 0.4, 41), rtol=0, atol=1e-15)
    # the circular path's n(Φ)/n(0) = π / (2 K(sin(Φ/2))) (docs/theory.md §2; SciPy's K takes m = k²)
    assert np.allclose(circular, math.pi / (2 * ellipk(np.sin(amplitude / 2) ** 2)), rtol=1e-9, atol=0)
    # each group's curve is its design's order-amplitude curve, normalised by its linear order
    for i, group in enumerate(model.absorbers):
        (label,) = [k for k in curves if k.startswith(f"group {i}: ")]
        curve = order_amplitude_curve(group.geometry, amplitude)
        x, y = curves[label]
        assert np.array_equal(x, curve.amplitude) and np.allclose(y, curve.order / curve.linear_order, rtol=1e-12)
        assert y[0] == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name", ["t_conv_order1", "cs_conv_order1", "pm_order1"])
def test_group_order_of_a_stored_results_model_is_its_designs(models_dir, name, tmp_path):
    """Swing legends name each group's order from the result's model (``Result.model``, rebuilt
    from the file's record when a result is loaded): the same order the group's own design
    gives."""
    import cpva_mbs as cm
    from cpva_mbs.design.trapezoidal import linear_order
    from cpva_mbs.plots.common import group_order

    model = cm.load_model(models_dir / "cirelli_morphologies" / f"{name}.toml")
    (group,) = model.absorbers
    t = np.linspace(0.0, 1.0, 11)
    run = dataclasses.replace(_result(np.zeros_like(t), t), model=model,
                              meta={"model": model.to_dict(), "status": "complete"})
    (stored,) = cm.load_result(run.save(tmp_path / "r.npz")).model.absorbers
    expected = {"trapezoidal": lambda: linear_order(group.geometry),
                "roller_slot": lambda: group.predicted_linear_order(),
                "point_mass": lambda: math.sqrt(group.pivot_radius / group.length)}[group.morphology]()
    assert group_order(stored) == pytest.approx(expected, rel=1e-12)
    assert group_order(group) == pytest.approx(expected, rel=1e-12)
