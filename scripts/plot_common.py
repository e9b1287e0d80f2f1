"""Shared by the figure scripts (plot_*.py): their command line and saving a figure atomically."""
import json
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


def read_json_argument(argv, usage):
    """The JSON document named by argv[1] of `script IN.json OUT.png`, or None (usage printed)."""
    if len(argv) != 3:
        print(usage, file=sys.stderr)
        return None
    with open(argv[1], encoding="utf-8") as f:
        return json.load(f)
