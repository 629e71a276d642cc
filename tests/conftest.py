import importlib.util
import os
from pathlib import Path
from types import ModuleType

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"


def _script_loader(folder: Path):
    def load(name: str) -> ModuleType:
        spec = importlib.util.spec_from_file_location(name, folder / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    return load


@pytest.fixture
def experiment():
    """Load a script of ``experiments/`` by its name: they are scripts run from anywhere, not a package."""
    return _script_loader(EXPERIMENTS)


@pytest.fixture
def benchmark_script():
    """Load a script of ``benchmarks/`` by its name, as ``experiment`` does."""
    return _script_loader(ROOT / "benchmarks")


@pytest.fixture
def box_beside_post():
    """A cell with the small primitive box at (0.5, 0) and a 24 cm post (30 x 30 mm) ``offset`` (x, y) from it,
    settled: the scene in which the hand's housing, not the fingers, meets a neighbour along the jaw line."""
    from simgrasp.objects.primitives import box
    from simgrasp.objects.spec import ObjectSpec, Part
    from simgrasp.simulation import Cell

    post = ObjectSpec("post", [Part("box", size=(0.015, 0.015, 0.12), pos=(0, 0, 0.12))], mass=0.3, friction=0.8)

    def make(offset: tuple[float, float]) -> Cell:
        cell = Cell([box(), post])
        cell.set_object_pose("box", (0.5, 0.0, cell.resting_height("box")))
        cell.set_object_pose("post", (0.5 + offset[0], offset[1], cell.resting_height("post")))
        assert cell.settle(1.0)
        return cell
    return make
