#!/usr/bin/python3
"""Stores the output of a solver run as reference results for a comparison test.

usage: scripts/store_reference.py RUN_DIR DEST_DIR

Copies RUN_DIR/summary.json to DEST_DIR and writes DEST_DIR/results.h5, a copy of
RUN_DIR/results.h5 in which every dataset of more than 16 elements is stored gzip
compressed (level 9, byte shuffle): the same groups, datasets, shapes, dtypes, values
and attributes (with their HDF5 types), only the storage layout differs, so
scripts/compare_results.py finds the copy bitwise equal to the run (which this script
checks before it returns). The solver writes its results uncompressed; compressed, a
reduced case fits in a repository (the reduced notched plate: 2.3 MB to 1.2 MB).
results.xdmf is not copied (it is written from results.h5 and holds nothing else).

Uses the Debian python3-h5py / numpy (run with /usr/bin/python3).
"""
import os
import shutil
import subprocess
import sys

import h5py


def copy_attrs(src, dst):
    for name in src.attrs.keys():
        dst.attrs.create(name, src.attrs[name], dtype=src.attrs.get_id(name).dtype)


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    run_dir, dest = argv
    src_h5 = os.path.join(run_dir, "results.h5")
    src_json = os.path.join(run_dir, "summary.json")
    for path in (src_h5, src_json):
        if not os.path.isfile(path):
            print(f"store_reference: {path}: no such file", file=sys.stderr)
            return 2
    os.makedirs(dest, exist_ok=True)
    dst_h5 = os.path.join(dest, "results.h5")
    with h5py.File(src_h5, "r") as a, h5py.File(dst_h5, "w") as b:
        copy_attrs(a, b)

        def visit(name, obj):
            if isinstance(obj, h5py.Group):
                copy_attrs(obj, b.require_group(name))
                return None
            packed = {"compression": "gzip", "compression_opts": 9, "shuffle": True}
            d = b.create_dataset(
                name, data=obj[()], dtype=obj.dtype, **(packed if obj.size > 16 else {})
            )
            copy_attrs(obj, d)
            return None

        a.visititems(visit)
    shutil.copyfile(src_json, os.path.join(dest, "summary.json"))
    compare = os.path.join(os.path.dirname(os.path.abspath(__file__)), "compare_results.py")
    return subprocess.call([sys.executable, compare, run_dir, dest])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
