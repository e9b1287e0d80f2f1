"""Shared by the figure scripts (plot_*.py): saving a matplotlib figure atomically."""
import os
import sys
import tempfile


def save_png_atomic(fig, path):
    """Writes `fig` to `path` as PNG through a temporary file in the same directory, renamed over
    the target, so a failed or interrupted save never leaves a partial figure."""
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix="." + os.path.basename(path) + ".tmp-", suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, format="png")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    print("wrote " + path, file=sys.stderr)
