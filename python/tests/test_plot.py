"""Every plot renders to a PNG that is not blank; the stick figure's geometry is the model's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cpgwalk

plot = pytest.importorskip("cpgwalk.plot")
Image = pytest.importorskip("PIL.Image")


@pytest.fixture(scope="module")
def trace() -> cpgwalk.Trace:
    return cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=3.0))


def assert_not_blank(path: Path) -> None:
    img = np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)
    assert img.std() > 0.0, f"{path} is blank"
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 10, f"{path} has only {len(colours)} colours"


def test_leg_points_match_the_simulated_foot(trace: cpgwalk.Trace) -> None:
    pts = plot.leg_points(trace)
    assert np.allclose(pts.hip[:, 1], 0.18)
    assert np.allclose(pts.foot[:, 0], trace.x_foot, atol=1e-12)
    assert np.allclose(pts.foot[:, 1], trace.y_foot, atol=1e-12)
    assert np.allclose(np.hypot(*(pts.knee - pts.hip).T), 0.1)


@pytest.mark.parametrize(
    "draw",
    [
        lambda tr: plot.stick_figure(tr, every=0.2),
        lambda tr: plot.displacement([tr, tr], labels=["a", "b"]),
        lambda tr: plot.displacement(tr),
        lambda tr: plot.cpg_outputs(tr),
        lambda tr: plot.joint_angles(tr, end=2.0),
        lambda tr: plot.stick_figure(tr.to_dict(), every=0.5, settings=tr.settings),
    ],
    ids=[
        "stick_figure",
        "displacement_two",
        "displacement",
        "cpg_outputs",
        "joint_angles",
        "stick_figure_from_columns",
    ],
)
def test_plots_render(tmp_path: Path, trace: cpgwalk.Trace, draw) -> None:
    fig = draw(trace)
    path = tmp_path / "fig.png"
    fig.savefig(path, dpi=60)
    assert_not_blank(path)


def test_convergence(tmp_path: Path) -> None:
    result = cpgwalk.evolve(
        pop=8, generations=4, threads=2, seed=1, settings=cpgwalk.Settings(duration=1.0)
    )
    for source in (result, result.history, result.optimizer.history()):
        path = tmp_path / "conv.png"
        plot.convergence(source).savefig(path, dpi=60)
        assert_not_blank(path)


def test_animation_gif(tmp_path: Path) -> None:
    short = cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=1.0))
    path = tmp_path / "walk.gif"
    plot.animate(short, path, fps=10, dpi=40)
    with Image.open(path) as gif:
        assert gif.n_frames >= 10
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"), dtype=np.float64)
    assert last.std() > 0.0


def test_animation_formats(tmp_path: Path) -> None:
    short = cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=0.2))
    with pytest.raises(ValueError, match="by suffix"):
        plot.animate(short, tmp_path / "walk.avi")
    import shutil

    if shutil.which("ffmpeg") is None:
        with pytest.raises(ValueError, match="needs ffmpeg"):
            plot.animate(short, tmp_path / "walk.mp4")
    else:
        plot.animate(short, tmp_path / "walk.mp4", fps=10, dpi=40)
        assert (tmp_path / "walk.mp4").stat().st_size > 0


def test_bad_interval(trace: cpgwalk.Trace) -> None:
    with pytest.raises(ValueError, match="every = 0"):
        plot.stick_figure(trace, every=0.0)


def test_dynamics_figure_renders_and_its_geometry_is_the_model_s(tmp_path: Path) -> None:
    dynamic = cpgwalk.simulate(
        cpgwalk.Genome.example(), cpgwalk.Settings(model="dynamic", duration=2.0)
    )
    pts = plot.leg_points(dynamic)
    assert np.allclose(pts.foot[:, 0], dynamic["x_foot"], atol=1e-12)
    assert np.allclose(pts.foot[:, 1], dynamic["y_foot"], atol=1e-12)
    fig = plot.dynamics(dynamic, every=0.1)
    path = tmp_path / "dynamics.png"
    fig.savefig(path, dpi=60)
    assert_not_blank(path)
    with pytest.raises(cpgwalk.InvalidParameterError, match="f_normal"):
        plot.dynamics(cpgwalk.simulate(cpgwalk.Genome.example(), cpgwalk.Settings(duration=1.0)))
