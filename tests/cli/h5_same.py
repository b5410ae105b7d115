"""h5_same.py A.h5 B.h5 [IGNORED ...]: exit 0 when every dataset and attribute of the two files
is equal, bit for bit, but those named (attributes as @path@name, datasets by path); else 1,
naming what differs."""
import sys

import h5py
import numpy as np


def contents(path):
    items = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                items[name] = obj[()]
            for key, value in obj.attrs.items():
                items[f"@{name}@{key}"] = value
        for key, value in f.attrs.items():
            items[f"@@{key}"] = value
        f.visititems(visit)
    return items


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f" and b.dtype.kind == "f":  # bit for bit, NaNs included
        return a.shape == b.shape and a.tobytes() == b.tobytes()
    return a.shape == b.shape and np.array_equal(a, b)


a, b = contents(sys.argv[1]), contents(sys.argv[2])
ignored = set(sys.argv[3:])
differ = sorted(k for k in set(a) | set(b) if k not in ignored and (k not in a or k not in b or not same(a[k], b[k])))
if differ:
    print(f"{sys.argv[1]} and {sys.argv[2]} differ in: {', '.join(differ[:10])}", file=sys.stderr)
    sys.exit(1)
