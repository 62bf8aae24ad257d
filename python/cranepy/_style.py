"""The one style of every figure of the package (2-D and 3-D)."""

from typing import Any

# Keys: matplotlib rc names (matplotlib.rc_context types them as a Literal, RcKeyType, in recent
# versions and as str in older ones; Any fits both).
STYLE: dict[Any, Any] = {
    "figure.figsize": (7.0, 4.2),
    "figure.dpi": 120,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 10,
    "legend.frameon": False,
    "savefig.bbox": "tight",
}
