"""Type stubs of the native module (the Rust half of ``altruist``)."""

from os import PathLike
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ACTIVITY_NAMES: List[str]
"""Activity names, indexed by the values of ``Simulation.tasks()``."""

ROBOT_STEPS_PER_CHECK: int
"""Robot-steps between two checks for Ctrl-C while stepping."""

_Path = Union[str, PathLike[str]]

class InternalError(RuntimeError):
    """A bug inside altruist (a Rust panic), with the panic's message."""

class Scenario:
    """A complete scenario: model gains, features, robots, world, horizon.

    ``scenario["model.alpha"]`` reads a value; ``scenario.set("model.alpha", 0.4)`` (or item
    assignment) changes one with the rules and messages of ``altruist run --set``.
    """

    @staticmethod
    def builtin(name: str) -> Scenario:
        """``"extractor"``, ``"corridor"`` or ``"extractor-large"``; ``ValueError`` otherwise."""
    @staticmethod
    def builtin_names() -> List[str]: ...
    @staticmethod
    def from_toml(text: str) -> Scenario:
        """Parses TOML; ``ValueError`` with ``LINE:COLUMN: message`` when malformed or out of range."""
    def to_toml(self) -> str:
        """Every parameter as TOML that ``from_toml`` reads back unchanged."""
    def set(self, key: str, value: Union[bool, int, float, str, Sequence[Any]]) -> None:
        """Sets dotted ``key``; ``ValueError`` naming the key and what is allowed."""
    def set_robot_count(self, count: int) -> None:
        """Sets the robot count (the ``extractor-large`` world grows with it)."""
    def keys(self) -> List[str]:
        """Every key ``set`` accepts."""
    def to_dict(self) -> Dict[str, Any]: ...
    def copy(self) -> Scenario: ...
    def __getitem__(self, key: str) -> Any:
        """The value at dotted ``key``; ``KeyError`` for an unknown key."""
    def __setitem__(self, key: str, value: Any) -> None: ...
    def __contains__(self, key: str) -> bool: ...
    def __eq__(self, other: object) -> bool: ...
    @property
    def name(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def robots(self) -> int: ...

class Map:
    """A loaded map file: an occupancy grid, row 0 at the top."""

    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> Tuple[float, float]: ...
    @property
    def path(self) -> Path: ...
    def cells(self) -> npt.NDArray[np.uint8]:
        """``(height, width)``: 0 free, 1 occupied, 2 unknown; row 0 at the top."""
    def stats(self) -> Dict[str, Union[int, float]]: ...

def load_map(path: _Path, unknown_free: bool = False) -> Map:
    """ROS ``.yaml``, MovingAI ``.map``, ``.png`` or ``.pgm``; ``FileNotFoundError`` or ``ValueError``."""

class Simulation:
    """A running simulation; arrays are indexed by robot id."""

    def __init__(self, scenario: Scenario, seed: Optional[int] = None) -> None: ...
    @staticmethod
    def on_map(
        map: Union[Map, _Path],
        scenario: Optional[Scenario] = None,
        seed: Optional[int] = None,
        unknown_free: bool = False,
    ) -> Simulation:
        """The scenario (default ``extractor``) on a map file, base and mines placed automatically."""
    def step(self, n: int = 1) -> None:
        """``n`` steps, GIL released; Ctrl-C raises ``KeyboardInterrupt``."""
    @property
    def step_count(self) -> int: ...
    @property
    def robot_count(self) -> int: ...
    @property
    def scenario(self) -> Scenario: ...
    @property
    def world_size(self) -> Tuple[float, float]: ...
    def __len__(self) -> int: ...
    def set_parallel(self, parallel: bool) -> None: ...
    def positions(self) -> npt.NDArray[np.float32]:
        """``(n, 2)`` robot centres."""
    def velocities(self) -> npt.NDArray[np.float32]:
        """``(n, 2)`` last displacements."""
    def tasks(self) -> npt.NDArray[np.uint8]:
        """``(n,)`` indices into ``ACTIVITY_NAMES``."""
    def satisfaction(self) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """``(P, I)``, each ``(n,)``."""
    def emitting(self) -> npt.NDArray[np.bool_]: ...
    def energy(self) -> npt.NDArray[np.float32]: ...
    def load(self) -> npt.NDArray[np.float32]: ...
    def metrics(self) -> Dict[str, Any]: ...
    def frame(self) -> Dict[str, Any]: ...
    def surface(self) -> npt.NDArray[np.float32]:
        """``(rows, columns)`` dissatisfaction ``Z``, row 0 at the bottom."""
    def obstacles(self) -> npt.NDArray[np.bool_]:
        """``(rows, columns)``, row 0 at the bottom."""
    def snapshot_png(self, path: _Path, signal_rings: bool = True) -> None: ...
    def surface_png(self, path: _Path) -> None: ...

def experiment_names() -> List[str]: ...
def run_experiment(
    name: str,
    runs: Optional[int] = None,
    seed: int = 1,
    threads: Optional[int] = None,
    overrides: Sequence[Tuple[str, Any]] = ...,
) -> Dict[str, Any]: ...
def _panic(message: str) -> None: ...
