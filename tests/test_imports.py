"""Every public module imports on its own, as the first import of a fresh interpreter."""

from __future__ import annotations

import os
import pkgutil
import subprocess
import sys

import pytest

import pendulab

MODULES = sorted(m.name for m in pkgutil.walk_packages(pendulab.__path__, "pendulab.")
                 if not m.name.rsplit(".", 1)[-1].startswith("_"))


def test_every_module_is_listed():
    assert {"pendulab.trajopt", "pendulab.dynamics.integrators", "pendulab.control.ilqr_mpc"} \
        <= set(MODULES)


@pytest.mark.parametrize("package", sorted({m for m in MODULES if m.count(".") == 1}))
def test_imports_first(package):
    """Subpackages must not depend on being imported after another (circular imports)."""
    done = subprocess.run([sys.executable, "-c", f"import {package}"], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr


def test_moved_names_stay_importable_from_their_old_packages():
    """Users' scripts import these from the packages they lived in before the layering."""
    import pendulab.contracts as contracts
    import pendulab.control as control
    import pendulab.dynamics.integrators as integrators
    import pendulab.hardware as hardware
    import pendulab.sim as sim

    assert control.Controller is contracts.Controller
    assert control.CompiledPolicy is contracts.CompiledPolicy
    assert hardware.Rig is contracts.Rig and hardware.RigState is contracts.RigState
    assert sim.step is integrators.step and sim.INTEGRATORS == ("euler", "rk4", "midpoint")
    assert sim.simulate.__module__ == "pendulab.sim.simulation"
    assert hardware.SimulatedRig.__module__ == "pendulab.hardware.simulated"
    with pytest.raises(AttributeError):
        sim.no_such_name  # noqa: B018


def test_numba_cache_folder_applies_even_if_numba_came_first(tmp_path):
    """The source-keyed cache folder must win over numba's default (``__pycache__``)."""
    code = ("import os, numba, pendulab, numba.core.config as c; "
            "assert c.CACHE_DIR == os.environ['NUMBA_CACHE_DIR'], c.CACHE_DIR; "
            "assert 'pendulab' in c.CACHE_DIR and 'numba' in c.CACHE_DIR")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PENDULAB_CACHE"] = str(tmp_path / "pendulab")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
