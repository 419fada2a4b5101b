#!/usr/bin/env python3
"""Plots of a cavern run folder or comparison folder (run by `cavern plot`).

    plot.py DIR [--out OUT] [--format png|pdf|svg] [--dump-data FILE.json] [--quiet]

Run folder (has timeseries.csv; columns are read by header name, unknown columns ignored):
  speed.png     desired (vdes_speed) vs filtered (vsafe_speed) vs actual speed over time
                (the paper's Fig. 1 top); shaded where the backup policy was active
  barrier.png   h_T (with the h = 0 line) and lambda over time
  distance.png  ground-truth clearance (clearance_m) and sensed cloud distance (cloud_dist_m)
  coverage.png  coverage over time: a `coverage` column of timeseries.csv, else coverage.csv
                (t,coverage); only when present
  timing.png    filter chain time per control tick (timing.csv t,filter_us); when present
  exploration.png  top-down map of coverage_map.csv (x,y,free,known,t_first per column of
                the ground-truth free grid): each column coloured by when its first free voxel
                became known, red where none ever did, with the flight path (x, y), the start
                and each contact (collided turning 1); when present
  targets.png   where the flight time went, from summary.json's planner.replan_log (a
                frontier_explorer run with replan_log on): each target flown to, from the
                replan that took it until the next took another one (a target within 3 m of
                the last one, e.g. a kept cluster's, is the same flight), bucketed by its
                cluster's size (<30, 30-59, 60-99, 100-199, 200+ cells) and its straight-line
                distance from the vehicle when taken (near: <= 20 m, far: > 20 m): the time
                spent and the coverage gained meanwhile; time with no target (after a replan
                that took none) is its own bar. With coverage_map.csv's t_all column, the
                time to spent targets is hatched over it (series near_spent_s, far_spent_s):
                targets with no ground-truth column within 5 m that was not yet wholly known
                when they were taken (frontiers at walls, or seen from afar meanwhile)
  replans.png   each replan's CPU and the part of it spent clustering frontiers, over time
                (replan_log rows with their cost columns)

Comparison folder (has comparison.json, written by `cavern compare`):
  {"runs": [{"scenario": str, "variant": str|null, "seed": int, "summary": {...}|absent,
             "dir": str|absent}, ...], ...}
  A run without "summary" has it read from <dir>/summary.json (dir relative to the
  comparison folder). Unknown keys are ignored. One figure per metric, metric_<key>.png:
  scenarios on the x axis, one bar per variant (mean over seeds) with each seed as a dot.
  Metrics: the numeric and boolean summary keys (nested objects flattened as a.b), in the
  order of DESIGN.md's summary table first.

--dump-data writes the exact series handed to matplotlib as JSON (NaN as null):
  {"kind": "run"|"comparison", "dir": ..., "figures": {NAME: {"file": ..., "series": {...}}}}
  for a run, series are {"t": [...], <label>: [...]}; for a comparison each figure has
  "scenarios", "variants" and "values": {variant: {scenario: [per-seed values]}}.

Exit codes: 0 ok, 2 bad input ("file: what was expected" on stderr), 1 other failures.
"""
import argparse
import csv
import json
import math
import os
import sys


class InputError(Exception):
    pass


def fnum(s):
    s = s.strip()
    if s in ("", "nan", "NaN", "-nan", "null"):
        return math.nan
    return float(s)


def read_csv(path):
    if not os.path.isfile(path):
        raise InputError(f"{path}: missing (a CSV file with a header row)")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: empty, expected a header row")
    names = [c.strip() for c in rows[0]]
    cols = {n: [] for n in names}
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != len(names):
            raise InputError(f"{path}: line {i}: expected {len(names)} fields as in the header, "
                             f"got {len(r)}")
        for n, c in zip(names, r):
            try:
                cols[n].append(fnum(c))
            except ValueError:
                raise InputError(f"{path}: line {i}, column '{n}': expected a number, got '{c}'")
    return cols


def read_json(path):
    if not os.path.isfile(path):
        raise InputError(f"{path}: missing (JSON)")
    try:
        with open(path) as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: line {e.lineno}, column {e.colno}: {e.msg}")


def clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def clean_list(xs):
    return [clean(float(x)) for x in xs]


def setup_mpl():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3,
                         "font.size": 9})
    return plt


