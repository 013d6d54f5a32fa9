"""The figures as a designer reads them: no legend covers data, few colours to tell apart,
and coinciding curves share one legend entry.

The overlap check draws each figure and tests, in display coordinates, every point of every
line (segments subdivided), every bar and every filled band of every axes against the box
of every legend of the figure.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import reentry_mc as rm  # noqa: E402
from reentry_mc.plots import montecarlo as mcp  # noqa: E402
from reentry_mc.plots.paper import coefficient_figures  # noqa: E402

#: Points per line segment in the overlap check.
SUBDIVIDE = 20


def _line_points(line) -> np.ndarray:
    xy = np.asarray(line.get_xydata(), dtype=float)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) == 0:
        return np.empty((0, 2))
    disp = line.get_transform().transform(xy)
    if len(disp) == 1:
        return disp
    t = np.linspace(0.0, 1.0, SUBDIVIDE, endpoint=False)
    seg = disp[:-1, None, :] + (disp[1:] - disp[:-1])[:, None, :] * t[None, :, None]
    return np.vstack([seg.reshape(-1, 2), disp[-1:]])


def legend_overlaps(fig) -> list[str]:
    """What each legend of ``fig`` covers: '<legend> covers <artist> of axes k'."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    found = []
    for leg in legends:
        box = leg.get_window_extent(renderer)
        grid = np.array(
            [(x, y) for x in np.linspace(box.x0 + 1, box.x1 - 1, 12) for y in np.linspace(box.y0 + 1, box.y1 - 1, 6)]
        )
        for k, ax in enumerate(fig.axes):
            clip = ax.get_window_extent(renderer)
            for line in ax.get_lines():
                if not line.get_visible():
                    continue
                pts = _line_points(line)
                inside = (
                    (pts[:, 0] > box.x0)
                    & (pts[:, 0] < box.x1)
                    & (pts[:, 1] > box.y0)
                    & (pts[:, 1] < box.y1)
                    & (pts[:, 0] >= clip.x0)
                    & (pts[:, 0] <= clip.x1)
                    & (pts[:, 1] >= clip.y0)
                    & (pts[:, 1] <= clip.y1)
                )
                if inside.any():
                    found.append(f"legend covers line {line.get_label()!r} of axes {k}")
            for art in list(ax.collections) + list(ax.patches):
                if not art.get_visible():
                    continue
                paths = art.get_paths() if hasattr(art, "get_paths") else [art.get_path()]
                tr = art.get_transform()
                for p in paths:
                    if len(p.vertices) == 0:
                        continue
                    hit = p.contains_points(grid, transform=tr)
                    inside_axes = (
                        (grid[:, 0] >= clip.x0)
                        & (grid[:, 0] <= clip.x1)
                        & (grid[:, 1] >= clip.y0)
                        & (grid[:, 1] <= clip.y1)
                    )
                    if (hit & inside_axes).any():
                        found.append(f"legend covers {type(art).__name__} {art.get_label()!r} of axes {k}")
                        break
    return found


def test_the_overlap_check_finds_a_legend_on_a_line():
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0.95, 0.95], label="high")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left")
    assert legend_overlaps(fig)
    plt.close(fig)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0.05, 0.05], label="low")
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left")
    assert legend_overlaps(fig) == []
    plt.close(fig)


def _aligned(t_end, peak, rng):
    t = np.linspace(-120.0, 0.0, 400)
    p = 90.0 * np.exp(-(((t + 120) / 25.0) ** 2)) * (1 + 0.3 * np.sin(t * 2)) + rng.uniform(0, 1)
    q = np.abs(5 * np.sin(t)) + peak * 0.2 * (t > -60)
    r = peak / (1 + np.exp(-(t + 65) / 5.0))
    return pd.DataFrame({"t_to_deploy_s": t, "abs_p_dps": np.abs(p), "abs_q_dps": q, "abs_r_dps": r})


@pytest.fixture(scope="module")
def worst():
    rng = np.random.default_rng(3)
    return {s: _aligned(0.0, 200.0 - 5 * k, rng) for k, s in enumerate(range(100, 110))}, _aligned(0.0, 70.0, rng)


