"""The package layout: the public names of 0.1 stay where they were, the folders mirror the
paper, and no two modules share a base name."""

import importlib
import pkgutil
from collections import Counter
from pathlib import Path

import pytest

import aimc

#: The public names as they were before the core was grouped by role (aimc 0.1.0).
PUBLIC = {
    "aimc": "AIMC ARX ARXEstimator AdaptiveFilterLaw DelayedTF DiscreteIMCDesign Disturbance "
            "FOPTD Factorization IMC IMCDesign InstrumentalVariableARX LoopMargins MRAC PID "
            "PIDGains RecursiveLeastSquares SOPTD SimulationError SimulationResult UltimatePoint "
            "ZieglerNicholsGains amigo_pi amigo_pid design_imc design_imc_discrete factorize "
            "filter_tf imc_pi imc_pid loop_margins phase robust_lambda simc_pi simc_pid simulate "
            "step_at ultimate_point ziegler_nichols",
    "aimc.uav": "Aircraft AircraftParams LinearModel TrimPoint Wind linearize load_params modes "
                "short_period stall_speed trim",
    "aimc.autoland": "Autopilot AutopilotDesign LandingResult StandardTrack design_autopilot fly "
                     "touchdown_metrics",
    "aimc.controllers": "AIMC IMC MRAC PID",
}


@pytest.mark.parametrize("module", sorted(PUBLIC))
def test_public_names_stay_importable_where_they_were(module):
    mod = importlib.import_module(module)
    for name in PUBLIC[module].split():
        assert name in mod.__all__, name
        assert getattr(mod, name) is not None


def test_nonlinear_plant_lives_in_sim():
    from aimc.sim import NonlinearPlant  # in 0.1 it was aimc.plants.NonlinearPlant
    assert "NonlinearPlant" in aimc.__all__
    assert aimc.NonlinearPlant is NonlinearPlant


def test_core_folders_and_unique_module_names():
    root = Path(aimc.__file__).parent
    for folder in ("models", "design", "adaptation", "controllers", "sim", "uav", "autoland",
                   "campaigns", "experiments"):
        assert (root / folder / "__init__.py").is_file(), folder
    flat = sorted(p.stem for p in root.glob("*.py") if p.stem != "__init__")
    assert flat == ["_cache", "_checks", "_jit", "cli"]  # the core lives in the folders
    names = [info.name.rsplit(".", 1)[-1]
             for info in pkgutil.walk_packages([str(root)], prefix="aimc.") if not info.ispkg]
    assert not [n for n, c in Counter(names).items() if c > 1]


def test_subpackage_all_names_exist():
    for module in ("aimc.models", "aimc.design", "aimc.adaptation", "aimc.sim"):
        mod = importlib.import_module(module)
        for name in mod.__all__:
            assert hasattr(mod, name), (module, name)
