"""Figures and movies drawn from result files (framework.plots, biofilm-ib-plot, the figure
observer).  The figures' content is checked through matplotlib's objects, not pixels."""

from __future__ import annotations

import logging
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import LineCollection, PathCollection, QuadMesh
from matplotlib.colors import to_rgba
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3DCollection
from PIL import Image

import framework
from framework import plots

PLOT = str(Path(sys.executable).with_name("biofilm-ib-plot"))
PNG = b"\x89PNG\r\n\x1a\n"
UM = 1e6

RUNS = {
    "2d": ["duration=0.01", "observers.snapshots.interval=0.005",
           "observers.snapshots.force=true"],
    "3d": ["scene=floc3d", "duration=0.004", "observers.snapshots.interval=0.002",
           "observers.snapshots.force=true"],
    "couette": ["scene=couette", "duration=0.005"],
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Each short run's folder and its result, read back from the file."""
    out = {}
    for name, overrides in RUNS.items():
        folder = tmp_path_factory.mktemp(name)
        framework.run(framework.compose([*overrides, "observers.progress=false"]),
                      outdir=folder, progress=False)
        with xr.open_dataset(folder / "result.nc") as opened:
            out[name] = (folder, opened.load())
    return out


def _gid(ax, gid, kind=None):
    found = [a for a in ax.get_children() if a.get_gid() == gid
             and (kind is None or isinstance(a, kind))]
    return found


def _one(ax, gid, kind=None):
    found = _gid(ax, gid, kind)
    assert len(found) == 1, (gid, found)
    return found[0]


def _wrapped(ds, i):
    h = float(ds.x[1] - ds.x[0])
    p = ds.position.values[i].copy()
    p[:, 0] %= ds.sizes["x"] * h
    if "y" in ds.dims:
        p[:, 1] %= ds.sizes["y"] * h
    return p


def _panels(fig):
    return [ax for ax in fig.axes if ax.get_visible() and _gid(ax, "speed")]


def _colourbar(fig, label):
    bars = [ax for ax in fig.axes if ax.get_ylabel() == label]
    assert len(bars) == 1, [ax.get_ylabel() for ax in fig.axes]
    return bars[0]


# --- panels (2D) -----------------------------------------------------------------------------
def test_panels_draw_speed_streamlines_links_particles_and_anchors(runs):
    _, ds = runs["2d"]
    fig = plots.figure(ds)
    times = ds.snapshot_time.values
    panels = _panels(fig)
    assert len(panels) == len(times) == 3
    bar = _colourbar(fig, "flow speed (mm/s)")
    formatter = bar.yaxis.get_major_formatter()
    assert formatter.get_useOffset() is False and not formatter._scientific
    legend_names = ["colony", "floc", "anchors"]
    for i, (ax, t) in enumerate(zip(panels, times, strict=True)):
        speed = np.hypot(ds.velocity_x.values[i], ds.velocity_z.values[i]) * 1e3
        mesh = _one(ax, "speed", QuadMesh)
        np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(speed.shape), speed)
        if t > 0:  # at rest at t = 0: no streamlines
            assert _gid(ax, "streamlines", LineCollection)
        links = _one(ax, "links", LineCollection)
        assert len(links.get_segments()) == int(ds.link_intact.values[i].sum())
        dots = _one(ax, "particles", PathCollection)
        np.testing.assert_allclose(dots.get_offsets(), _wrapped(ds, i) * UM)
        anchors = _one(ax, "anchors", PathCollection)
        np.testing.assert_allclose(anchors.get_offsets(), ds.anchor_position.values * UM)
        assert not anchors.get_clip_on() and ax.get_ylim()[0] < 0
        assert f"t = {t:.4g} s" in ax.get_title() and "0 broken links" in ax.get_title()
        assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x (µm)"
    assert [t.get_text() for t in panels[0].get_legend().get_texts()] == legend_names


def test_panels_pick_times_count_broken_links_and_colour_by_attached(runs):
    _, ds = runs["2d"]
    ds = ds.copy(deep=True)
    ds.link_intact.values[-1, :7] = 0
    ds.particle_attached.values[-1, :5] = 0
    fig = plots.figure(ds, times=[0.0049, 0.0101], colour="attached")
    first, last = _panels(fig)
    assert "t = 0.005 s" in first.get_title()
    assert "t = 0.01 s, 7 broken links" in last.get_title()
    assert len(_one(last, "links").get_segments()) == ds.sizes["link"] - 7
    assert [t.get_text() for t in first.get_legend().get_texts()] == ["attached", "detached",
                                                                      "anchors"]
    faces = _one(last, "particles").get_facecolors()
    attached = ds.particle_attached.values[-1].astype(bool)
    red, orange = (np.array(to_rgba(plots.ATTACHED_COLOURS[k])) for k in ("attached", "detached"))
    np.testing.assert_allclose(faces[attached, :3], np.tile(red[:3], (attached.sum(), 1)))
    np.testing.assert_allclose(faces[~attached, :3], np.tile(orange[:3], ((~attached).sum(), 1)))


