#!/usr/bin/python3
"""Compares the results of two solver runs, to show that a change of the code left them
the same (bitwise by default).

usage: scripts/compare_results.py A B [--rtol X]

A and B are output directories of `solver run` (each holds results.h5 and summary.json).

What is compared:
  results.h5    the same set of groups and datasets in both; every dataset with the same
                shape and dtype and the same values; every attribute of every object
                (the root's included: version, config, seed, format, format_version,
                the frames' time) with the same value.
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
                choice of the run, not a result).
`version` in summary.json and in results.h5 is the project's version number (CMake's
PROJECT_VERSION, e.g. "0.1.0"), with no git hash in it, so it is compared like any
other string: a difference there means the two binaries were built from sources that
declare different versions.

Equality: by default values must be bitwise equal (floating-point numbers compared by
their bit patterns, so -0.0 differs from 0.0 and NaNs must have the same bits). With
--rtol X, two floating-point numbers a and b are equal when |a - b| <= X * max(|a|, |b|),
NaN equals NaN, an infinity equals only the same infinity (--rtol 0 is thus exact
value equality). Integers, booleans and strings are always compared exactly; in
summary.json, where every number is a JSON number, two integers (counts, steps, the
seed) are compared exactly, any other pair of numbers as floating-point numbers.

Output: one line per difference (the file and path, and for values the number of
differing elements, the worst absolute and relative difference and the index of the
worst one), then a verdict line. Exit status: 0 equal, 1 different, 2 bad input (a
directory or file missing, results.h5 not an HDF5 file, summary.json not JSON), with
one line on stderr saying which.

Uses the Debian python3-h5py / numpy (run with /usr/bin/python3).
"""
import argparse
import json
import math
import os
import struct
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
EXCLUDED_SUMMARY_KEYS = frozenset({"wall_time_s", "threads"})


class BadInput(Exception):
    pass


class Report:
    def __init__(self):
        self.differences = 0
        self.compared = {"datasets": 0, "attributes": 0, "summary values": 0}

    def diff(self, where, what):
        self.differences += 1
        print(f"{where}: {what}")


# ---------------------------------------------------------------- value comparison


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


def short(v, limit=100):
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _fmt_index(idx):
    return "(" + ", ".join(str(int(i)) for i in idx) + ")" if len(idx) != 1 else f"({int(idx[0])})"


def compare_float_arrays(a, b, rtol):
    """Compares two float arrays of one shape. Returns None if equal, else a text."""
    a = np.asarray(a)
    b = np.asarray(b)
    if rtol is None:
        # Bitwise: the same bit patterns (compared as unsigned integers of the same size).
        ua = np.ascontiguousarray(a).view(np.dtype(f"u{a.dtype.itemsize}"))
        ub = np.ascontiguousarray(b).view(np.dtype(f"u{b.dtype.itemsize}"))
        bad = ua != ub
    else:
        both_nan = np.isnan(a) & np.isnan(b)
        with np.errstate(invalid="ignore", over="ignore"):
            same = (a == b) | both_nan
            scale = np.maximum(np.abs(a), np.abs(b))
            close = np.abs(a - b) <= rtol * scale
        bad = ~(same | (close & np.isfinite(a) & np.isfinite(b)))
    n_bad = int(np.count_nonzero(bad))
    if n_bad == 0:
        return None
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        ad = np.abs(a.astype(np.float64) - b.astype(np.float64))
        scale = np.maximum(np.abs(a.astype(np.float64)), np.abs(b.astype(np.float64)))
        rd = np.where(scale > 0, ad / np.where(scale > 0, scale, 1.0), 0.0)
    # A NaN against a number, or different infinities: an infinite difference.
    ad = np.where(bad & ~np.isfinite(ad), np.inf, ad)
    rd = np.where(bad & ~np.isfinite(rd), np.inf, rd)
    ad = np.where(bad, ad, -1.0)
    rd = np.where(bad, rd, -1.0)
    flat = int(np.argmax(rd)) if rd.size else 0
    idx = np.unravel_index(flat, a.shape) if a.ndim else ()
    worst_abs = float(np.max(ad))
    where = f" at index {_fmt_index(idx)}" if a.ndim else ""
    note = " (equal values, different bits: signed zeros or NaN payloads)" if worst_abs == 0 else ""
    return (
        f"{n_bad} of {a.size} values differ; worst abs {worst_abs:.6g}, worst rel "
        f"{float(rd.flat[flat]):.6g}{where} ({a.flat[flat]!r} vs {b.flat[flat]!r}){note}"
    )


