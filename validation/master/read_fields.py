"""Reads the master's fields.bin (format TPFIELD1, see master/README.md).

    from read_fields import read_fields
    t, fields = read_fields("results/fields.bin")   # fields["mass2.field"] -> (n_records, len)
"""
import json
import sys
from pathlib import Path

import numpy as np


def read_fields(path):
    path = Path(path)
    meta = json.loads(path.with_name("fields.json").read_text())
    raw = np.fromfile(path, dtype="<f8", offset=meta["header_bytes"])
    n = raw.size // meta["record_values"]  # complete records only
    rec = raw[: n * meta["record_values"]].reshape(n, meta["record_values"])
    out = {}
    for f in meta["fields"]:
        o = f["offset_values"]
        out[f["name"]] = rec[:, o: o + f["len"]]
    return rec[:, 0], out


if __name__ == "__main__":
    t, fields = read_fields(sys.argv[1])
    print(f"{len(t)} records, t = {t[0]} .. {t[-1]}")
    for k, v in fields.items():
        print(f"  {k}: {v.shape}")
