"""Writing files whole or not at all: a temporary file in the same folder, renamed into place."""

import os
import shutil
import tempfile


def write_text_atomic(path, text, mode=0o644):
    """Writes `text` (LF line ends) to `path` through a temporary sibling renamed over it, so a
    reader never sees a partial file and a failure leaves no output."""
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=d)
    try:
        with os.fdopen(fd, "w", newline="\n") as f:
            f.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def copy_file_atomic(src, dst):
    """Copies `src` to `dst` through a temporary sibling renamed over it (any bytes, e.g. a PNG)."""
    d = os.path.dirname(os.path.abspath(dst))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(dst) + ".", suffix=".tmp", dir=d)
    os.close(fd)
    try:
        shutil.copyfile(src, tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, dst)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