def test_links_across_the_periodic_seam_stay_short(runs):
    """The network moved across x = Lx (and a few periods on, unwrapped): every link is drawn
    from its wrapped start along the minimum image, none streaks across the panel."""
    _, ds = runs["2d"]
    ds = ds.copy(deep=True)
    lx = ds.sizes["x"] * float(ds.x[1] - ds.x[0])
    ds.position.values[..., 0] += 3.5 * lx
    ds.anchor_position.values[:, 0] = (ds.anchor_position.values[:, 0] + 0.5 * lx) % lx
    fig = plots.figure(ds, times=[0.01])
    segments = np.asarray(_one(_panels(fig)[0], "links").get_segments())
    lengths = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1)
    assert lengths.max() < 4 * float(ds.attrs["d0"]) * UM
    assert np.all((segments[:, 0, 0] >= 0) & (segments[:, 0, 0] < lx * UM))
    assert np.any(segments[:, 1, 0] > lx * UM)  # some do cross the seam


# --- 3D ----------------------------------------------------------------------------------------
def test_particles3d_draw_particles_and_intact_links(runs):
    _, ds = runs["3d"]
    fig = plots.figure(ds, "particles3d", colour="body")
    axes = [ax for ax in fig.axes if isinstance(ax, Axes3D)]
    assert len(axes) == ds.sizes["snapshot_time"] == 3
    fig.draw_without_rendering()  # projects the 3D collections
    for i, ax in enumerate(axes):
        links = _one(ax, "links", Line3DCollection)
        assert len(links.get_segments()) == int(ds.link_intact.values[i].sum())
        t = float(ds.snapshot_time[i])
        assert f"t = {t:.4g} s" in ax.get_title() and "0 broken links" in ax.get_title()
        assert ax.get_xlabel() == "x (µm)" and ax.get_zlabel() == "z (µm)"
    assert [t.get_text() for t in axes[0].get_legend().get_texts()] == ["floc"]


def test_slices_cut_the_nearest_cell_centre_planes(runs):
    _, ds = runs["3d"]
    z, y = ds.z.values, ds.y.values
    fig = plots.figure(ds, "slices", slice_z=0.3 * z[-1], slice_y=0.7 * y[-1])
    k, j = int(np.argmin(np.abs(z - 0.3 * z[-1]))), int(np.argmin(np.abs(y - 0.7 * y[-1])))
    (horizontal,) = [ax for ax in fig.axes if _gid(ax, "speed")]
    (vertical,) = [ax for ax in fig.axes if _gid(ax, "force")]
    assert f"z = {z[k] * UM:.4g} µm" in horizontal.get_title()
    assert f"y = {y[j] * UM:.4g} µm" in vertical.get_title()
    speed = np.sqrt(sum(ds[f"velocity_{a}"].values[-1, k] ** 2 for a in "xyz")) * 1e3
    force = np.sqrt(sum(ds[f"force_{a}"].values[-1, :, j] ** 2 for a in "xyz"))
    for ax, gid, field in ((horizontal, "speed", speed), (vertical, "force", force)):
        mesh = _one(ax, gid, QuadMesh)
        np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(field.shape), field)
    assert _gid(horizontal, "streamlines")
    assert horizontal.get_ylabel() == "y (µm)" and vertical.get_ylabel() == "z (µm)"
    _colourbar(fig, "flow speed (mm/s)")
    _colourbar(fig, "force density (N/m³)")
    mid = plots.figure(ds, "slices")  # default: mid-height, mid-width
    titles = " ".join(ax.get_title() for ax in mid.axes)
    assert f"z = {z[len(z) // 2] * UM:.4g} µm" in titles
    assert f"y = {y[len(y) // 2] * UM:.4g} µm" in titles


# --- series, defaults, bad requests ------------------------------------------------------------
def test_series_one_axes_each_with_units(runs):
    _, ds = runs["2d"]
    ds = ds.assign(tip_displacement_x=("time", np.linspace(0, 1e-6, ds.sizes["time"]),
                                       {"units": "m"}))
    fig = plots.figure(ds, "series")
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["broken links", "detached fraction", "elastic energy (J m-1)",
                      "tip displacement x (µm)"]  # lengths in um, as in the panels
    assert fig.axes[-1].get_xlabel() == "time (s)"
    np.testing.assert_allclose(fig.axes[-1].lines[0].get_ydata(), ds.tip_displacement_x * 1e6)


