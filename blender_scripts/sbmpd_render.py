"""Headless renders of the rig's views and contact sheets of them.

Imported by export_clip.py inside Blender (`--render CAMS:FRAMES`); the PNG and contact-sheet
functions use numpy and Pillow (matplotlib's image library, python3-pil; Debian's Blender runs the
system Python, which has both) and work outside Blender too. Labels are set in matplotlib's
DejaVu Sans Mono, without antialiasing.

- render_views(scene, camera_objects, frames, out_dir, resolution, engine): one PNG per
  (camera, frame), `out_dir/<camera name>_<frame:06d>.png`.
- contact_sheet(image_paths, out_path, columns, labels): the images in a grid, each labelled
  with its camera name, written as one 8-bit RGB PNG.
- read_png(path) / write_png(path, rgb): 8-bit PNG I/O on numpy arrays (rows top to bottom).
"""

import math
import os
import re

import numpy as np

ENGINES = ("BLENDER_WORKBENCH", "BLENDER_EEVEE", "CYCLES")


def render_views(scene, camera_objects, frames, out_dir, resolution=(256, 256),
                 engine="BLENDER_WORKBENCH", cycles_samples=16):
    """Renders every camera in `camera_objects` at every scene frame in `frames`.

    scene: a bpy Scene; camera_objects: camera Objects (their names name the files); frames:
    scene frame numbers; out_dir: created if missing (absolute or relative to the working
    folder); resolution: (width, height) in pixels; engine: 'BLENDER_WORKBENCH' (default),
    'BLENDER_EEVEE' or 'CYCLES' (CPU, `cycles_samples` samples).
    Returns the absolute paths written, frame by frame, cameras in the given order within a frame.
    The scene's camera, frame, engine, resolution and output settings are restored afterwards.
    A camera whose aspect differs from the rig's keeps its projection only if `resolution` has
    the rig image's aspect ratio."""
    import bpy

    if engine not in ENGINES:
        raise ValueError("render_views: unknown engine %r (use one of %s)" % (engine, ", ".join(ENGINES)))
    out_dir = os.path.abspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    r = scene.render
    img = r.image_settings
    saved = {
        "camera": scene.camera, "frame": scene.frame_current, "engine": r.engine,
        "res": (r.resolution_x, r.resolution_y, r.resolution_percentage),
        "filepath": r.filepath, "format": img.file_format, "color_mode": img.color_mode,
        "color_depth": img.color_depth, "compression": img.compression,
        "film_transparent": r.film_transparent,
    }
    if engine == "CYCLES":
        saved["cycles"] = (scene.cycles.samples, scene.cycles.device, scene.cycles.use_denoising)
    paths = []
    try:
        r.engine = engine
        r.resolution_x, r.resolution_y = int(resolution[0]), int(resolution[1])
        r.resolution_percentage = 100
        r.film_transparent = False
        img.file_format = "PNG"
        img.color_mode = "RGB"
        img.color_depth = "8"
        img.compression = 15
        if engine == "CYCLES":
            scene.cycles.samples = int(cycles_samples)
            scene.cycles.device = "CPU"
            scene.cycles.use_denoising = False
        for f in frames:
            scene.frame_set(int(f))
            for cam in camera_objects:
                scene.camera = cam
                path = os.path.join(out_dir, "%s_%06d.png" % (cam.name, int(f)))
                r.filepath = path
                bpy.ops.render.render(write_still=True)
                if not os.path.isfile(path):
                    raise RuntimeError("render_views: Blender wrote no %s" % path)
                paths.append(path)
    finally:
        scene.camera = saved["camera"]
        r.engine = saved["engine"]
        r.resolution_x, r.resolution_y, r.resolution_percentage = saved["res"]
        r.filepath = saved["filepath"]
        img.file_format = saved["format"]
        img.color_mode = saved["color_mode"]
        img.color_depth = saved["color_depth"]
        img.compression = saved["compression"]
        r.film_transparent = saved["film_transparent"]
        if "cycles" in saved:
            scene.cycles.samples, scene.cycles.device, scene.cycles.use_denoising = saved["cycles"]
        scene.frame_set(saved["frame"])
    return paths


def paths_for_frame(image_paths, frame):
    """The render_views paths of one frame (file names ending in _<frame:06d>.png)."""
    suffix = "_%06d.png" % int(frame)
    return [p for p in image_paths if p.endswith(suffix)]


# ---------------------------------------------------------------------------------------------
# PNG I/O (8-bit greyscale, grey+alpha, RGB, RGBA), numpy arrays H x W x C, rows top to bottom.

_MODES = {1: "L", 2: "LA", 3: "RGB", 4: "RGBA"}