# ---------------------------------------------------------------- run folder

def plot_run(d, out, fmt, plt):
    ts_path = os.path.join(d, "timeseries.csv")
    ts = read_csv(ts_path)
    if "t" not in ts:
        raise InputError(f"{ts_path}: expected a column named 't' in the header row")
    t = ts["t"]
    if not t:
        raise InputError(f"{ts_path}: expected at least one data row")
    summary = read_json(os.path.join(d, "summary.json"))
    name = summary.get("scenario", os.path.basename(os.path.normpath(d)))
    if summary.get("variant"):
        name += f" / {summary['variant']}"
    figs = {}

    def col(n):
        return ts.get(n)

    def save(fig, key, series):
        path = os.path.join(out, f"{key}.{fmt}")
        fig.savefig(path, bbox_inches="tight")
        plt.close(fig)
        figs[key] = {"file": path, "series": {k: clean_list(v) for k, v in series.items()}}

    # 1. desired vs filtered speed (paper Fig. 1 top)
    series = {"t": t}
    for label, c in (("desired", "vdes_speed"), ("filtered", "vsafe_speed"), ("actual", "speed")):
        if col(c) is not None:
            series[label] = col(c)
    if len(series) > 1:
        fig, ax = plt.subplots(figsize=(8, 3.2))
        styles = {"desired": dict(color="tab:blue", lw=1.4, ls="--", zorder=3),
                  "filtered": dict(color="tab:red", lw=1.4),
                  "actual": dict(color="0.35", lw=0.9, alpha=0.8)}
        for k, v in series.items():
            if k != "t":
                ax.plot(t, v, label=k, **styles[k])
        ba = col("backup_active")
        if ba is not None and any(b > 0.5 for b in ba if math.isfinite(b)):
            ax.fill_between(t, 0, 1, where=[b > 0.5 for b in ba], color="orange", alpha=0.15,
                            transform=ax.get_xaxis_transform(), label="backup active")
            series["backup_active"] = ba
        ax.set_xlabel("time (s)")
        ax.set_ylabel("speed (m/s)")
        ax.set_title(f"{name}: desired vs filtered speed")
        ax.legend(loc="upper right", fontsize=8)
        save(fig, "speed", series)

    # 2. h_T and lambda
    if col("h_T") is not None or col("lambda") is not None:
        series = {"t": t}
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
        if col("h_T") is not None:
            series["h_T"] = col("h_T")
            a1.plot(t, col("h_T"), color="tab:green", lw=1.2, label="h_T")
            a1.axhline(0, color="k", lw=0.8, ls=":")
        a1.set_ylabel("h_T (m)")
        a1.set_title(f"{name}: barrier at the end of the backup trajectory, and lambda")
        if col("lambda") is not None:
            series["lambda"] = col("lambda")
            a2.plot(t, col("lambda"), color="tab:purple", lw=1.2, label="lambda")
        a2.set_ylim(-0.05, 1.05)
        a2.set_ylabel("lambda")
        a2.set_xlabel("time (s)")
        save(fig, "barrier", series)

    # 3. clearance and cloud distance
    if col("clearance_m") is not None or col("cloud_dist_m") is not None:
        series = {"t": t}
        fig, ax = plt.subplots(figsize=(8, 3.2))
        if col("clearance_m") is not None:
            series["clearance"] = col("clearance_m")
            ax.plot(t, col("clearance_m"), color="tab:brown", lw=1.2,
                    label="ground-truth clearance")
        if col("cloud_dist_m") is not None:
            series["cloud_distance"] = col("cloud_dist_m")
            ax.plot(t, col("cloud_dist_m"), color="tab:cyan", lw=1.0,
                    label="distance to sensed cloud")
        ax.axhline(0, color="k", lw=0.8, ls=":")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("distance (m)")
        ax.set_title(f"{name}: clearance (sphere surface to mesh / to cloud)")
        ax.legend(loc="upper right", fontsize=8)
        save(fig, "distance", series)

    # 4. coverage
    cov_t, cov = None, None
    # The engine always writes the column; it is all NaN when the run has no map to measure.
    if col("coverage") is not None and any(
            v is not None and math.isfinite(v) for v in col("coverage")):
        cov_t, cov = t, col("coverage")
    elif os.path.isfile(os.path.join(d, "coverage.csv")):
        c = read_csv(os.path.join(d, "coverage.csv"))
        if "t" not in c or "coverage" not in c:
            raise InputError(f"{os.path.join(d, 'coverage.csv')}: expected columns t,coverage")
        cov_t, cov = c["t"], c["coverage"]
    if cov is not None:
        fig, ax = plt.subplots(figsize=(8, 3.2))
        ax.plot(cov_t, cov, color="tab:olive", lw=1.4)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("coverage")
        ax.set_title(f"{name}: explored share of the free space")
        save(fig, "coverage", {"t": cov_t, "coverage": cov})

    # 5. filter timing
    tp = os.path.join(d, "timing.csv")
    if os.path.isfile(tp):
        tm = read_csv(tp)
        if "t" in tm and "filter_us" in tm and tm["t"]:
            fig, ax = plt.subplots(figsize=(8, 3.2))
            ax.plot(tm["t"], tm["filter_us"], color="tab:gray", lw=0.6)
            ax.set_xlabel("time (s)")
            ax.set_ylabel("filter chain (us)")
            ax.set_title(f"{name}: filter time per control tick")
            save(fig, "timing", {"t": tm["t"], "filter_us": tm["filter_us"]})
    # 6. exploration map (top down)
    cm_path = os.path.join(d, "coverage_map.csv")
    if os.path.isfile(cm_path):
        cm = read_csv(cm_path)
        need = ("x", "y", "free", "known", "t_first")
        missing = [c for c in need if c not in cm]
        if missing:
            raise InputError(f"{cm_path}: expected columns {','.join(need)}, "
                             f"missing {','.join(missing)}")
        if cm["x"]:
            save(exploration_map(cm, ts, name, plt), "exploration",
                 {k: cm[k] for k in need})
    # 7, 8. the planner's replan log: where the time went, and what each replan cost
    log = summary.get("planner", {}).get("replan_log") if isinstance(
        summary.get("planner"), dict) else None
    if log:
        sp = os.path.join(d, "summary.json")
        if not isinstance(log, list) or not all(
                isinstance(r, list) and len(r) >= 6 and isinstance(r[1], str) for r in log):
            raise InputError(f"{sp}: /planner/replan_log: expected rows [t, what, x, y, z, n, "
                             f"...]")
        cm = None
        if os.path.isfile(cm_path):
            cm = read_csv(cm_path)
        fig, series = targets_figure(log, ts, name, plt, cm)
        save(fig, "targets", series)
        rows = [r for r in log if len(r) >= 9 and is_replan_row(r)]
        if rows:
            rt = [float(r[0]) for r in rows]
            cpu = [float(r[6]) for r in rows]
            clu = [float(r[7]) for r in rows]
            fig, ax = plt.subplots(figsize=(8, 3.2))
            ax.semilogy(rt, cpu, ".", ms=3, color="tab:blue", label="replan CPU")
            # replans between two scans reuse the clusters (0 ms), not drawn
            ax.semilogy([x for x, c in zip(rt, clu) if c > 0], [c for c in clu if c > 0], ".",
                        ms=2, color="tab:orange", label="of it, clustering frontiers")
            ax.set_xlabel("time (s)")
            ax.set_ylabel("CPU (ms)")
            ax.set_title(f"{name}: CPU per replan ({len(rows)} replans, "
                         f"{sum(cpu) / 1e3:.1f} s in all, max {max(cpu):.0f} ms)")
            ax.legend(loc="upper right", fontsize=8)
            save(fig, "replans", {"t": rt, "cpu_ms": cpu, "cluster_ms": clu})
    return figs


