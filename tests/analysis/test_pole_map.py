"""The pole map for the report."""

from matplotlib.figure import Figure

from hilqual.analysis.plots import pole_map

DOCUMENT = {
    "experiment": "X1", "at_s": 1.0, "period_s": 0.004,
    "modes": [{"frequency_hz": 6.0, "damping_ratio": 0.1, "s_per_s": [-3.79, 37.7], "z": [0.98, 0.15],
               "states": ["speed_a_rad_s"], "participation": [0.5], "motor_hose": "a"},
              {"frequency_hz": 0.0, "damping_ratio": 1.0, "s_per_s": [-50.0, 0.0], "z": [0.8, 0.0],
               "states": ["spool_pos"], "participation": [1.0]}],
    "margins": {"pressure_a": {"gain_margin_db": 12.0, "phase_margin_deg": 45.0, "delay_margin_s": 0.02}},
}


def _texts(fig):
    ax = fig.axes[0]
    return [t.get_text() for t in ax.texts] + [ax.get_title()]


def test_pole_map_marks_the_motor_hose_mode_and_the_margins():
    fig = pole_map(DOCUMENT)
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    texts = "\n".join(_texts(fig))
    assert "motor-hose a: 6.00 Hz" in texts
    assert "pressure_a: GM 12.0 dB, PM 45°, DM 20.0 ms" in texts
    # both members of the pair, and the real pole once
    points = sum(len(c.get_offsets()) for c in fig.axes[0].collections)
    assert points == 3


def test_a_missing_margin_is_shown_as_a_dash():
    document = dict(DOCUMENT, margins={"speed_b": {"gain_margin_db": None, "phase_margin_deg": None,
                                                    "delay_margin_s": None}})
    assert "speed_b: GM — dB, PM —°, DM — ms" in "\n".join(_texts(pole_map(document)))
