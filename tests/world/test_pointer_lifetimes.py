"""Raw pointers only to a kernel's arguments (bumperlab.world.pointers).

numba frees a local array right after the last statement that names it, so a
pointer to a local array dangles while the loops that read it run (the
segfault in Dask workers, docs/decisions/009-render-speed.md). A kernel's
arguments live for the whole call: the caller holds them.
"""

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

import bumperlab

SRC = Path(bumperlab.__file__).parent
POINTER_FUNCTIONS = {"data_pointer", "aligned_pointer"}


def _name(call: ast.Call) -> str:
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""


def _functions(tree):
    return [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]


def _params(fn: ast.FunctionDef) -> list[str]:
    return [a.arg for a in fn.args.args]


def _inline(fn: ast.FunctionDef) -> bool:
    return any(isinstance(d, ast.Call) and any(k.arg == "inline" for k in d.keywords)
               for d in fn.decorator_list)


def _pointer_sites(trees):
    """(module, function, call, positions that must be arguments) of every
    call that takes a pointer, directly or through an inlined helper that
    takes pointers to its own arguments."""
    helpers = {}              # inlined helper -> argument positions it takes pointers of
    for tree in trees.values():
        for fn in _functions(tree):
            if not _inline(fn):
                continue
            params = _params(fn)
            taken = {params.index(c.args[0].id) for c in ast.walk(fn)
                     if isinstance(c, ast.Call) and _name(c) in POINTER_FUNCTIONS
                     and isinstance(c.args[0], ast.Name) and c.args[0].id in params}
            if taken:
                helpers[fn.name] = taken
    for path, tree in trees.items():
        for fn in _functions(tree):
            for call in ast.walk(fn):
                if isinstance(call, ast.Call):
                    if _name(call) in POINTER_FUNCTIONS:
                        yield path, fn, call, {0}
                    elif _name(call) in helpers:
                        yield path, fn, call, helpers[_name(call)]


def _trees():
    return {p: ast.parse(p.read_text()) for p in sorted(SRC.rglob("*.py"))
            if "_pointer" in p.read_text()}


def test_every_pointer_is_taken_to_an_argument_of_the_kernel():
    sites = list(_pointer_sites(_trees()))
    assert len(sites) >= 10           # raster, shading, textures, scene, embree
    wrong = [f"{p.relative_to(SRC)}:{c.lineno} in {fn.name}"
             for p, fn, c, positions in sites for k in positions
             if not (isinstance(c.args[k], ast.Name) and c.args[k].id in _params(fn))]
    assert wrong == []


def test_the_check_finds_a_pointer_to_a_local_array():
    tree = ast.parse("def k(n):\n    a = np.ones(n)\n    p = data_pointer(a)\n")
    (path, fn, call, positions), = _pointer_sites({Path("x.py"): tree})
    assert call.args[0].id not in _params(fn)


CHILD = """
import numpy as np, trimesh
from bumperlab.geometry import PinholeCamera, sensor_mount_pose
from bumperlab.world.raster import camera_first_hits
from bumperlab.world.scene import Material, Scene, SceneObject
ball = trimesh.creation.icosphere(subdivisions=4, radius=1.5)   # 5120 triangles
ball.apply_translation((3.0, 0.0, 0.0))
sc = Scene.from_objects([SceneObject(ball, Material("m", 0.5, 0.5))])
cam = PinholeCamera.from_focal(64, 48, 40.0)
T = sensor_mount_pose(0.0)
rays = cam.pixel_rays(1, rotation=T[:3, :3]).reshape(-1, 3)
got, ref = camera_first_hits(sc, cam, T, rays), sc.cast(T[:3, 3], rays)
same = got.material == ref.material
print(same.mean(), ref.hit.mean(), np.array_equal(got.distance[same], ref.distance[same]))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc settings")
def test_rasterised_hits_with_every_large_block_unmapped_when_freed():
    # glibc then unmaps each freed block over 64 KiB: a dangling pointer faults
    env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "65536", "PYTHONPATH": str(SRC.parent)}
    run = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         env=env, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    same, hit, exact = run.stdout.split()
    assert float(same) > 0.999 and float(hit) > 0.2 and exact == "True"
