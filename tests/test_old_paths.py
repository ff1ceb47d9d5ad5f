"""The module paths from before the stage subpackages still import, with a
DeprecationWarning, and give the very objects of the new paths."""

import importlib
import subprocess
import sys

import pytest

from dfem._moved import MOVED

# old module -> a name it gave
NAMES = {
    "dfem.scene": "load_scene", "dfem.build": "mesh_scene", "dfem.run": "run_scene",
    "dfem.model": "ModelBuilder", "dfem.materials": "ElasticMaterial",
    "dfem.contact": "Contacts", "dfem.contact.driver": "run_with_contacts",
    "dfem.contact.laws": "ContactLaw", "dfem.contact.softening": "softening_update",
    "dfem.solver": "Solver", "dfem.builder": "ModelBuilder", "dfem.mesh": "split_blocks",
    "dfem.blockmesh": "BlockMesh", "dfem.fem": "p1_operators",
    "dfem.kernels.step": "run_steps", "dfem.labtests.envelope": "envelope",
    "dfem.labtests.calibrate": "calibrate", "dfem.labtests.paper": "run_paper",
    "dfem.labtests.sweep": "run_tasks", "dfem.guards": "parameter_warnings",
    "dfem.standard_meshes": "regenerate",
}
NEW = {"dfem.model": "dfem.mechanics.builder", "dfem.builder": "dfem.mechanics.builder",
       "dfem.contact.softening": "dfem.mechanics.kernels.softening",
       "dfem.contact.laws": "dfem.mechanics.contact.laws"}


@pytest.mark.parametrize("old", sorted(set(NAMES) - {"dfem.scene"}))
def test_old_path_warns_and_forwards(old):
    name = NAMES[old]
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=old.replace(".", r"\.") + " moved to"):
        mod = importlib.import_module(old)
    new = importlib.import_module(NEW.get(old) or MOVED.get(old) or
                                  MOVED[old.rsplit(".", 1)[0]] + "." + old.rsplit(".", 1)[1])
    assert getattr(mod, name) is getattr(new, name)


def test_scene_is_the_package():
    import dfem.scene
    import dfem.scene.spec

    assert dfem.scene.load_scene is dfem.scene.spec.load_scene


def test_every_old_path_imports():
    """In a fresh interpreter: each old module path resolves to a module with content."""
    code = ("import importlib, warnings, dfem._moved as m\n"
            "warnings.simplefilter('ignore')\n"
            "for old in m.MOVED:\n"
            "    mod = importlib.import_module(old)\n"
            "    assert dir(mod), old\n"
            "print('ok')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr


def test_a_new_path_is_no_old_one():
    assert importlib.import_module("dfem.mechanics.solver").__name__ == "dfem.mechanics.solver"
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("dfem.no_such_module")
