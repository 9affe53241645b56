"""Headless renders of the rig's views and contact sheets of them.

Imported by export_clip.py inside Blender (`--render CAMS:FRAMES`); the PNG and contact-sheet
functions are plain Python + numpy + zlib and work outside Blender too (no PIL needed).

- render_views(scene, camera_objects, frames, out_dir, resolution, engine): one PNG per
  (camera, frame), `out_dir/<camera name>_<frame:06d>.png`.
- contact_sheet(image_paths, out_path, columns, labels): the images in a grid, each labelled
  with its camera name, written as one 8-bit RGB PNG.
- read_png(path) / write_png(path, rgb): 8-bit PNG I/O on numpy arrays (rows top to bottom).
"""

import math
import os
import re
import struct
import zlib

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
# PNG I/O (8-bit greyscale, grey+alpha, RGB, RGBA; non-interlaced), numpy arrays H x W x 3|4.

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def write_png(path, pixels):
    """Writes an H x W x 3 (or x 4, or H x W) uint8 array as a PNG (filter 0, zlib level 6),
    atomically (temporary file, then rename). Output bytes depend on the pixels only."""
    a = np.ascontiguousarray(pixels, dtype=np.uint8)
    if a.ndim == 2:
        a = a[:, :, None]
    h, w, c = a.shape
    colour_type = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    raw = np.concatenate([np.zeros((h, 1), np.uint8), a.reshape(h, w * c)], axis=1).tobytes()

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + \
            struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    data = _PNG_SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0)) + \
        chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    path = os.path.abspath(path)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp-%d" % os.getpid()
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)
    return path


def read_png(path):
    """Reads an 8-bit non-interlaced PNG into an H x W x C uint8 array (C = 1, 2, 3 or 4;
    palette images are expanded to RGB)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != _PNG_SIGNATURE:
        raise ValueError("%s: not a PNG file" % path)
    pos, idat, palette = 8, [], None
    w = h = depth = ctype = interlace = None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            palette = np.frombuffer(body, np.uint8).reshape(-1, 3)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if depth != 8 or interlace:
        raise ValueError("%s: only 8-bit non-interlaced PNGs are supported" % path)
    c = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype]
    raw = np.frombuffer(zlib.decompress(b"".join(idat)), np.uint8)
    stride = w * c
    rows = raw.reshape(h, stride + 1)
    out = np.zeros((h, stride), np.uint8)
    prev = np.zeros(stride, np.int32)
    for y in range(h):
        ft = rows[y, 0]
        line = rows[y, 1:].astype(np.int32)
        if ft == 0:
            cur = line
        elif ft == 1:  # Sub: a running sum per channel
            cur = (np.cumsum(line.reshape(w, c), axis=0) & 255).reshape(stride)
        elif ft == 2:
            cur = (line + prev) & 255
        elif ft == 3:
            cur = line.copy()
            for x in range(stride):
                left = cur[x - c] if x >= c else 0
                cur[x] = (cur[x] + ((left + prev[x]) >> 1)) & 255
        elif ft == 4:
            cur = line.copy()
            pl = prev.tolist()
            cl = cur.tolist()
            for x in range(stride):
                a = cl[x - c] if x >= c else 0
                b = pl[x]
                cc = pl[x - c] if x >= c else 0
                p = a + b - cc
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - cc)
                pred = a if (pa <= pb and pa <= pc) else (b if pb <= pc else cc)
                cl[x] = (cl[x] + pred) & 255
            cur = np.array(cl, np.int32)
        else:
            raise ValueError("%s: bad PNG filter type %d" % (path, ft))
        out[y] = cur
        prev = cur
    img = out.reshape(h, w, c)
    if ctype == 3:
        img = palette[img[:, :, 0]]
    return img


def _load_image(path):
    """H x W x 3 uint8 from a PNG: Blender's loader inside Blender, read_png outside."""
    try:
        import bpy
    except ImportError:
        bpy = None
    if bpy is not None:
        im = bpy.data.images.load(os.path.abspath(path), check_existing=False)
        try:
            w, h = im.size
            ch = im.channels
            buf = np.empty(w * h * ch, np.float32)
            im.pixels.foreach_get(buf)
        finally:
            bpy.data.images.remove(im)
        a = buf.reshape(h, w, ch)[::-1]
        a = np.clip(np.round(a * 255.0), 0, 255).astype(np.uint8)
    else:
        a = read_png(path)
    if a.shape[2] in (1, 2):
        a = np.repeat(a[:, :, :1], 3, axis=2)
    return np.ascontiguousarray(a[:, :, :3])


