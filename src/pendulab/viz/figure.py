"""The one way figures are finished: laid out, then saved (PNG) and closed given a path."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["finish"]


def finish(fig: Figure, path: str | os.PathLike | None = None, dpi: int = 110) -> Figure:
    """Lay out ``fig``; with ``path``, save it and close it. Returns the figure."""
    fig.tight_layout()
    if path is not None:
        fig.savefig(Path(path), dpi=dpi)
        plt.close(fig)
    return fig