SIZE_EDGES = (30, 60, 100, 200)  # cluster-size buckets: <30, 30-59, 60-99, 100-199, 200+
FAR_M = 20.0                     # frontier_explorer's defer_beyond_m default
SAME_TARGET_M = 3.0


def is_replan_row(row):
    """A replan_log row of a replan (not a target given up or resolved)."""
    return not row[1].startswith(("give_up:", "resolved"))


def target_flights(log, ts, spent=None):
    """The flights of a replan log: (size bucket or None for no target, far, seconds,
    coverage gained, spent), one per target flown to, in order. spent(t, target) (optional)
    tells whether the ground truth had nothing left to see near the target when it was taken;
    without it, spent is None."""
    import bisect
    t, cov = ts["t"], ts.get("coverage")
    pos = [ts.get(c) for c in ("x", "y", "z")]

    def row_at(tq):  # the last timeseries row at or before tq
        return max(0, bisect.bisect_right(t, tq + 1e-9) - 1)

    def cov_at(k):
        return cov[k] if cov is not None else math.nan

    flights, cur = [], None  # cur: [bucket, far, t0, row0, target]
    for r in log:
        if not is_replan_row(r):
            continue
        what = r[1]
        tr, at = float(r[0]), [float(v) for v in r[2:5]]
        none = what.endswith(":none")
        if cur is not None and not none and cur[0] is not None and \
                math.dist(at, cur[4]) <= SAME_TARGET_M:
            cur[4] = at
            continue
        k = row_at(tr)
        if cur is not None:
            flights.append((cur[0], cur[1], tr - cur[2], cov_at(k) - cov_at(cur[3]), cur[5]))
        if none:
            cur = [None, False, tr, k, at, None]
        else:
            here = [p[k] for p in pos] if all(p is not None for p in pos) else at
            size = int(r[5])
            bucket = sum(size >= e for e in SIZE_EDGES)
            cur = [bucket, math.dist(here, at) > FAR_M, tr, k, at,
                   spent(tr, at) if spent else None]
    if cur is not None:
        k = len(t) - 1
        flights.append((cur[0], cur[1], max(0.0, t[-1] - cur[2]), cov_at(k) - cov_at(cur[3]),
                        cur[5]))
    return flights


