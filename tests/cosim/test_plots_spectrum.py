"""The contact spectrum figure shows the window and the harmonic the summary quotes."""

from __future__ import annotations

import numpy as np

from rotorcosim.cosim.figures import _spectrum_window
from rotorcosim.cosim.plots import spectrum_figure
from rotorcosim.cosim.results import Results


def _times(t):
    return Results(time=t, names=(), values=np.zeros((len(t), 0)))


def test_spectrum_uses_the_summary_window_and_marks_its_orders():
    t = np.linspace(0.0, 0.3, 30001)
    rows, marks, title = _spectrum_window(_times(t), {"window_s": [0.10, 0.15],
                                                      "orders": [4.0], "amplitudes": [791.3]})
    assert abs(t[rows][0] - 0.10) < 1e-12 and abs(t[rows][-1] - 0.15) < 1e-12
    assert len(t[rows]) == 5001
    assert marks == {4.0: 791.3}
    assert "0.1-0.15 s" in title and "summary" in title
    w = 1000.0
    f = 500.0 + 800.0 * np.cos(4 * w * t)
    fig = spectrum_figure(t[rows], f[rows], speed=w, marks=marks, title=title)
    ax = fig.axes[0]
    vlines = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(vlines) == 1 and vlines[0].get_xdata()[0] == 4.0
    assert [tx.get_text() for tx in ax.get_legend().get_texts()] == ["4\u03a9: 791.3 N (summary)"]
    order, amp = ax.get_lines()[0].get_data()
    assert abs(order[np.argmax(amp)] - 4.0) < 0.2  # the peak sits on the marked line


def test_without_a_summary_window_the_last_half_is_used():
    t = np.linspace(0.0, 1.0, 11)
    rows, marks, title = _spectrum_window(_times(t), None)
    assert t[rows].tolist() == t[5:].tolist() and marks is None


def test_fig9_summary_gives_the_spectrum_its_window():
    from rotorcosim.cosim.results import Results
    from rotorcosim.cosim.loading import load_scenario
    from rotorcosim.studies.fig9 import summarize

    t = np.arange(0, 30001) * 1e-5
    f = np.where(t < 0.15, 1000.0 + 800.0 * np.cos(4000.0 * t), 0.0)
    meta = {"scenario_text": load_scenario("fig9").text,
            "fmus": {"rotor": {"parameter_values": {"mass": 3.25, "unbalance_eccentricity":
                                                    1.5e-4, "speed": 1000.0}},
                     "tdb": {"parameter_values": {"whirl_phase": 0.0}}}}
    res = Results(time=t, names=("tdb.f_normal",), values=f[:, None], units=("N",),
                  metadata=meta)
    s = summarize(res)
    assert s["spectrum"]["window_s"] == s["passive"]["window_s"]
    assert np.allclose(s["spectrum"]["window_s"], [0.1, 0.15])
    assert s["spectrum"]["orders"] == [4.0]
    assert s["spectrum"]["amplitudes"] == [s["passive"]["contact_force_4x_amplitude_N"]]
    assert abs(s["passive"]["contact_force_4x_amplitude_N"] - 800.0) < 5.0
