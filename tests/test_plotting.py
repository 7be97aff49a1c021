"""Every figure function takes a matplotlib Axes, draws the data it was given, returns the Axes."""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from ridelab import plotting  # noqa: E402
from ridelab.errors import DataError, ParameterError  # noqa: E402


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


def _lines(ax):
    return {ln.get_label(): ln for ln in ax.get_lines()}


def test_time_histories_draw_the_data_and_scale_displacements(ax):
    t = np.linspace(0, 1, 11)
    out = plotting.plot_time_histories(ax, t, {"a": t ** 2, "b": -t}, "sws_front_m",
                                       window_s=(0.2, 0.4))
    assert out is ax
    lines = _lines(ax)
    np.testing.assert_allclose(lines["a"].get_ydata(), 1e3 * t ** 2)     # m -> mm
    np.testing.assert_allclose(lines["b"].get_xdata(), t)
    assert "[mm]" in ax.get_ylabel() and ax.get_xlabel() == "time [s]"
    assert len(ax.patches) == 1                                          # the shaded window


def test_psd_keeps_positive_frequencies_up_to_f_max(ax):
    f = np.linspace(0, 100, 201)
    G = 1.0 / (1 + f)
    out = plotting.plot_psd(ax, f, {"p": G}, "head_acc_m_s2", f_max_hz=50,
                            reference={"p": 2 * G})
    assert out is ax and ax.get_yscale() == "log"
    lines = _lines(ax)
    x = lines["p"].get_xdata()
    assert x.min() > 0 and x.max() == 50
    np.testing.assert_allclose(lines["p (exact)"].get_ydata(), 2 / (1 + x))
    assert lines["p (exact)"].get_color() == lines["p"].get_color()


def test_frequency_response_magnitude(ax):
    f = np.logspace(-1, 1, 5)
    H = (1 + 1j) * np.ones(5)
    plotting.plot_frequency_response(ax, f, {"L2": H}, "pitch_acc_rad_s2")
    np.testing.assert_allclose(_lines(ax)["L2"].get_ydata(), math.sqrt(2))
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"


def test_forgetting_factor_bias_convergence_and_bars(ax):
    b = np.arange(0.8, 1.0, 0.01)
    J = 1 - 0.1 * (b - 0.8)
    assert plotting.plot_forgetting_factor(ax, b, J, paper_J=J + 0.01) is ax
    np.testing.assert_allclose(_lines(ax)["paper (Table 5)"].get_ydata(), J + 0.01)
    fig, ax2 = plt.subplots()
    plotting.plot_bias_bars(ax2, ["x", "y"], {"kf": [1.0, 2.0], "akf": [0.5, float("nan")]})
    heights = sorted(p.get_height() for p in ax2.patches)
    assert heights == [0.0, 0.5, 1.0, 2.0]                               # NaN drawn as 0
    assert ax2.get_yscale() == "log"
    fig3, ax3 = plt.subplots()
    plotting.plot_convergence(ax3, [0, 1, 2], [3.0, 2.0, 1.5], mean=[4, 3, 2])
    np.testing.assert_allclose(_lines(ax3)["best"].get_ydata(), [3.0, 2.0, 1.5])
    plt.close(fig)
    plt.close(fig3)


def test_window_comparison_legend_gives_the_window_rms(ax):
    t = np.arange(0, 70, 0.01)
    a = math.sqrt(2) * 0.3 * np.sin(2 * np.pi * t)
    plotting.plot_window_comparison(ax, t, a, t, 2 * a, "hip_acc_m_s2", (50, 60))
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert labels == ["test (RMS 0.3)", "simulation (RMS 0.6)"]
    assert _lines(ax)["test (RMS 0.3)"].get_xdata().min() >= 50


def test_errors(ax):
    with pytest.raises(ParameterError, match="'ax'"):
        plotting.plot_psd("not an axes", [1, 2], {"a": [1, 2]}, "head_acc_m_s2")
    with pytest.raises(DataError, match="curve 'a' has 3 points; expected 2"):
        plotting.plot_time_histories(ax, [0, 1], {"a": [1, 2, 3]}, "head_acc_m_s2")
    with pytest.raises(ParameterError, match="'curves'"):
        plotting.plot_time_histories(ax, [0, 1], {}, "head_acc_m_s2")
    with pytest.raises(ParameterError, match="'window_s'"):
        plotting.plot_window_comparison(ax, [0, 1], [0, 1], [0, 1], [0, 1], "hip_acc_m_s2",
                                        (5, 5))
    with pytest.raises(DataError, match="has 2 points; expected 3"):
        plotting.plot_frequency_response(ax, [1, 2, 3], {"a": [1, 2]}, "head_acc_m_s2")


def test_display_scale():
    assert plotting.display_scale("dtd_rear_m") == (1e3, "mm")
    assert plotting.display_scale("force_front_n") == (1.0, "N")