def test_worst_histories_legend_covers_no_data_and_few_colours(worst):
    hist, nominal = worst
    fig = mcp.worst_histories(hist, nominal)
    assert legend_overlaps(fig) == []
    colours = set()
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_label().startswith("_") and line.get_label() != "_nolegend_":
                continue
            rgb = mcolors.to_rgb(line.get_color())
            if max(rgb) - min(rgb) > 0.05:  # not a grey or black
                colours.add(rgb)
    assert 1 <= len(colours) <= 3, colours
    labels = [
        t.get_text()
        for leg in fig.legends + [a.get_legend() for a in fig.axes if a.get_legend()]
        for t in leg.get_texts()
    ]
    assert len(labels) <= 5 and "sample 100 (worst 1)" in labels
    plt.close(fig)


def test_envelope_legend_covers_no_data(worst):
    hist, nominal = worst
    t = nominal["t_to_deploy_s"]
    bands = pd.DataFrame({"t_to_deploy_s": t})
    for c in ("abs_p_dps", "abs_q_dps", "abs_r_dps"):
        stack = np.vstack([h[c] for h in hist.values()])
        bands[f"{c}_lo"], bands[f"{c}_median"], bands[f"{c}_hi"] = stack.min(0), np.median(stack, 0), stack.max(0)
    bands.attrs.update(lo=1.0, hi=99.0, samples=10, axis="t_to_deploy_s", min_fraction=0.9)
    fig = mcp.envelope(bands, nominal)
    assert legend_overlaps(fig) == []
    plt.close(fig)


def test_distribution_and_convergence_legends_cover_no_data():
    from reentry_mc.stats.tables import running_percentile

    rng = np.random.default_rng(5)
    x = np.abs(rng.normal(60, 20, 400))
    fig = mcp.yaw_rate_distribution(x, (99.0, float(np.percentile(x, 99)), 100.0, 130.0))
    assert legend_overlaps(fig) == []
    plt.close(fig)
    fig = mcp.convergence(running_percentile(x, 99.0), q=99.0)
    assert legend_overlaps(fig) == []
    plt.close(fig)


def test_coinciding_curves_share_one_legend_entry():
    """The paper vehicle's C_m about the c.g. is the same at every Mach number of the table:
    one entry for the 8 coinciding curves; C_N differs with Mach: one entry each."""
    v = rm.Vehicle.paper()
    tables = rm.aero.coefficient_tables(v)
    cm = tables["C_m"]
    spread = np.ptp(cm.to_numpy(), axis=1).max()
    assert spread < 1e-3 * np.ptp(cm.to_numpy())  # they do coincide (the table's own numbers)
    figs = coefficient_figures(tables, x_cg_trim_m=v.derived["x_cg_trim_m"], length_m=v.derived["length_m"])
    leg = figs["C_m"].legends[0] if figs["C_m"].legends else figs["C_m"].axes[0].get_legend()
    assert [t.get_text() for t in leg.get_texts()] == [f"M {cm.columns[0][2:]}-{cm.columns[-1][2:]}"]
    legn = figs["C_N"].legends[0] if figs["C_N"].legends else figs["C_N"].axes[0].get_legend()
    assert len(legn.get_texts()) == len(tables["C_N"].columns)
    for name, fig in figs.items():
        assert legend_overlaps(fig) == [], name
        plt.close(fig)


def test_groups_of_coinciding_columns():
    from reentry_mc.plots.paper import coinciding_groups

    alpha = np.linspace(0, 180, 37)
    base = np.sin(np.radians(alpha))
    t = pd.DataFrame(
        {"M=0.2": base, "M=0.5": base + 1e-6, "M=0.8": base, "M=1.2": 2 * base, "M=2": base},
        index=alpha,
    )
    # consecutive coinciding columns merge; a later equal column after a different one does not
    assert coinciding_groups(t) == [["M=0.2", "M=0.5", "M=0.8"], ["M=1.2"], ["M=2"]]


def test_replay_plot_legend_and_event_names_cover_no_data():
    t = np.linspace(500.0, 640.0, 500)
    h = pd.DataFrame(
        {"sample": 7, "t_s": t, "p_dps": 90 * np.exp(-(t - 500) / 30), "q_dps": np.sin(t), "r_dps": t - 500}
    )
    row = {"status": "ok", "r_deploy_dps": 140.0, "t_spin_stop_s": 540.0, "t_maxq_s": 550.0, "t_subsonic_s": 565.0}
    row["t_deploy_s"] = 640.0
    fig = mcp.replay_rates(h, row, h.assign(p_dps=80.0), title="sample 7")
    assert legend_overlaps(fig) == []
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    # no text (event names included) lies inside a panel
    for ax in fig.axes[:3]:
        box = ax.get_window_extent(renderer)
        for txt in ax.texts:
            assert not box.overlaps(txt.get_window_extent(renderer)), txt.get_text()
    plt.close(fig)