SPENT_M = 5.0  # a target is spent when no ground-truth column this close is still unexplored


def spent_test(cm):
    """From coverage_map.csv's columns (with t_all: when every free voxel of the column was
    known, NaN if never): spent(t, target) is true when no column with free voxels within
    SPENT_M (horizontally) of the target was still not wholly known at time t. None when the
    map has no t_all column."""
    if cm is None or "t_all" not in cm or not cm["x"]:
        return None
    import numpy as np
    x, y = np.array(cm["x"]), np.array(cm["y"])
    free = np.array(cm["free"]) > 0
    t_all = np.array(cm["t_all"], dtype=float)
    t_all = np.where(np.isnan(t_all), np.inf, t_all)

    def spent(t, at):
        near = free & ((x - at[0]) ** 2 + (y - at[1]) ** 2 < SPENT_M ** 2)
        return not bool(np.any(t_all[near] > t))
    return spent


def targets_figure(log, ts, name, plt, cm=None):
    spent = spent_test(cm)
    flights = target_flights(log, ts, spent)
    nb = len(SIZE_EDGES) + 1
    series = {"size_from": [0] + list(SIZE_EDGES)}
    for side in ("near", "far"):
        series[f"{side}_time_s"] = [0.0] * nb
        series[f"{side}_coverage"] = [0.0] * nb
        series[f"{side}_targets"] = [0] * nb
        if spent:
            series[f"{side}_spent_s"] = [0.0] * nb
    series["no_target_s"] = [0.0]
    for b, far, dt, dc, sp in flights:
        if b is None:
            series["no_target_s"][0] += dt
            continue
        side = "far" if far else "near"
        series[f"{side}_time_s"][b] += dt
        series[f"{side}_coverage"][b] += dc
        series[f"{side}_targets"][b] += 1
        if sp:
            series[f"{side}_spent_s"][b] += dt
    labels = [f"{a}-{b - 1}" for a, b in zip([0] + list(SIZE_EDGES), SIZE_EDGES)]
    labels[0] = f"<{SIZE_EDGES[0]}"
    labels.append(f"{SIZE_EDGES[-1]}+")
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    xs = list(range(nb))
    w = 0.38
    for off, side, colour, lab in ((-w / 2, "near", "tab:green", f"near (<= {FAR_M:g} m)"),
                                   (w / 2, "far", "tab:red", f"far (> {FAR_M:g} m)")):
        a1.bar([x + off for x in xs], series[f"{side}_time_s"], w, color=colour, label=lab)
        if spent:
            a1.bar([x + off for x in xs], series[f"{side}_spent_s"], w, color="none",
                   edgecolor="k", hatch="//", lw=0,
                   label=(f"of which spent (nothing unexplored within {SPENT_M:g} m)"
                          if side == "near" else None))
        a2.bar([x + off for x in xs], series[f"{side}_coverage"], w, color=colour, label=lab)
        for x, n, v in zip(xs, series[f"{side}_targets"], series[f"{side}_time_s"]):
            if n:
                a1.annotate(str(n), (x + off, v), ha="center", va="bottom", fontsize=7)
    a1.bar([nb], series["no_target_s"], w, color="0.5", label="no target")
    a1.set_ylabel("time flown (s)")
    a1.set_title(f"{name}: where the flight time went (numbers: targets taken)")
    a1.legend(loc="upper right", fontsize=8)
    a2.axhline(0, color="k", lw=0.6)
    a2.set_ylabel("coverage gained")
    a2.set_xticks(xs + [nb])
    a2.set_xticklabels(labels + ["none"])
    a2.set_xlabel("target's cluster size (cells)")
    return fig, series


