from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

def simulate_crane(scenario_json: str, progress: Callable[[float], object] | None = None) -> dict[str, Any]: ...
def validate_crane(scenario_json: str) -> None: ...
def crane_dynamics(
    scenario_json: str, t: float, q: tuple[float, float] | list[float], qd: tuple[float, float] | list[float]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def crane_bodies(scenario_json: str) -> list[dict[str, Any]]: ...
def sweep_crane(
    scenario_jsons: list[str], workers: int | None = None, tables: bool = False,
    progress: Callable[[int], object] | None = None,
) -> list[dict[str, Any]]: ...
