#!/usr/bin/python3
"""Figures and measured numbers of a solver run (results.h5).

usage: scripts/plot_case.py RUN_DIR [--out-prefix P] [--times t1 t2 t3] [--crack-tip X Y]
                            [--crack-window R0 R1] [--reaction NAME] [--json out.json]

Writes P_regions.png (FE elements and DEs in the x-y plane at the frames nearest the
chosen times, broken beams in red, like the paper's Figure 20), P_history.png (energy
budget and the reaction of one boundary condition against time) and, with --crack-tip,
P_crack.png with the crack angle: a total-least-squares line through the midpoints of
the broken beams between R0 and R1 from the tip (default 5-30 mm) that belong to the
crack starting at the tip (single linkage at --crack-link from the midpoints within R0
of the tip; the fit over all midpoints in the window is reported too), angle measured
from the +x axis (the notch direction in the Kalthoff frame). Prints the numbers as JSON.
Uses the Debian python3-h5py / numpy / matplotlib (run with /usr/bin/python3).
"""
import argparse
import json
import math
import sys

import h5py
import numpy as np


def frames(f):
    keys = sorted(f["/frames"].keys(), key=int)
    return [(float(f[f"/frames/{k}"].attrs["time"]), k) for k in keys]


def broken_midpoints(f, k):
    g = f[f"/frames/{k}"]
    if "beams" not in g:
        return np.zeros((0, 3)), 0.0
    pairs = g["beams/pairs"][...]
    broken = g["beams/broken"][...].astype(bool)
    x = g["de/position"][...]
    mid = 0.5 * (x[pairs[broken, 0]] + x[pairs[broken, 1]])
    return mid, float(broken.sum())


def crack_angle(mid, tip, r0, r1):
    d = np.linalg.norm(mid[:, :2] - tip[None, :], axis=1)
    sel = mid[(d >= r0) & (d <= r1), :2]
    if len(sel) < 3:
        return None, len(sel)
    c = sel.mean(axis=0)
    _, _, vt = np.linalg.svd(sel - c)
    direction = vt[0]
    # Orient away from the tip.
    if np.dot(c - tip, direction) < 0:
        direction = -direction
    return math.degrees(math.atan2(direction[1], direction[0])), len(sel)


def crack_ray(mid, tip, r0, r1, half_width=15.0):
    """The dominant direction of the damage seen from the tip: the peak of the midpoints'
    bearing histogram (5-degree bins, smoothed over 15 degrees) in the window r0..r1, then
    the line fit of crack_angle through the midpoints within half_width degrees of it (the
    crack need not pass through the tip point itself: it starts at a corner of the notch).
    Unlike the fit over the whole window, damage off the crack (below the notch, where
    reflected waves meet) does not pull it; the fraction of the window's midpoints on the
    ray says how much of the damage it is."""
    d = mid[:, :2] - tip[None, :]
    r = np.linalg.norm(d, axis=1)
    sel = d[(r >= r0) & (r <= r1)]
    if len(sel) < 3:
        return None, 0, 0.0
    bearing = np.degrees(np.arctan2(sel[:, 1], sel[:, 0]))
    h, edges = np.histogram(bearing, bins=np.arange(-180.0, 180.1, 5.0))
    smooth = h + np.roll(h, 1) + np.roll(h, -1)
    peak = 0.5 * (edges[np.argmax(smooth)] + edges[np.argmax(smooth) + 1])
    off = (bearing - peak + 180.0) % 360.0 - 180.0
    on = sel[np.abs(off) <= half_width]
    ang, n = crack_angle(on + tip[None, :], tip, r0, r1)
    return ang, n, float(n) / len(sel)