def column_spacing(vals):
    """The grid's voxel size: the smallest gap between distinct column coordinates."""
    u = sorted(set(vals))
    gaps = [b - a for a, b in zip(u, u[1:]) if b - a > 1e-9]
    return min(gaps) if gaps else 1.0


def exploration_map(cm, ts, name, plt):
    """coverage_map.csv's columns seen from above: coloured by when they were first known,
    red where no free voxel of the column ever was; the flight path over them."""
    import numpy as np
    from matplotlib.colors import ListedColormap
    x, y = np.array(cm["x"]), np.array(cm["y"])
    v = min(column_spacing(cm["x"]), column_spacing(cm["y"]))
    i = np.rint((x - x.min()) / v).astype(int)
    j = np.rint((y - y.min()) / v).astype(int)
    first = np.full((j.max() + 1, i.max() + 1), np.nan)
    never = np.full_like(first, np.nan)
    tf = np.array(cm["t_first"])
    first[j, i] = tf
    never[j, i] = np.where(np.isnan(tf), 1.0, np.nan)
    ext = (x.min() - v / 2, x.max() + v / 2, y.min() - v / 2, y.max() + v / 2)
    span = (ext[1] - ext[0], ext[3] - ext[2])
    w = 8.0
    fig, ax = plt.subplots(figsize=(w, min(14.0, max(3.0, w * span[1] / span[0] * 0.9))))
    im = ax.imshow(first, origin="lower", extent=ext, cmap="viridis", interpolation="nearest")
    ax.imshow(never, origin="lower", extent=ext, cmap=ListedColormap(["tab:red"]),
              interpolation="nearest", vmin=0, vmax=1)
    px, py = ts.get("x"), ts.get("y")
    if px is not None and py is not None:
        ax.plot(px, py, color="k", lw=0.4, alpha=0.6, label="flight path")
        ax.plot(px[:1], py[:1], marker="^", color="w", mec="k", ms=8, ls="", label="start")
        hit = ts.get("collided")
        if hit is not None:
            k = [n for n in range(1, len(hit)) if hit[n] > 0.5 and not hit[n - 1] > 0.5]
            if hit and hit[0] > 0.5:
                k.insert(0, 0)
            if k:
                ax.plot([px[n] for n in k], [py[n] for n in k], marker="x", color="m", ms=9,
                        mew=2, ls="", label="contact")
    free, known = sum(cm["free"]), sum(cm["known"])
    cov = known / free if free else math.nan
    ax.set_aspect("equal")
    ax.grid(False)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{name}: first known (s); red: never known (coverage {cov:.3f})")
    fig.colorbar(im, ax=ax, shrink=0.6, label="time first known (s)")
    ax.legend(loc="upper right", fontsize=8)
    return fig


# ---------------------------------------------------------------- comparison folder

PREFERRED = ["collided", "collisions", "min_clearance_m", "min_cloud_distance_m", "min_barrier",
             "mean_desired_speed_mps", "mean_speed_mps", "max_speed_mps", "intervention_mean",
             "coverage", "explored_time_s", "outside_cave_s", "distance_flown_m", "plugin_faults",
             "filter_call_us.p50", "filter_call_us.p99", "filter_call_us.max", "rtf",
             "sim_time_s", "wall_time_s"]
SKIP = {"seed", "cavern_version", "scans", "scans_saved"}


def flatten(summary, prefix=""):
    out = {}
    for k, v in summary.items():
        key = prefix + k
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif isinstance(v, bool):
            out[key] = 1.0 if v else 0.0
        elif isinstance(v, (int, float)):
            out[key] = float(v)
        elif v is None:
            out[key] = math.nan
    return out


