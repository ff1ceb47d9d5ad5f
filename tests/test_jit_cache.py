"""numba's cache of dfem's kernels is keyed by their source (dfem.jit_cache): an edit of a
law that a kernel inlines must not leave the old compiled kernel running."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from dfem import jit_cache

ROOT = Path(__file__).resolve().parents[1]


def test_the_key_follows_every_file_with_compiled_code(tmp_path):
    pkg = tmp_path / "dfem"
    shutil.copytree(ROOT / "dfem", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    k0 = jit_cache.source_key(pkg)
    assert k0 == jit_cache.source_key(ROOT / "dfem")
    # the Coulomb law, inlined into the contact kernel of another file
    law = pkg / "mechanics" / "kernels" / "coulomb.py"
    law.write_text(law.read_text() + "\n# an edit\n")
    k1 = jit_cache.source_key(pkg)
    assert k1 != k0
    plain = pkg / "errors.py"  # no compiled code: the kernels stay valid
    plain.write_text(plain.read_text() + "\n# an edit\n")
    assert jit_cache.source_key(pkg) == k1


def _cache_dir_seen(env) -> str:
    code = "import dfem, os; print(os.environ.get('NUMBA_CACHE_DIR', ''))"
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                       text=True, check=True, cwd=ROOT)
    return r.stdout.strip()


def test_import_points_numba_at_the_keyed_folder_unless_the_user_chose(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    seen = _cache_dir_seen(env)
    assert seen == str(tmp_path / "dfem" / "numba" / jit_cache.source_key())
    assert Path(seen).is_dir()
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    assert _cache_dir_seen(env) == str(tmp_path / "mine")