# ---------------------------------------------------------------------------------------------
# Contact sheets.

# A 3 x 5 pixel font: each glyph is 5 rows of 3 bits (MSB = left column).
_FONT = {
    "0": (7, 5, 5, 5, 7), "1": (2, 6, 2, 2, 7), "2": (7, 1, 7, 4, 7), "3": (7, 1, 7, 1, 7),
    "4": (5, 5, 7, 1, 1), "5": (7, 4, 7, 1, 7), "6": (7, 4, 7, 5, 7), "7": (7, 1, 1, 2, 2),
    "8": (7, 5, 7, 5, 7), "9": (7, 5, 7, 1, 7),
    "A": (2, 5, 7, 5, 5), "B": (6, 5, 6, 5, 6), "C": (3, 4, 4, 4, 3), "D": (6, 5, 5, 5, 6),
    "E": (7, 4, 6, 4, 7), "F": (7, 4, 6, 4, 4), "G": (3, 4, 5, 5, 3), "H": (5, 5, 7, 5, 5),
    "I": (7, 2, 2, 2, 7), "J": (1, 1, 1, 5, 2), "K": (5, 5, 6, 5, 5), "L": (4, 4, 4, 4, 7),
    "M": (5, 7, 7, 5, 5), "N": (6, 5, 5, 5, 5), "O": (2, 5, 5, 5, 2), "P": (6, 5, 6, 4, 4),
    "Q": (2, 5, 5, 6, 3), "R": (6, 5, 6, 5, 5), "S": (3, 4, 2, 1, 6), "T": (7, 2, 2, 2, 2),
    "U": (5, 5, 5, 5, 7), "V": (5, 5, 5, 5, 2), "W": (5, 5, 7, 7, 5), "X": (5, 5, 2, 5, 5),
    "Y": (5, 5, 2, 2, 2), "Z": (7, 1, 2, 4, 7),
    "_": (0, 0, 0, 0, 7), "-": (0, 0, 7, 0, 0), ".": (0, 0, 0, 0, 2), " ": (0, 0, 0, 0, 0),
    ":": (0, 2, 0, 2, 0), "/": (1, 1, 2, 4, 4),
}


def draw_text(img, text, x, y, scale=2, colour=(255, 255, 255)):
    """Draws `text` (upper-cased; unknown characters as '?' boxes) into img at (x, y) = the
    top-left corner, in the 3 x 5 font scaled by `scale`. Clipped at the image border."""
    h, w = img.shape[:2]
    cx = x
    for ch in text.upper():
        glyph = _FONT.get(ch, (7, 5, 5, 5, 7))
        for row, bits in enumerate(glyph):
            for col in range(3):
                if bits & (4 >> col):
                    y0, x0 = y + row * scale, cx + col * scale
                    y1, x1 = min(h, y0 + scale), min(w, x0 + scale)
                    if y0 < h and x0 < w and y1 > 0 and x1 > 0:
                        img[max(0, y0):y1, max(0, x0):x1] = colour
        cx += 4 * scale
    return img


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
            text = label_for(path)
            strip_h = 5 * scale + 2 * scale
            strip_w = min(tw, len(text) * 4 * scale + scale)
            sheet[y0:y0 + strip_h, x0:x0 + strip_w] = (0, 0, 0)
            draw_text(sheet[y0:y0 + th, x0:x0 + tw], text, scale, scale, scale)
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
