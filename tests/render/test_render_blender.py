"""blender_scripts/sbmpd_render.py inside Blender: a cube, two cameras, two frames.

Run: blender -b --factory-startup --python-exit-code 1 -P test_render_blender.py -- SOURCE_DIR WORK_DIR
Raises (exit 1) on failure."""

import os
import shutil
import sys
import tempfile

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
SOURCE, WORK = os.path.abspath(argv[0]), os.path.abspath(argv[1])
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import numpy as np  # noqa: E402

import sbmpd_render  # noqa: E402

# a folder of its own per run: several ctest runs may share one build tree
os.makedirs(WORK, exist_ok=True)
WORK = tempfile.mkdtemp(prefix="run-", dir=WORK)

# a fresh scene: a cube that moves between frames 1 and 2, two cameras, a sun
for ob in list(bpy.data.objects):
    bpy.data.objects.remove(ob, do_unlink=True)
scene = bpy.context.scene
bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0, 0, 0))
cube = bpy.context.object
cube.location = (0, 0, 0)
cube.keyframe_insert("location", frame=1)
cube.location = (0.6, 0, 0)
cube.keyframe_insert("location", frame=2)
cams = []
for name, loc, rot in (("cam_front", (0, -4, 0), (1.5708, 0, 0)), ("cam_top", (1.0, 0.5, 4), (0, 0, 0))):
    data = bpy.data.cameras.new(name)
    ob = bpy.data.objects.new(name, data)
    scene.collection.objects.link(ob)
    ob.location, ob.rotation_euler = loc, rot
    cams.append(ob)
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
scene.collection.objects.link(sun)
scene.camera = cams[0]
scene.render.resolution_x, scene.render.resolution_y = 2048, 2048
scene.frame_set(1)

paths = sbmpd_render.render_views(scene, cams, [1, 2], os.path.join(WORK, "renders"),
                                  resolution=(64, 48))
expected = [os.path.join(WORK, "renders", n) for n in
            ("cam_front_000001.png", "cam_top_000001.png", "cam_front_000002.png", "cam_top_000002.png")]
assert paths == expected, paths
# settings restored
assert (scene.render.resolution_x, scene.render.resolution_y) == (2048, 2048)
assert scene.camera == cams[0] and scene.frame_current == 1
assert scene.render.engine == "BLENDER_EEVEE", scene.render.engine  # factory default

imgs = {}
for p in paths:
    a = sbmpd_render.read_png(p)   # our reader (Pillow) on Blender's own PNGs (filtered rows)
    im = bpy.data.images.load(os.path.abspath(p), check_existing=False)  # Blender's loader
    w, h = im.size
    buf = np.empty(w * h * im.channels, np.float32)
    im.pixels.foreach_get(buf)
    b = np.clip(np.round(buf.reshape(h, w, im.channels)[::-1] * 255.0), 0, 255).astype(np.uint8)
    bpy.data.images.remove(im)
    assert a.shape == (48, 64, 3), (p, a.shape)
    assert np.array_equal(a[:, :, :3], b[:, :, :3]), p
    imgs[os.path.basename(p)] = a.astype(int)
front1 = imgs["cam_front_000001.png"]
# the cube is in the middle of the front view, not in its corner
assert np.abs(front1[24, 32] - front1[2, 2]).sum() > 30, (front1[24, 32], front1[2, 2])
# it moved between the frames
assert np.abs(imgs["cam_front_000002.png"] - front1).sum() > 1000
# the two cameras see different images
assert np.abs(imgs["cam_top_000001.png"] - front1).sum() > 1000

# Cycles, tiny
cy = sbmpd_render.render_views(scene, cams[:1], [1], os.path.join(WORK, "cycles"),
                               resolution=(32, 32), engine="CYCLES", cycles_samples=4)
assert sbmpd_render.read_png(cy[0]).shape == (32, 32, 3)
assert scene.render.engine == "BLENDER_EEVEE"

# contact sheet of frame 1
sheet = sbmpd_render.contact_sheet(sbmpd_render.paths_for_frame(paths, 1),
                                   os.path.join(WORK, "sheet.png"), columns=8)
s = sbmpd_render.read_png(sheet)
assert s.shape == (48 + 4, 2 * 64 + 6, 3), s.shape
assert (s == 255).all(axis=2).sum() > 20  # white label pixels
shutil.rmtree(WORK, ignore_errors=True)
print("test_render_blender: OK (%d renders, sheet %dx%d)" % (len(paths), s.shape[1], s.shape[0]))
