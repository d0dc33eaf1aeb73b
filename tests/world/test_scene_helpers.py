"""The scene's helpers: rig items as scene objects, the split of ray work
into chunks, per-material arrays, and the compiled texture lookup."""

import numpy as np
import pytest
import trimesh

from bumperlab.world.build import rig_objects
from bumperlab.world.materials import material_for_surface
from bumperlab.world.scene import (Material, Scene, SceneObject, map_ray_chunks, ray_threads,
                                   set_ray_threads)
from bumperlab.world.textures import sample_texture, texture_atlas, texture_image


def test_rig_objects_one_per_item_with_its_material_and_owner(small_rig):
    rig = small_rig(x=4.0, surface="grey")
    objs = rig_objects(rig)
    assert [o.owner for o in objs] == ["A", "B", "F", "frame"]
    assert [o.material.name for o in objs] == ["rig-grey"] * 3 + ["rig-frame"]
    assert objs[0].material == material_for_surface("grey")
    for obj, item in zip(objs, rig.items):
        np.testing.assert_allclose(obj.mesh.bounds, item.to_mesh().bounds)
    assert rig_objects(None) == []


def test_map_ray_chunks_splits_large_work_in_ray_order():
    before = ray_threads()
    try:
        set_ray_threads(2)
        spans = map_ray_chunks(lambda sl: (sl.start, sl.stop), 40000)
        assert spans == [(0, 20000), (20000, 40000)]
        assert map_ray_chunks(lambda sl: (sl.start, sl.stop), 1000) == [(0, 1000)]
        # inside a chunk nothing splits again
        nested = map_ray_chunks(lambda sl: map_ray_chunks(lambda s: s.stop - s.start, 40000),
                                40000)
        assert nested == [[40000], [40000]]
        set_ray_threads(1)
        assert map_ray_chunks(lambda sl: sl.stop, 40000) == [40000]
        with pytest.raises(ValueError):
            set_ray_threads(0)
    finally:
        set_ray_threads(before)


def test_material_array_indexes_hits_with_zero_for_a_miss():
    def box(x, albedo):
        mesh = trimesh.creation.box(extents=(0.2, 1.0, 1.0),
                                    transform=trimesh.transformations.translation_matrix((x, 0, 0)))
        return SceneObject(mesh, Material(f"m{albedo}", albedo=albedo, ir_albedo=albedo / 2))

    scene = Scene.from_objects([box(3.0, 0.3), box(5.0, 0.7)])
    assert scene.material_array("albedo").tolist() == [0.3, 0.7, 0.0]
    assert scene.material_array("ir_albedo").tolist() == [0.15, 0.35, 0.0]
    hits = scene.cast(np.zeros(3), np.array([[1.0, 0, 0], [0, 1.0, 0]]))
    assert scene.material_array("albedo")[hits.material].tolist() == [0.3, 0.0]


@pytest.mark.parametrize("name", ["concrete", "tiles"])
def test_sample_texture_reads_the_planted_texel_on_each_projection(name):
    data, offsets, sizes = texture_atlas((name,))
    img = texture_image(name)
    scale = 2.0
    for i, j in ((3, 7), (100, 411), (500, 2)):
        a = (j + 0.5) / 512 * scale          # texel centres: no interpolation
        b = (i + 0.5) / 512 * scale
        cases = ((a, -b, 0.3, 0.0, 0.0, 1.0),    # floor: s = x, t = −y
                 (0.3, -a, -b, 1.0, 0.0, 0.0),   # wall facing x: s = −y, t = −z
                 (a, 0.3, -b, 0.0, -1.0, 0.0))   # wall facing y: s = x, t = −z
        for px, py, pz, nx, ny, nz in cases:
            v = sample_texture(data, offsets, sizes, 0, px, py, pz, nx, ny, nz, scale, 0.0, 1.0)
            assert v == pytest.approx(float(img[i, j]), abs=1e-5)
            half = sample_texture(data, offsets, sizes, 0, px, py, pz, nx, ny, nz, scale, 0.0,
                                  0.5)
            assert half == pytest.approx(1.0 + 0.5 * (float(img[i, j]) - 1.0), abs=1e-5)
    # a footprint far larger than the image reads its 1x1 mip level: the mean, 1
    far = sample_texture(data, offsets, sizes, 0, 0.1, 0.2, 0.0, 0.0, 0.0, 1.0, scale, 50.0, 1.0)
    assert far == pytest.approx(1.0, abs=1e-5)



_FORKED_POOL_SCRIPT = """
from concurrent.futures import ProcessPoolExecutor
from bumperlab.world.scene import map_ray_chunks, set_ray_threads
set_ray_threads(2)
def spans(_):
    return map_ray_chunks(lambda sl: (int(sl.start), int(sl.stop)), 40000)
if __name__ == "__main__":
    for _ in range(3):     # the parent's pool exists and has worked
        map_ray_chunks(lambda sl: sum(range(10 ** 5)), 40000)
    with ProcessPoolExecutor(max_workers=2) as pool:     # forks, as the demo's does
        print(list(pool.map(spans, range(2))))
"""


def test_processes_forked_after_the_ray_pool_exists_still_map_chunks(tmp_path):
    """The demo's process pool forks; a child inherited the parent's ray pool
    without its threads and waited for them forever (measured: the script
    below hung until killed). Run in its own interpreter, with a time limit."""
    import subprocess
    import sys

    script = tmp_path / "forked.py"
    script.write_text(_FORKED_POOL_SCRIPT)
    try:
        r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                           timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("a forked worker hung on the inherited ray pool")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str([[(0, 20000), (20000, 40000)]] * 2)


def test_the_scene_module_re_exports_the_thread_helpers():
    from bumperlab.world import scene, threads

    assert (scene.map_ray_chunks, scene.ray_threads, scene.set_ray_threads) == (
        threads.map_ray_chunks, threads.ray_threads, threads.set_ray_threads)