def write_png(path, pixels):
    """Writes an H x W x 3 (or x 4, x 2, or H x W) uint8 array as a PNG with Pillow, atomically
    (temporary file, then rename). Output bytes depend on the pixels only."""
    from PIL import Image

    a = np.ascontiguousarray(pixels, dtype=np.uint8)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    mode = _MODES[1 if a.ndim == 2 else a.shape[2]]
    path = os.path.abspath(path)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp-%d" % os.getpid()
    try:
        Image.fromarray(a, mode).save(tmp, format="PNG")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def read_png(path):
    """Reads an 8-bit PNG into an H x W x C uint8 array (C = 1, 2, 3 or 4; palette images are
    expanded to RGB, or RGBA when they carry transparency). ValueError naming the file when it is
    not a readable 8-bit PNG."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            if im.format != "PNG":
                raise ValueError("%s: not a PNG file" % path)
            if im.mode == "P":
                im = im.convert("RGBA" if "transparency" in im.info else "RGB")
            if im.mode not in _MODES.values():
                raise ValueError("%s: only 8-bit PNGs are supported (mode %s)" % (path, im.mode))
            a = np.array(im, dtype=np.uint8)
    except UnidentifiedImageError:
        raise ValueError("%s: not a PNG file" % path) from None
    return a[:, :, None] if a.ndim == 2 else a


def _load_image(path):
    """H x W x 3 uint8 from a PNG (grey expanded, alpha dropped)."""
    a = read_png(path)
    if a.shape[2] in (1, 2):
        a = np.repeat(a[:, :, :1], 3, axis=2)
    return np.ascontiguousarray(a[:, :, :3])


# ---------------------------------------------------------------------------------------------
# Contact sheets.

def label_font(pixels):
    """A font `pixels` high: matplotlib's DejaVu Sans Mono Bold, or Pillow's built-in bitmap font
    when matplotlib is missing."""
    from PIL import ImageFont

    try:
        import matplotlib

        path = os.path.join(matplotlib.get_data_path(), "fonts", "ttf", "DejaVuSansMono-Bold.ttf")
        return ImageFont.truetype(path, max(6, int(pixels)))
    except (ImportError, OSError):
        return ImageFont.load_default()


def draw_label(tile, text, scale, colour=(255, 255, 255)):
    """Draws `text` at the top-left of `tile` (H x W x 3 uint8, changed in place) on a black
    strip, the letters about 5 * scale pixels high, not antialiased (every letter pixel is
    `colour`). Clipped at the tile's border."""
    from PIL import Image, ImageDraw

    im = Image.fromarray(tile)
    draw = ImageDraw.Draw(im)
    draw.fontmode = "1"
    font = label_font(7 * scale)
    left, top, right, bottom = draw.textbbox((scale, scale), text, font=font)
    draw.rectangle((0, 0, right + scale - 1, bottom + scale - 1), fill=(0, 0, 0))
    draw.text((scale, scale), text, font=font, fill=tuple(colour))
    tile[:] = np.asarray(im)
    return tile


def label_for(path):
    """The camera name of a render_views file: its base name without `_<frame>.png`."""
    base = os.path.splitext(os.path.basename(path))[0]
    return re.sub(r"_\d+$", "", base)


def contact_sheet(image_paths, out_path, columns=8, labels=True, gap=2, background=(24, 24, 24)):
    """Composes the images (e.g. one frame from all 53 cameras) into one PNG grid.

    image_paths: PNG files, placed row by row in the given order; every tile has the first
    image's size (others are resampled, nearest neighbour); out_path: the PNG written
    (atomically); columns: tiles per row (fewer when there are fewer images); labels: draw each
    tile's camera name (label_for) at its top-left corner on a dark strip; gap: pixels between
    tiles. Returns out_path."""
    if not image_paths:
        raise ValueError("contact_sheet: no images")
    tiles = [_load_image(p) for p in image_paths]
    th, tw = tiles[0].shape[:2]
    cols = max(1, min(int(columns), len(tiles)))
    rows = int(math.ceil(len(tiles) / cols))
    sheet = np.empty((rows * th + (rows + 1) * gap, cols * tw + (cols + 1) * gap, 3), np.uint8)
    sheet[:] = background
    scale = max(1, min(th, tw) // 128)
    for i, (tile, path) in enumerate(zip(tiles, image_paths)):
        if tile.shape[:2] != (th, tw):
            yi = (np.arange(th) * tile.shape[0] // th)
            xi = (np.arange(tw) * tile.shape[1] // tw)
            tile = tile[yi][:, xi]
        r, c = divmod(i, cols)
        y0, x0 = gap + r * (th + gap), gap + c * (tw + gap)
        sheet[y0:y0 + th, x0:x0 + tw] = tile
        if labels:
            draw_label(sheet[y0:y0 + th, x0:x0 + tw], label_for(path), scale)
    return write_png(out_path, sheet)


def main(argv):
    """`python3 blender_scripts/sbmpd_render.py --out SHEET.png [--columns 8] [--no-labels]
    [--frame F] IMAGES_OR_FOLDER...`: a contact sheet from render_views files (plain Python).
    A folder contributes its <camera>_<frame:06d>.png files (contact sheets left out)."""
    import argparse

    ap = argparse.ArgumentParser(prog="sbmpd_render.py", description="contact sheet of rendered views")
    ap.add_argument("--out", required=True)
    ap.add_argument("--columns", type=int, default=8)
    ap.add_argument("--no-labels", action="store_true")
    ap.add_argument("--frame", type=int, help="keep only the renders of this frame")
    ap.add_argument("images", nargs="+", help="PNG files or folders of them")
    args = ap.parse_args(argv)
    paths = []
    for item in args.images:
        if os.path.isdir(item):
            paths += sorted(os.path.join(item, f) for f in os.listdir(item)
                            if re.search(r"_\d{6}\.png$", f) and not f.startswith("contact_sheet"))
        elif os.path.isfile(item):
            paths.append(item)
        else:
            ap.error("no such file or folder: %s" % item)
    if args.frame is not None:
        paths = paths_for_frame(paths, args.frame)
    if not paths:
        ap.error("no images")
    print(contact_sheet(paths, args.out, columns=args.columns, labels=not args.no_labels))
    return 0


if __name__ == "__main__":
    import sys

    if "--" in sys.argv:  # inside Blender: blender -b -P sbmpd_render.py -- ...
        sys.exit(main(sys.argv[sys.argv.index("--") + 1:]))
    sys.exit(main(sys.argv[1:]))
