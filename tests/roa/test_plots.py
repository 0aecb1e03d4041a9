import numpy as np

from pendulab.design import DesignStudy, length_grid, optimize, volume_map
from pendulab.params import load
from pendulab.roa import RunSettings, lqr_closed_loop, najafi, simulation
from pendulab.viz.roa import plot_roa_slices, plot_volume_map


def test_slices_show_estimates_over_simulated_outcomes(tmp_path):
    loop = lqr_closed_loop(load("M2.1", robot="pendubot"))
    ests = [najafi(loop, 5_000, seed=0, n_verify=10), simulation(loop, 100, seed=0, n_verify=0)]
    fig = plot_roa_slices(loop, ests, n_background=60, runs=RunSettings(t_final=3.0))
    assert len(fig.axes) == 3
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("unverified" in t for t in labels) and any("converged" in t for t in labels)
    path = tmp_path / "s.png"
    plot_roa_slices(loop, ests[:1], planes=[(0, 1)], n_background=0, path=path)
    assert path.stat().st_size > 5_000


def test_volume_map_marks_the_optima(tmp_path):
    study = DesignStudy("acrobot", options={"n_samples": 2_000, "n_verify": 10})
    dmap = volume_map(study, length_grid(3), length_grid(3), progress=False)
    opt = optimize(study, max_evals=6, progress=False)
    fig = plot_volume_map([dmap], [opt])
    texts = " ".join(t.get_text() for t in fig.axes[0].get_legend().get_texts())
    assert "grid best" in texts and "CMA-ES" in texts
    assert np.isfinite(dmap.volume).all()
    plot_volume_map([dmap, dmap], path=tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 10_000