def plot_comparison(d, out, fmt, plt):
    cpath = os.path.join(d, "comparison.json")
    comp = read_json(cpath)
    if not isinstance(comp, dict) or not isinstance(comp.get("runs"), list):
        raise InputError(f"{cpath}: /runs: expected an array of "
                         "{scenario, variant, seed, summary, dir}")
    records = []
    for i, r in enumerate(comp["runs"]):
        if not isinstance(r, dict):
            raise InputError(f"{cpath}: /runs/{i}: expected an object")
        summ = r.get("summary")
        if not isinstance(summ, dict):
            rd = r.get("dir")
            if not isinstance(rd, str):
                raise InputError(f"{cpath}: /runs/{i}: expected 'summary' or 'dir'")
            summ = read_json(os.path.join(rd if os.path.isabs(rd) else os.path.join(d, rd),
                                          "summary.json"))
        scen = str(r.get("scenario") or summ.get("scenario") or "?")
        var = r.get("variant", summ.get("variant"))
        var = "(base)" if var in (None, "") else str(var)
        records.append((scen, var, r.get("seed", summ.get("seed")), flatten(summ)))
    scenarios = sorted({s for s, _, _, _ in records})
    variants = []
    for _, v, _, _ in records:
        if v not in variants:
            variants.append(v)
    keys = set()
    for *_, m in records:
        keys.update(k for k in m if k not in SKIP and not k.startswith("cpu_s"))
    metrics = [k for k in PREFERRED if k in keys] + sorted(k for k in keys if k not in PREFERRED)
    figs = {}
    n_v = max(1, len(variants))
    width = 0.8 / n_v
    cmap = plt.get_cmap("tab10")
    for key in metrics:
        values = {v: {s: [] for s in scenarios} for v in variants}
        for s, v, _, m in records:
            values[v][s].append(m.get(key, math.nan))
        fig, ax = plt.subplots(figsize=(max(5, 1.4 * len(scenarios) * n_v / 2 + 3), 3.4))
        for j, v in enumerate(variants):
            xs, means = [], []
            for i, s in enumerate(scenarios):
                vals = [x for x in values[v][s] if math.isfinite(x)]
                x = i - 0.4 + width * (j + 0.5)
                xs.append(x)
                means.append(sum(vals) / len(vals) if vals else math.nan)
                ax.scatter([x] * len(vals), vals, color="k", s=8, zorder=3)
            ax.bar(xs, [m if math.isfinite(m) else 0 for m in means], width * 0.9, label=v,
                   color=cmap(j % 10), alpha=0.85)
        ax.set_xticks(range(len(scenarios)))
        ax.set_xticklabels(scenarios, rotation=20, ha="right")
        ax.set_ylabel(key)
        ax.set_title(f"{key} by variant (bars: mean over seeds, dots: seeds)")
        ax.legend(fontsize=8)
        fname = "metric_" + key.replace(".", "_")
        path = os.path.join(out, f"{fname}.{fmt}")
        fig.savefig(path, bbox_inches="tight")
        plt.close(fig)
        figs[fname] = {"file": path, "metric": key, "scenarios": scenarios, "variants": variants,
                       "values": {v: {s: clean_list(values[v][s]) for s in scenarios}
                                  for v in variants}}
    return figs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--out")
    ap.add_argument("--format", default="png", choices=["png", "pdf", "svg"])
    ap.add_argument("--dump-data")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    try:
        if not os.path.isdir(a.dir):
            raise InputError(f"{a.dir}: expected a run folder or a comparison folder")
        out = a.out or os.path.join(a.dir, "plots")
        os.makedirs(out, exist_ok=True)
        plt = setup_mpl()
        if os.path.isfile(os.path.join(a.dir, "comparison.json")):
            kind, figs = "comparison", plot_comparison(a.dir, out, a.format, plt)
        else:
            kind, figs = "run", plot_run(a.dir, out, a.format, plt)
        if a.dump_data:
            with open(a.dump_data, "w") as f:
                json.dump({"kind": kind, "dir": a.dir, "figures": figs}, f)
        if not a.quiet:
            for k, v in figs.items():
                print(f"plot: {v['file']}")
    except InputError as e:
        print(f"cavern: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