def compare_exact_arrays(a, b):
    a = np.asarray(a)
    b = np.asarray(b)
    bad = a != b
    bad = np.asarray(bad)
    n_bad = int(np.count_nonzero(bad))
    if n_bad == 0:
        return None
    if a.ndim == 0:
        x, y = a[()], b[()]
        if isinstance(x, (str, bytes)) and isinstance(y, (str, bytes)):
            return f"value differs ({text_difference(x, y)})"
        return f"value differs ({short(x)} vs {short(y)})"
    flat = int(np.argmax(bad.ravel()))
    idx = np.unravel_index(flat, a.shape)
    text = f"{n_bad} of {a.size} values differ; first at index {_fmt_index(idx)}"
    if np.issubdtype(a.dtype, np.number) and np.issubdtype(b.dtype, np.number):
        ad = np.abs(a.astype(np.float64) - b.astype(np.float64))
        scale = np.maximum(np.abs(a.astype(np.float64)), np.abs(b.astype(np.float64)))
        rd = np.where(scale > 0, ad / np.where(scale > 0, scale, 1.0), 0.0)
        worst = int(np.argmax(ad.ravel()))
        text = (
            f"{n_bad} of {a.size} values differ; worst abs {float(ad.flat[worst]):.6g}, "
            f"worst rel {float(rd.flat[worst]):.6g} at index "
            f"{_fmt_index(np.unravel_index(worst, a.shape))} "
            f"({a.flat[worst]!r} vs {b.flat[worst]!r})"
        )
    else:
        text += f" ({short(a.flat[flat])} vs {short(b.flat[flat])})"
    return text


def is_float_kind(dtype):
    return dtype.kind in "fc"


def compare_values(a, b, rtol):
    """a, b: numpy arrays (or scalars) of one shape and dtype."""
    if isinstance(a, h5py.Empty) or isinstance(b, h5py.Empty):
        # A null dataspace holds no value: equal when both are null (dtypes already checked).
        return None if isinstance(a, h5py.Empty) and isinstance(b, h5py.Empty) else "null vs value"
    a = np.asarray(a)
    b = np.asarray(b)
    if is_float_kind(a.dtype):
        if a.dtype.kind == "c":
            return compare_float_arrays(
                np.stack([a.real, a.imag], axis=-1), np.stack([b.real, b.imag], axis=-1), rtol
            )
        return compare_float_arrays(a, b, rtol)
    if a.dtype.kind in "iub":
        return compare_exact_arrays(a, b)
    # Strings (fixed or variable length), opaque and compound data: exact, element by
    # element on their Python values or, for structured data, on their bytes.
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


def compare_attributes(path, oa, ob, rtol, rep):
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
        text = compare_values(attr_value(oa, n), attr_value(ob, n), rtol)
        if text:
            rep.diff(where, text)


def compare_h5(fa, fb, rtol, rep):
    objs_a, objs_b = h5_objects(fa), h5_objects(fb)
    for label, objs, missing in (("A", objs_a, set(objs_a) - set(objs_b)),
                                 ("B", objs_b, set(objs_b) - set(objs_a))):
        for p in sorted(missing):
            if p.rsplit("/", 1)[0] in missing:
                continue  # inside a group already reported
            obj = objs[p]
            below = sum(1 for q in missing if q.startswith(p + "/"))
            extra = f" ({below} objects below it)" if below else ""
            rep.diff(f"results.h5:{p}", f"{kind(obj)} only in {label}{extra}")
    for p in sorted(set(objs_a) & set(objs_b)):
        oa, ob = objs_a[p], objs_b[p]
        where = f"results.h5:{p}"
        if kind(oa) != kind(ob):
            rep.diff(where, f"{kind(oa)} in A, {kind(ob)} in B")
            continue
        compare_attributes(p, oa, ob, rtol, rep)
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
        text = compare_values(oa[()], ob[()], rtol)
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