def tip_cluster(mid, tip, link, seed_radius):
    """Broken-beam midpoints connected to the tip: single linkage at distance `link`,
    starting from those within `seed_radius` of the tip."""
    if len(mid) == 0:
        return mid
    p = mid[:, :2]
    d_tip = np.linalg.norm(p - tip[None, :], axis=1)
    member = d_tip <= seed_radius
    frontier = list(np.nonzero(member)[0])
    while frontier:
        i = frontier.pop()
        near = np.nonzero((np.linalg.norm(p - p[i][None, :], axis=1) <= link) & ~member)[0]
        member[near] = True
        frontier.extend(near.tolist())
    return mid[member]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--out-prefix", default=None)
    ap.add_argument("--times", type=float, nargs="*", default=None)
    ap.add_argument("--crack-tip", type=float, nargs=2, default=None)
    ap.add_argument("--crack-window", type=float, nargs=2, default=[0.005, 0.03])
    ap.add_argument("--reaction", default=None)
    ap.add_argument("--crack-link", type=float, default=0.003,
                    help="single-linkage distance of the tip's crack cluster [m]")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    prefix = a.out_prefix or f"{a.run}/figure"

    out = {}
    with h5py.File(f"{a.run}/results.h5", "r") as f:
        fr = frames(f)
        t_hist = f["/history/time"][...]
        ek = f["/history/energy_kinetic"][...]
        ee = f["/history/energy_elastic"][...]
        ed = f["/history/energy_dissipated"][...]
        we = f["/history/work_external"][...]
        reactions = {k: f[f"/history/reaction/{k}"][...] for k in f["/history/reaction"].keys()}
        ev_t = f["/events/time"][...]
        out["events"] = [float(t) for t in ev_t]
        out["energy_jumps"] = [float(x) for x in f["/events/energy_jump"][...]]
        last = fr[-1][1]
        mid, nbroken = broken_midpoints(f, last)
        out["broken_beams_final"] = nbroken
        # First frame with a broken beam: initiation time (frame resolution).
        init = None
        for t, k in fr:
            if broken_midpoints(f, k)[1] > 0:
                init = t
                break
        out["first_broken_frame_time"] = init
        if a.crack_tip is not None:
            tip = np.array(a.crack_tip)
            ang, n = crack_angle(mid, tip, a.crack_window[0], a.crack_window[1])
            out["crack_angle_all_points_deg"] = ang
            out["crack_points_all"] = n
            # The crack that starts at the tip: broken beams connected to it.
            cluster = tip_cluster(mid, tip, a.crack_link, a.crack_window[0])
            ang, n = crack_angle(cluster, tip, a.crack_window[0], a.crack_window[1])
            out["crack_angle_deg"] = ang
            out["crack_points"] = n
            out["crack_cluster_size"] = int(len(cluster))
            ang, n, share = crack_ray(cluster, tip, a.crack_window[0], a.crack_window[1])
            out["crack_ray_angle_deg"] = ang
            out["crack_ray_points"] = n
            out["crack_ray_share"] = share
            # Crack-tip speed: per frame, the farthest midpoint of the crack connected to the
            # tip (damage elsewhere, e.g. where reflected waves meet, is not this crack).
            reach = []
            for t, k in fr:
                m, nb = broken_midpoints(f, k)
                c = tip_cluster(m, tip, a.crack_link, a.crack_window[0]) if nb else m
                r = float(np.max(np.linalg.norm(c[:, :2] - tip[None, :], axis=1))) if len(c) else 0.0
                reach.append((t, r))
            out["crack_reach"] = reach
            rs = np.array(reach)
            moving = rs[rs[:, 1] > 0]
            if len(moving) >= 3:
                out["crack_speed_max_m_s"] = float(np.max(np.diff(moving[:, 1]) / np.diff(moving[:, 0])))
                out["crack_speed_mean_m_s"] = float(
                    (moving[-1, 1] - moving[0, 1]) / (moving[-1, 0] - moving[0, 0]))

        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        times = a.times if a.times else [fr[len(fr) // 3][0], fr[2 * len(fr) // 3][0], fr[-1][0]]
        fig, axes = plt.subplots(1, len(times), figsize=(5 * len(times), 4), squeeze=False)
        for ax, t in zip(axes[0], times):
            tt, k = min(fr, key=lambda p: abs(p[0] - t))
            g = f[f"/frames/{k}"]
            if "fe" in g:
                nodes = g["fe/nodes"][...] + g["fe/displacement"][...]
                el = g["fe/elements"][...]
                c = nodes[el].mean(axis=1)
                s = g["fe/max_principal_strain"][...]
                ax.scatter(c[:, 0], c[:, 1], c=s, s=8, marker="s", cmap="Greys", label="FE")
            if "de" in g:
                x = g["de/position"][...]
                ax.scatter(x[:, 0], x[:, 1], s=1, c="tab:blue", label="DE")
                m, nb = broken_midpoints(f, k)
                if nb:
                    ax.scatter(m[:, 0], m[:, 1], s=2, c="red", label="broken beams")
            ax.set_aspect("equal")
            ax.set_title(f"t = {tt * 1e6:.1f} us")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
        axes[0][0].legend(loc="upper right", fontsize=7, markerscale=4)
        fig.tight_layout()
        fig.savefig(f"{prefix}_regions.png", dpi=110)

        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        ax1.plot(t_hist * 1e6, ek, label="kinetic")
        ax1.plot(t_hist * 1e6, ee, label="elastic")
        ax1.plot(t_hist * 1e6, ed, label="dissipated")
        ax1.plot(t_hist * 1e6, we, "--", label="external work")
        for t in ev_t:
            ax1.axvline(t * 1e6, color="grey", lw=0.5)
        ax1.set_xlabel("time [us]")
        ax1.set_ylabel("energy [J]")
        ax1.legend(fontsize=8)
        ax1.set_title("energy budget (grey: substitutions)")
        name = a.reaction or next(iter(reactions))
        r = reactions[name]
        ax2.plot(t_hist * 1e6, np.linalg.norm(r, axis=1) / 1e3)
        ax2.set_xlabel("time [us]")
        ax2.set_ylabel(f"|reaction {name}| [kN]")
        fig.tight_layout()
        fig.savefig(f"{prefix}_history.png", dpi=110)

        if a.crack_tip is not None and len(mid):
            fig, ax = plt.subplots(figsize=(5, 5))
            ax.scatter(mid[:, 0], mid[:, 1], s=2, c="red")
            tip = np.array(a.crack_tip)
            ax.plot([tip[0]], [tip[1]], "k+")
            if out.get("crack_angle_deg") is not None:
                ang = math.radians(out["crack_angle_deg"])
                ax.plot([tip[0], tip[0] + 0.04 * math.cos(ang)],
                        [tip[1], tip[1] + 0.04 * math.sin(ang)], "k--",
                        label=f"fit {out['crack_angle_deg']:.1f} deg")
            if out.get("crack_ray_angle_deg") is not None:
                ang = math.radians(out["crack_ray_angle_deg"])
                ax.plot([tip[0], tip[0] + 0.04 * math.cos(ang)],
                        [tip[1], tip[1] + 0.04 * math.sin(ang)], "b:",
                        label=f"ray {out['crack_ray_angle_deg']:.1f} deg "
                              f"({100 * out['crack_ray_share']:.0f} % of the points)")
            if out.get("crack_angle_deg") is not None or out.get("crack_ray_angle_deg") is not None:
                ax.legend()
            ax.set_aspect("equal")
            ax.set_title("broken beams and the crack-angle fit")
            fig.savefig(f"{prefix}_crack.png", dpi=110)

    text = json.dumps(out, indent=2)
    print(text)
    if a.json:
        with open(a.json, "w") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
