#!/usr/bin/python3
"""Compares the results of two solver runs, to show that a change of the code left them
the same (bitwise by default).

usage: scripts/compare_results.py A B [--rtol X | --scaled-rtol X]

A and B are output directories of `solver run` (each holds results.h5 and summary.json).

What is compared:
  results.h5    the same set of groups and datasets in both; every dataset with the same
                shape and dtype and the same values; every attribute of every object
                (the root's included: version, config, seed, format, format_version,
                the frames' time) with the same shape, HDF5 type and value.
  summary.json  the same keys (nested objects and arrays included), every number and
                every string equal.
results.xdmf is not compared: it is written from results.h5 and holds nothing else.

What is left out, and why: the wall-clock times, which differ from one run to the next
of the same binary on the same input and say nothing of the results:
  results.h5    /events/seconds_packing, /events/seconds_transfer,
                /events/seconds_correction, /events/seconds_factorisation (the time
                each substitution event took; their presence, shape and dtype are still
                checked, only their values are skipped);
  summary.json  the object `wall_time_s` (total, packing, coupling setup, time loop,
                snapshots, checkpoints) and `threads` (how many OpenMP threads the run
                used: the solver's results do not depend on it, and the number is a
                choice of the run, not a result), and `memory_peak_bytes` (the process's
                peak resident memory, which varies with the allocator from run to run).
`version` in summary.json and in results.h5 is the project's version number (CMake's
PROJECT_VERSION, e.g. "0.1.0"), with no git hash in it, so it is compared like any
other string: a difference there means the two binaries were built from sources that
declare different versions. Likewise the root attribute `config` (the resolved case
file) is compared: a new case-file key shows up there even when the numbers agree.

Equality of floating-point values:
  default          bitwise: the same bit patterns (so -0.0 differs from 0.0 and NaNs
                   must have the same bits);
  --rtol X         element by element: |a - b| <= X * max(|a|, |b|); NaN equals NaN, an
                   infinity only the same infinity (--rtol 0 is exact value equality);
  --scaled-rtol X  relative to the dataset: |a - b| <= X * m, m the largest finite
                   |value| of that dataset (or attribute, or summary.json array) in A and
                   B together; NaN and infinities as with --rtol. For values that sit at
                   round-off level around zero (a displacement across a symmetry plane,
                   an energy residual at the start) the element-wise relative difference
                   is meaningless (1e-20 against -1e-20 is a relative difference of 2),
                   while their difference is still small against the dataset's scale.
Integers, booleans and strings are always compared exactly; in summary.json, where
every number is a JSON number, two integers (counts, steps, the seed) are compared
exactly, any other pair of numbers as floating-point numbers.

Output: one line per difference: the file and path and, for values, how many elements
differ, the worst absolute difference, the worst element-wise relative difference and
the worst difference relative to the dataset's largest |value| (each with the index
where it occurs), then a verdict line. Exit status: 0 equal, 1 different, 2 bad input
(a directory or file missing, results.h5 not an HDF5 file, summary.json not JSON), with
one line on stderr saying which.

Uses the Debian python3-h5py / numpy (run with /usr/bin/python3).
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

EXCLUDED_H5_VALUES = frozenset(
    {
        "/events/seconds_packing",
        "/events/seconds_transfer",
        "/events/seconds_correction",
        "/events/seconds_factorisation",
    }
)
EXCLUDED_SUMMARY_KEYS = frozenset({"wall_time_s", "threads", "memory_peak_bytes"})


class BadInput(Exception):
    pass


class Tolerance:
    """kind: "bitwise", "rtol" or "scaled-rtol"; x: the tolerance (unused when bitwise)."""

    def __init__(self, kind="bitwise", x=0.0):
        self.kind, self.x = kind, x

    def __str__(self):
        return "bitwise" if self.kind == "bitwise" else f"{self.kind} {self.x:g}"


class Report:
    def __init__(self):
        self.differences = 0
        self.compared = {"datasets": 0, "attributes": 0, "summary values": 0}

    def diff(self, where, what):
        self.differences += 1
        print(f"{where}: {what}")


# ---------------------------------------------------------------- value comparison


def short(v, limit=100):
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def text_difference(a, b):
    """Two different strings: where they first differ (line and text), short."""
    if isinstance(a, bytes):
        a = a.decode("utf-8", "replace")
    if isinstance(b, bytes):
        b = b.decode("utf-8", "replace")
    la, lb = a.split("\n"), b.split("\n")
    if len(la) == 1 and len(lb) == 1:
        return f"{short(a)} vs {short(b)}"
    for n, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"first differs at line {n + 1}: {short(x)} vs {short(y)}"
    return f"{len(la)} lines vs {len(lb)} lines (one is the start of the other)"


def fmt_index(shape, flat):
    if not shape:
        return ""
    idx = np.unravel_index(flat, shape)
    return " at (" + ", ".join(str(int(i)) for i in idx) + ")"


def compare_float_arrays(a, b, tol):
    """Two float arrays of one shape and dtype. Returns None if equal, else a text."""
    a = np.asarray(a)
    b = np.asarray(b)
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    finite = np.isfinite(a64) & np.isfinite(b64)
    magnitudes = np.concatenate([np.abs(a64[np.isfinite(a64)]), np.abs(b64[np.isfinite(b64)])])
    scale = float(magnitudes.max()) if magnitudes.size else 0.0
    with np.errstate(invalid="ignore", over="ignore"):
        ad = np.abs(a64 - b64)
        pair = np.maximum(np.abs(a64), np.abs(b64))
    if tol.kind == "bitwise":
        # The same bit patterns (compared as unsigned integers of the same size).
        ua = np.ascontiguousarray(a).view(np.dtype(f"u{a.dtype.itemsize}")).reshape(a.shape)
        ub = np.ascontiguousarray(b).view(np.dtype(f"u{b.dtype.itemsize}")).reshape(b.shape)
        bad = ua != ub
    else:
        same = (a64 == b64) | (np.isnan(a64) & np.isnan(b64))
        limit = tol.x * (pair if tol.kind == "rtol" else scale)
        with np.errstate(invalid="ignore"):
            close = finite & (ad <= limit)
        bad = ~(same | close)
    n_bad = int(np.count_nonzero(bad))
    if n_bad == 0:
        return None
    # Measures over the differing elements only; a NaN against a number or different
    # infinities count as an infinite difference.
    ad = np.where(bad, np.where(finite, ad, np.inf), -1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        rd = np.where(pair > 0, ad / np.where(pair > 0, pair, 1.0), 0.0)
        sd = ad / scale if scale > 0 else np.where(ad > 0, np.inf, 0.0)
    rd = np.where(bad, np.where(finite, rd, np.inf), -1.0)
    sd = np.where(bad, np.where(finite, sd, np.inf), -1.0)
    ia, ir, is_ = (int(np.argmax(v)) if v.ndim else 0 for v in (ad, rd, sd))
    worst_abs = float(ad.flat[ia])
    note = " (equal values, different bits: signed zeros or NaN payloads)" if worst_abs == 0 else ""
    if a.ndim == 0:
        return f"abs {worst_abs:.6g}, rel {float(rd):.6g} ({a[()]!r} vs {b[()]!r}){note}"
    return (
        f"{n_bad} of {a.size} values differ; worst abs {worst_abs:.6g}{fmt_index(a.shape, ia)} "
        f"({a.flat[ia]!r} vs {b.flat[ia]!r}), worst rel {float(rd.flat[ir]):.6g}"
        f"{fmt_index(a.shape, ir)}, worst abs/max|value| {float(sd.flat[is_]):.6g}"
        f"{fmt_index(a.shape, is_)} (max|value| {scale:.6g}){note}"
    )


def compare_exact_arrays(a, b):
    a = np.asarray(a)
    b = np.asarray(b)
    bad = np.asarray(a != b)
    n_bad = int(np.count_nonzero(bad))
    if n_bad == 0:
        return None
    if a.ndim == 0:
        x, y = a[()], b[()]
        if isinstance(x, (str, bytes)) and isinstance(y, (str, bytes)):
            return f"value differs ({text_difference(x, y)})"
        return f"value differs ({short(x)} vs {short(y)})"
    if np.issubdtype(a.dtype, np.number) and np.issubdtype(b.dtype, np.number):
        ad = np.abs(a.astype(np.float64) - b.astype(np.float64))
        pair = np.maximum(np.abs(a.astype(np.float64)), np.abs(b.astype(np.float64)))
        rd = np.where(pair > 0, ad / np.where(pair > 0, pair, 1.0), 0.0)
        ia, ir = int(np.argmax(ad)), int(np.argmax(rd))
        return (
            f"{n_bad} of {a.size} values differ; worst abs {float(ad.flat[ia]):.6g}"
            f"{fmt_index(a.shape, ia)} ({a.flat[ia]!r} vs {b.flat[ia]!r}), worst rel "
            f"{float(rd.flat[ir]):.6g}{fmt_index(a.shape, ir)}"
        )
    first = int(np.argmax(bad.ravel()))
    return (
        f"{n_bad} of {a.size} values differ; first{fmt_index(a.shape, first)} "
        f"({short(a.flat[first])} vs {short(b.flat[first])})"
    )


def compare_values(a, b, tol):
    """a, b: numpy arrays (or scalars) of one shape and dtype, or h5py.Empty."""
    if isinstance(a, h5py.Empty) or isinstance(b, h5py.Empty):
        # A null dataspace holds no value: equal when both are null (dtypes already checked).
        return None if isinstance(a, h5py.Empty) and isinstance(b, h5py.Empty) else "null vs value"
    a = np.asarray(a)
    b = np.asarray(b)
    if a.dtype.kind == "f":
        return compare_float_arrays(a, b, tol)
    if a.dtype.kind == "c":
        return compare_float_arrays(
            np.stack([a.real, a.imag], axis=-1), np.stack([b.real, b.imag], axis=-1), tol
        )
    if a.dtype.kind in "iub":
        return compare_exact_arrays(a, b)
    # Compound and opaque data on their bytes; strings (fixed or variable length) and
    # other objects element by element on their Python values.
    if a.dtype.fields is not None or a.dtype.kind == "V":
        return None if a.tobytes() == b.tobytes() else "values differ (compared as raw bytes)"
    return compare_exact_arrays(a, b)


# ---------------------------------------------------------------- results.h5


def open_h5(directory):
    path = os.path.join(directory, "results.h5")
    if not os.path.isdir(directory):
        raise BadInput(f"{directory}: not a directory")
    if not os.path.isfile(path):
        raise BadInput(f"{path}: no such file")
    try:
        ok = h5py.is_hdf5(path)
    except OSError as e:
        raise BadInput(f"{path}: cannot be read ({e})")
    if not ok:
        raise BadInput(f"{path}: not an HDF5 file")
    try:
        return h5py.File(path, "r")
    except OSError as e:
        raise BadInput(f"{path}: cannot be opened as HDF5 ({e})")


def h5_objects(f):
    """{path: h5py object} for the root and everything below it."""
    out = {"/": f}

    def visit(name, obj):
        out["/" + name] = obj  # returns None: a value would stop the visit

    f.visititems(visit)
    return out


def kind(obj):
    if isinstance(obj, h5py.Dataset):
        return "dataset"
    if isinstance(obj, h5py.Group):
        return "group"
    return type(obj).__name__


def attr_value(obj, name):
    v = obj.attrs[name]
    if isinstance(v, h5py.Empty):
        return v
    if isinstance(v, (str, bytes)):
        return np.asarray(v, dtype=object)
    return np.asarray(v)


def compare_attributes(path, oa, ob, tol, rep):
    na, nb = set(oa.attrs.keys()), set(ob.attrs.keys())
    for n in sorted(na - nb):
        rep.diff(f"results.h5:{path}@{n}", "attribute only in A")
    for n in sorted(nb - na):
        rep.diff(f"results.h5:{path}@{n}", "attribute only in B")
    for n in sorted(na & nb):
        rep.compared["attributes"] += 1
        where = f"results.h5:{path}@{n}"
        # Shape and type as stored in the file (a string attribute's value reads back as
        # a Python string whatever its HDF5 type).
        ia, ib = oa.attrs.get_id(n), ob.attrs.get_id(n)
        if ia.shape != ib.shape:
            rep.diff(where, f"shape {ia.shape} vs {ib.shape}")
            continue
        if ia.dtype != ib.dtype:
            rep.diff(where, f"dtype {ia.dtype} vs {ib.dtype}")
            continue
        text = compare_values(attr_value(oa, n), attr_value(ob, n), tol)
        if text:
            rep.diff(where, text)


def compare_h5(fa, fb, tol, rep):
    objs_a, objs_b = h5_objects(fa), h5_objects(fb)
    only_a, only_b = set(objs_a) - set(objs_b), set(objs_b) - set(objs_a)
    for label, objs, missing in (("A", objs_a, only_a), ("B", objs_b, only_b)):
        for p in sorted(missing):
            if p.rsplit("/", 1)[0] in missing:
                continue  # inside a group already reported
            below = sum(1 for q in missing if q.startswith(p + "/"))
            extra = f" ({below} objects below it)" if below else ""
            rep.diff(f"results.h5:{p}", f"{kind(objs[p])} only in {label}{extra}")
    for p in sorted(set(objs_a) & set(objs_b)):
        oa, ob = objs_a[p], objs_b[p]
        where = f"results.h5:{p}"
        if kind(oa) != kind(ob):
            rep.diff(where, f"{kind(oa)} in A, {kind(ob)} in B")
            continue
        compare_attributes(p, oa, ob, tol, rep)
        if kind(oa) != "dataset":
            continue
        rep.compared["datasets"] += 1
        if oa.shape != ob.shape:
            rep.diff(where, f"shape {oa.shape} vs {ob.shape}")
            continue
        if oa.dtype != ob.dtype:
            rep.diff(where, f"dtype {oa.dtype} vs {ob.dtype}")
            continue
        if p in EXCLUDED_H5_VALUES:
            continue
        text = compare_values(oa[()], ob[()], tol)
        if text:
            rep.diff(where, text)


# ---------------------------------------------------------------- summary.json


def load_summary(directory):
    path = os.path.join(directory, "summary.json")
    if not os.path.isfile(path):
        raise BadInput(f"{path}: no such file")
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadInput(f"{path}: not readable as JSON ({e})")
    if not isinstance(data, dict):
        raise BadInput(f"{path}: not a JSON object")
    return data


def json_type(v):
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    return "object"


def compare_json_numbers(a, b, tol):
    """a, b: equal-length lists of JSON numbers, or two numbers. None if equal, else text."""
    xs, ys = (a, b) if isinstance(a, list) else ([a], [b])
    if all(isinstance(v, int) for v in xs + ys):
        try:
            xa, ya = np.array(xs, dtype=np.int64), np.array(ys, dtype=np.int64)
        except OverflowError:
            xa, ya = np.array(xs, dtype=object), np.array(ys, dtype=object)
        return compare_exact_arrays(xa if isinstance(a, list) else xa[0],
                                    ya if isinstance(b, list) else ya[0])
    text = compare_float_arrays(
        np.array(xs, dtype=np.float64) if isinstance(a, list) else np.float64(a),
        np.array(ys, dtype=np.float64) if isinstance(b, list) else np.float64(b),
        tol,
    )
    return text


def compare_json(where, a, b, tol, rep):
    ta, tb = json_type(a), json_type(b)
    if ta != tb:
        # null is how the solver writes a NaN or an infinity: a number against null differs.
        rep.diff(where, f"{ta} {short(a)} in A, {tb} {short(b)} in B")
        return
    if ta == "object":
        for k in sorted(set(a) - set(b)):
            rep.diff(f"{where}.{k}", "key only in A")
        for k in sorted(set(b) - set(a)):
            rep.diff(f"{where}.{k}", "key only in B")
        for k in sorted(set(a) & set(b)):
            compare_json(f"{where}.{k}", a[k], b[k], tol, rep)
        return
    if ta == "array":
        if len(a) != len(b):
            rep.diff(where, f"length {len(a)} vs {len(b)}")
            return
        if all(json_type(v) == "number" for v in a + b):
            rep.compared["summary values"] += len(a)
            text = compare_json_numbers(a, b, tol) if a else None
            if text:
                rep.diff(where, text)
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(f"{where}[{i}]", x, y, tol, rep)
        return
    rep.compared["summary values"] += 1
    if ta == "number":
        text = compare_json_numbers(a, b, tol)
        if text:
            rep.diff(where, text)
    elif a != b:
        rep.diff(where, text_difference(a, b) if ta == "string" else f"{short(a)} vs {short(b)}")


def compare_summary(sa, sb, tol, rep):
    sa = {k: v for k, v in sa.items() if k not in EXCLUDED_SUMMARY_KEYS}
    sb = {k: v for k, v in sb.items() if k not in EXCLUDED_SUMMARY_KEYS}
    for k in sorted(set(sa) - set(sb)):
        rep.diff(f"summary.json:{k}", "key only in A")
    for k in sorted(set(sb) - set(sa)):
        rep.diff(f"summary.json:{k}", "key only in B")
    for k in sorted(set(sa) & set(sb)):
        compare_json(f"summary.json:{k}", sa[k], sb[k], tol, rep)


# ---------------------------------------------------------------- main


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Compare two solver output directories (results.h5 and summary.json); "
        "bitwise unless a tolerance is given.",
        epilog="Exit status: 0 equal, 1 different, 2 bad input.",
    )
    p.add_argument("a", metavar="A", help="output directory of the first run")
    p.add_argument("b", metavar="B", help="output directory of the second run")
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--rtol",
        type=float,
        metavar="X",
        help="floating-point values equal when |a-b| <= X*max(|a|,|b|) (NaN equals NaN)",
    )
    g.add_argument(
        "--scaled-rtol",
        type=float,
        metavar="X",
        help="floating-point values equal when |a-b| <= X*(largest |value| of the dataset "
        "in A and B) (NaN equals NaN)",
    )
    args = p.parse_args(argv)
    for name, x in (("--rtol", args.rtol), ("--scaled-rtol", args.scaled_rtol)):
        if x is not None and not (math.isfinite(x) and x >= 0):
            p.error(f"{name} {x}: must be a finite number >= 0")
    if args.rtol is not None:
        args.tol = Tolerance("rtol", args.rtol)
    elif args.scaled_rtol is not None:
        args.tol = Tolerance("scaled-rtol", args.scaled_rtol)
    else:
        args.tol = Tolerance()
    return args


def main(argv):
    args = parse_args(argv)
    rep = Report()
    try:
        fa = open_h5(args.a)
        fb = open_h5(args.b)
        sa = load_summary(args.a)
        sb = load_summary(args.b)
    except BadInput as e:
        print(f"compare_results: bad input: {e}", file=sys.stderr)
        return 2
    with fa, fb:
        compare_h5(fa, fb, args.tol, rep)
    compare_summary(sa, sb, args.tol, rep)
    counted = ", ".join(f"{n} {what}" for what, n in rep.compared.items())
    if rep.differences:
        print(f"DIFFERENT ({args.tol}): {rep.differences} difference(s); compared {counted}")
        return 1
    print(f"EQUAL ({args.tol}): compared {counted}; wall times excluded")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
