"""Opens a run's results and a packing with ParaView's XDMF readers, as a user would, and
checks what they show against the HDF5 data (docs/results_format.md, "Opening results in
ParaView").

usage: pvpython scripts/paraview_check.py RUN_DIR [PACKING.xdmf]

For the run, in every frame:
- results_fe.xdmf, results_de.xdmf and results_beams.xdmf, with the reader ParaView picks
  by default and with Xdmf3ReaderT and XDMFReader: one dataset whose point and cell counts
  are the frame's datasets' (FE points at /frames/k/fe/nodes + displacement);
- results.xdmf with Xdmf3ReaderT and XDMFReader: blocks named fe, de and beams, with the same
  counts (XDMFReader, which cannot read a zero-length dataset, shows an empty part as an
  empty block of that name);
- at the last frame, the broken beams ParaView counts equal summary.json's n_beams_broken.
For the packing: blocks particles, bonds (and shell) with the counts of its .h5.
Prints one line per check; exit 1 on a mismatch.
"""
import json
import os
import sys

import h5py
import numpy as np
from paraview import servermanager as sm
from paraview import simple
from vtkmodules.numpy_interface import dataset_adapter as dsa
from vtkmodules.vtkCommonDataModel import vtkCompositeDataSet

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def reader(kind, path):
    if kind == "default":
        return simple.OpenDataFile(path)
    if kind == "XDMFReader":
        return simple.XDMFReader(FileNames=[path])
    return getattr(simple, kind)(FileName=[path])


def named_blocks(obj, out=None):
    """name -> dataset (None for an empty XDMFReader block), at any depth."""
    out = {} if out is None else out
    if obj is None or not obj.IsA("vtkMultiBlockDataSet"):
        return out
    for i in range(obj.GetNumberOfBlocks()):
        meta = obj.GetMetaData(i)
        name = meta.Get(vtkCompositeDataSet.NAME()) if meta and meta.Has(vtkCompositeDataSet.NAME()) else None
        block = obj.GetBlock(i)
        if block is not None and block.IsA("vtkMultiBlockDataSet"):
            inner = named_blocks(block, {})
            out.update(inner)
            # XDMFReader names the series (the top-level block) and numbers the step's grid
            # inside it ("fe[3]"): the series' name is the stable one.
            if name is not None and block.GetNumberOfBlocks() == 1:
                out[name] = single_dataset(block)
        elif name is not None:
            out[name] = block
    return out


def single_dataset(obj):
    """The one dataset of a part file, through the multi-piece wrapper some readers add."""
    while obj is not None and not obj.IsA("vtkDataSet"):
        if obj.IsA("vtkMultiBlockDataSet") and obj.GetNumberOfBlocks() == 1:
            obj = obj.GetBlock(0)
        elif obj.IsA("vtkMultiPieceDataSet") and obj.GetNumberOfPieces() == 1:
            obj = obj.GetPiece(0)
        else:
            return None
    return obj


def counts(ds):
    return (0, 0) if ds is None else (ds.GetNumberOfPoints(), ds.GetNumberOfCells())


def expected_counts(h5, k):
    g = h5[f"/frames/{k}"]
    n_de = g["de/position"].shape[0]
    return {
        "fe": (g["fe/position"].shape[0], g["fe/elements"].shape[0]),
        "de": (n_de, n_de),
        "beams": (n_de, g["beams/pairs"].shape[0]),
    }


def check_run(run):
    h5 = h5py.File(os.path.join(run, "results.h5"), "r")
    frames = sorted(h5["/frames"].keys(), key=int)
    times = [float(h5[f"/frames/{k}"].attrs["time"]) for k in frames]
    summary = json.load(open(os.path.join(run, "summary.json")))
    for part in ("fe", "de", "beams"):
        path = os.path.join(run, f"results_{part}.xdmf")
        for kind in ("default", "Xdmf3ReaderT", "XDMFReader"):
            r = reader(kind, path)
            bad = []
            for k, t in zip(frames, times):
                r.UpdatePipeline(t)
                ds = single_dataset(sm.Fetch(r))
                got, want = counts(ds), expected_counts(h5, k)[part]
                if got != want:
                    bad.append(f"frame {k}: {got} against {want}")
                if part == "fe" and ds is not None and ds.GetNumberOfPoints() > 0:
                    g = h5[f"/frames/{k}/fe"]
                    current = g["nodes"][()] + g["displacement"][()]
                    if not np.allclose(dsa.WrapDataObject(ds).Points, current, rtol=0, atol=1e-12):
                        bad.append(f"frame {k}: FE points are not nodes + displacement")
            check(not bad, f"{part}: {os.path.basename(path)} with {r.GetXMLName()}, "
                  f"{len(frames)} frames" + ("" if not bad else ": " + "; ".join(bad[:3])))
            simple.Delete(r)
    path = os.path.join(run, "results.xdmf")
    for kind in ("Xdmf3ReaderT", "XDMFReader"):
        r = reader(kind, path)
        bad = []
        for k, t in zip(frames, times):
            r.UpdatePipeline(t)
            blocks = named_blocks(sm.Fetch(r))
            for part, want in expected_counts(h5, k).items():
                if part not in blocks:
                    bad.append(f"frame {k}: no block '{part}' (names {sorted(blocks)})")
                elif counts(blocks[part]) != want:
                    bad.append(f"frame {k}: {part} {counts(blocks[part])} against {want}")
        check(not bad, f"results.xdmf with {kind}: blocks fe, de, beams in all {len(frames)} "
              "frames" + ("" if not bad else ": " + "; ".join(bad[:3])))
        simple.Delete(r)
    r = reader("default", os.path.join(run, "results_beams.xdmf"))
    r.UpdatePipeline(times[-1])
    beams = single_dataset(sm.Fetch(r))
    broken = 0
    if beams is not None and beams.GetNumberOfCells() > 0:
        broken = int(np.sum(dsa.WrapDataObject(beams).CellData["broken"]))
    check(broken == int(summary["n_beams_broken"]),
          f"broken beams at the last frame: {broken} (summary.json {summary['n_beams_broken']})")
    simple.Delete(r)


def check_packing(xdmf):
    h5 = h5py.File(os.path.splitext(xdmf)[0] + ".h5", "r")
    n = h5["/particles/position"].shape[0]
    want = {"particles": (n, n)}
    if "/bonds/pairs" in h5 and h5["/bonds/pairs"].shape[0] > 0:
        want["bonds"] = (n, h5["/bonds/pairs"].shape[0])
    if "/shell/triangles" in h5 and h5["/shell/triangles"].shape[0] > 0:
        want["shell"] = (h5["/shell/vertices"].shape[0], h5["/shell/triangles"].shape[0])
    for kind in ("Xdmf3ReaderT", "XDMFReader"):
        r = reader(kind, xdmf)
        r.UpdatePipeline()
        blocks = named_blocks(sm.Fetch(r))
        got = {name: counts(blocks.get(name)) for name in want}
        check(got == want, f"packing with {kind}: {got} (want {want})")
        simple.Delete(r)


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    check_run(argv[1])
    if len(argv) == 3:
        check_packing(argv[2])
    print(f"paraview_check: {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
