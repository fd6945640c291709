"""A section's plots drawn with matplotlib (Agg): one SVG and one PNG per :class:`Plot`.

A line plot draws all its curves on one axis (a reference and the response together, as the
thesis's figures do), with a legend and a grid; a map plot draws its :class:`MapData` as a
coloured field with a colour bar (logarithmic colours when ``log``). Axis labels are the
plot's own, checked to carry units when the plot was made (:mod:`cosim.report.section`).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from .section import Plot, SectionError  # noqa: E402

#: Figure size [inch] and PNG resolution [dots per inch].
SIZE, DPI = (7.0, 3.6), 110


def _draw_lines(ax, plot: Plot) -> None:
    for curve in plot.curves:
        ax.plot(np.asarray(curve.x, dtype=float), np.asarray(curve.y, dtype=float),
                curve.style, label=curve.label, linewidth=1.2)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")


def _draw_map(fig, ax, plot: Plot) -> None:
    m = plot.map
    z = np.asarray(m.z, dtype=float)
    norm = None
    if m.log:
        positive = z[np.isfinite(z) & (z > 0)]
        if not positive.size:
            raise SectionError(f"plot {plot.name}: log colours need some positive finite z")
        norm = LogNorm(vmin=positive.min(), vmax=positive.max())
        z = np.where(z > 0, z, np.nan)
    mesh = ax.pcolormesh(np.asarray(m.x, dtype=float), np.asarray(m.y, dtype=float), z,
                         shading="auto", norm=norm, cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=m.z_label)
    for curve in plot.curves:  # lines over the map (a path, a boundary)
        ax.plot(np.asarray(curve.x, dtype=float), np.asarray(curve.y, dtype=float),
                curve.style, label=curve.label, color="white", linewidth=1.2)
    if plot.curves:
        ax.legend(loc="best", fontsize="small")


def render(plot: Plot, folder: Path, stem: str) -> tuple[Path, Path]:
    """Draw ``plot`` to ``folder/stem.svg`` and ``folder/stem.png``; returns both paths."""
    folder.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=SIZE, layout="constrained")
    try:
        if plot.kind == "map":
            _draw_map(fig, ax, plot)
        else:
            _draw_lines(ax, plot)
        ax.set_title(plot.title)
        ax.set_xlabel(plot.x_label)
        ax.set_ylabel(plot.y_label)
        svg, png = folder / f"{stem}.svg", folder / f"{stem}.png"
        fig.savefig(svg, metadata={"Date": None})  # no date: the same plot gives the same file
        fig.savefig(png, dpi=DPI)
    finally:
        plt.close(fig)
    return svg, png
