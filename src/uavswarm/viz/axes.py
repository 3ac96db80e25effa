"""Axes helpers shared by the matplotlib plots of a run."""

from __future__ import annotations

from typing import cast

from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.axes3d import Axes3D


def axes3d(fig: Figure, *where: int) -> Axes3D:
    """A 3-D subplot of ``fig`` at ``where`` (``nrows, ncols, index``) with the axes labelled
    ``x, y, z [m]``."""
    ax = cast(Axes3D, fig.add_subplot(*where, projection="3d"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return ax