def test_default_figures(runs):
    _, ds2 = runs["2d"]
    (panel,) = _panels(plots.default_figure(ds2))
    assert "t = 0.01 s" in panel.get_title()
    _, ds3 = runs["3d"]
    fig = plots.default_figure(ds3)
    assert len([ax for ax in fig.axes if isinstance(ax, Axes3D)]) == 1
    assert len([ax for ax in fig.axes if _gid(ax, "speed") or _gid(ax, "force")]) == 2
    alone = plots.default_figure(ds3.drop_vars(["force_x", "force_y", "force_z"]))
    assert [type(ax).__name__ for ax in alone.axes] == ["Axes3D"]
    _, couette = runs["couette"]
    (panel,) = _panels(plots.default_figure(couette))
    assert not _gid(panel, "particles") and not _gid(panel, "links")
    assert _gid(panel, "streamlines") and "t = 0.005 s" in panel.get_title()


@pytest.mark.parametrize("which, kwargs, text", [
    ("2d", {"kind": "particles3d"}, "needs a 3D result; this one is 2D"),
    ("2d", {"kind": "slices"}, "needs a 3D result; this one is 2D"),
    ("3d", {"kind": "panels"}, "needs a 2D result; this one is 3D"),
    ("2d", {"kind": "contour"}, "allowed are panels, particles3d, slices, series"),
    ("2d", {"colour": "red"}, "allowed are body, attached"),
    ("2d", {"times": [0.5]}, "outside the snapshots; available snapshot times: 0, 0.005, 0.01 s"),
    ("3d", {"kind": "slices", "slice_z": 1.0}, "slice_z=1 m is outside the domain, 0 to"),
    ("nosnap", {}, "no snapshots"),
    ("noforce", {"kind": "slices"}, "run with observers.snapshots.force=true"),
    ("couette", {"kind": "series", "series": ["tip_x"]}, "tip_x not in this result"),
])
def test_bad_requests_are_one_line_value_errors(runs, which, kwargs, text):
    if which == "nosnap":
        ds = runs["2d"][1].drop_dims("snapshot_time")
    elif which == "noforce":
        ds = runs["3d"][1].drop_vars(["force_x", "force_y", "force_z"])
    else:
        ds = runs[which][1]
    with pytest.raises(ValueError) as error:
        plots.figure(ds, **kwargs)
    assert text in str(error.value) and "\n" not in str(error.value)


# --- movies and the console script -------------------------------------------------------------
def _plot(*args):
    return subprocess.run([PLOT, *map(str, args)], capture_output=True, text=True, timeout=120)


def test_movie_without_ffmpeg_is_a_gif_beside_it(runs, tmp_path, monkeypatch, caplog):
    _, ds = runs["2d"]
    monkeypatch.setattr(plots, "ffmpeg", lambda: None)
    with caplog.at_level(logging.WARNING, logger="framework.plots"):
        written = plots.movie(ds, tmp_path / "flow.mp4", fps=5)
    assert written == tmp_path / "flow.gif" and not (tmp_path / "flow.mp4").exists()
    assert "instead of an MP4" in caplog.text
    with Image.open(written) as gif:
        assert gif.n_frames == ds.sizes["snapshot_time"]


def test_cli_writes_a_figure_and_a_gif_movie(runs, tmp_path):
    _, ds = runs["3d"]
    result = tmp_path / "result.nc"
    ds.to_netcdf(result)
    done = _plot(result, "--movie", tmp_path / "m.gif", "--kind", "particles3d", "-o",
                 tmp_path / "p.png", "--dpi", "60")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "p.png").read_bytes()[:8] == PNG
    with Image.open(tmp_path / "m.gif") as gif:
        assert gif.n_frames == ds.sizes["snapshot_time"] == 3
    assert plots.main([str(result), "--kind", "series", "--dpi", "60"]) == 0  # in-process
    assert (tmp_path / "series.png").read_bytes()[:8] == PNG


def test_cli_writes_an_mp4_with_ffmpeg(runs, tmp_path):
    if plots.ffmpeg() is None:
        pytest.skip("no ffmpeg (pip install imageio-ffmpeg)")
    folder, _ = runs["2d"]
    done = _plot(folder / "result.nc", "--movie", tmp_path / "m.mp4", "--dpi", "50")
    assert done.returncode == 0, done.stderr
    data = (tmp_path / "m.mp4").read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000
    assert not (tmp_path / "figure.png").exists()  # --movie alone: no figure


@pytest.mark.parametrize("args, text", [
    (["--kind", "contour"], "argument --kind: invalid choice: 'contour'"),
    (["--kind", "particles3d"], "needs a 3D result; this one is 2D"),
])
def test_cli_bad_input_is_one_line_exit_2(runs, args, text):
    folder, _ = runs["2d"]
    done = _plot(folder / "result.nc", *args)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2
    assert len(lines) == 1 and lines[0].startswith("biofilm-ib-plot: ") and text in lines[0]


def test_cli_missing_file_is_one_line_exit_2(tmp_path, capsys):
    assert plots.main([str(tmp_path / "none.nc")]) == 2
    assert capsys.readouterr().err == f"biofilm-ib-plot: {tmp_path / 'none.nc'}: no such file\n"


def test_the_observer_writes_figure_png_from_the_result(runs):
    for folder, _ in runs.values():
        assert (folder / "figure.png").read_bytes()[:8] == PNG