def float_bits(x):
    return struct.pack("<d", float(x))


def compare_numbers(a, b, rtol):
    """Returns None when equal, else (abs, rel) of the difference."""
    if isinstance(a, int) and isinstance(b, int):
        if a == b:
            return None
        return abs(a - b), abs(a - b) / max(abs(a), abs(b))
    fa, fb = float(a), float(b)
    if rtol is None:
        if float_bits(fa) == float_bits(fb):
            return None
    else:
        if fa == fb or (math.isnan(fa) and math.isnan(fb)):
            return None
        if math.isfinite(fa) and math.isfinite(fb) and abs(fa - fb) <= rtol * max(abs(fa), abs(fb)):
            return None
    if not (math.isfinite(fa) and math.isfinite(fb)):
        return math.inf, math.inf
    scale = max(abs(fa), abs(fb))
    return abs(fa - fb), (abs(fa - fb) / scale if scale > 0 else 0.0)


def compare_json(where, a, b, rtol, rep):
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
            compare_json(f"{where}.{k}", a[k], b[k], rtol, rep)
        return
    if ta == "array":
        if len(a) != len(b):
            rep.diff(where, f"length {len(a)} vs {len(b)}")
            return
        worst = None
        n_bad = 0
        for i, (x, y) in enumerate(zip(a, b)):
            if json_type(x) == "number" and json_type(y) == "number":
                rep.compared["summary values"] += 1
                d = compare_numbers(x, y, rtol)
                if d is not None:
                    n_bad += 1
                    if worst is None or d[1] > worst[1][1]:
                        worst = (i, d, x, y)
            else:
                compare_json(f"{where}[{i}]", x, y, rtol, rep)
        if n_bad:
            i, (ad, rd), x, y = worst
            rep.diff(
                where,
                f"{n_bad} of {len(a)} values differ; worst abs {ad:.6g}, worst rel {rd:.6g} "
                f"at index ({i}) ({x!r} vs {y!r})",
            )
        return
    rep.compared["summary values"] += 1
    if ta == "number":
        d = compare_numbers(a, b, rtol)
        if d is not None:
            rep.diff(where, f"abs {d[0]:.6g}, rel {d[1]:.6g} ({a!r} vs {b!r})")
    elif a != b:
        rep.diff(where, text_difference(a, b) if ta == "string" else f"{short(a)} vs {short(b)}")


def compare_summary(sa, sb, rtol, rep):
    sa = {k: v for k, v in sa.items() if k not in EXCLUDED_SUMMARY_KEYS}
    sb = {k: v for k, v in sb.items() if k not in EXCLUDED_SUMMARY_KEYS}
    for k in sorted(set(sa) - set(sb)):
        rep.diff(f"summary.json:{k}", "key only in A")
    for k in sorted(set(sb) - set(sa)):
        rep.diff(f"summary.json:{k}", "key only in B")
    for k in sorted(set(sa) & set(sb)):
        compare_json(f"summary.json:{k}", sa[k], sb[k], rtol, rep)


# ---------------------------------------------------------------- main


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Compare two solver output directories (results.h5 and summary.json).",
        epilog="Exit status: 0 equal, 1 different, 2 bad input.",
    )
    p.add_argument("a", metavar="A", help="output directory of the first run")
    p.add_argument("b", metavar="B", help="output directory of the second run")
    p.add_argument(
        "--rtol",
        type=float,
        default=None,
        metavar="X",
        help="allow a relative difference up to X between floating-point values "
        "(NaN equals NaN); default: bitwise equality",
    )
    args = p.parse_args(argv)
    if args.rtol is not None and not (math.isfinite(args.rtol) and args.rtol >= 0):
        p.error(f"--rtol {args.rtol}: must be a finite number >= 0")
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
        compare_h5(fa, fb, args.rtol, rep)
    compare_summary(sa, sb, args.rtol, rep)
    mode = "bitwise" if args.rtol is None else f"rtol {args.rtol:g}"
    counted = ", ".join(f"{n} {what}" for what, n in rep.compared.items())
    if rep.differences:
        print(f"DIFFERENT ({mode}): {rep.differences} difference(s); compared {counted}")
        return 1
    print(f"EQUAL ({mode}): compared {counted}; wall times excluded")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
