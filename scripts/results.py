#!/usr/bin/python3
"""Regenerate docs/results.md and its figures (docs/img/*.png) from the dlivo tools.

Generates the synthetic sequences with dlivo_sim, runs dlivo_run (and its ablation
switches), scores every run with `dlivo_eval --json`, and writes the tables, the commands that
produced them and the figures. Every number on the page comes from a tool's output; the
script only converts units (m -> cm, fractions -> %) and takes medians.

Usage (Debian's python3 with numpy and matplotlib, from the repository root):
    scripts/results.py                    # full tables: 10 s / 20 s sequences, seeds 1 and 2
    scripts/results.py --quick --jobs 2   # short sequences, one seed: to try it out
"""

import argparse
import concurrent.futures
import datetime
import json
import os
import platform
import resource
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

import matplotlib

matplotlib.use("Agg")  # no display: figures go straight to PNG files
import matplotlib.pyplot as plt  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The paper's per-module timing (Computational Time Analysis, Corridor sequence) [ms/frame].
PAPER_TIMING_MS = {
    "dynamic pipeline": 36.22,
    "S-T normals": 5.42,
    "short-term map update": 23.45,
    "LIO": 9.53,
    "VIO": 4.30,
    "total": 50.05,
}
# The paper's dynamic filtering table (self-collected fixed-sensor sequences) [%].
PAPER_FILTERING = {
    "office": {"no_td": (2.35, 8.35), "td": (1.10, 8.77)},
    "corridor": {"no_td": (7.27, 18.68), "td": (4.61, 18.43)},
    "poster_wall": {"no_td": (6.53, 6.29), "td": (3.03, 5.74)},
}
# Columns of dlivo_run's timing.csv that make up the dynamic pipeline (the paper's 36.22 ms).
DYNAMIC_STAGES = ("short_term_map_ms", "st_normals_ms", "consistency_ms")

FILTER_SCENES = ("poster_wall", "office", "corridor")
# (label, lidar, scene, motion, extra dlivo_sim flags)
LOCALISATION_SETUPS = (
    ("OS1-32 office walk", "os1-32", "office", "walk", ()),
    ("Avia office walk", "avia", "office", "walk", ()),
    ("Mid-360 street drive", "mid360", "street", "drive", ()),
)
CROWD_SETUP = ("OS1-32 office walk, crowd", "os1-32", "office", "walk", ("--crowd",))
# Movers on most of every scan: the "crowd crossing close to the sensor" at its densest.
DENSE_CROWD_SETUP = ("OS1-32 office walk, dense crowd", "os1-32", "office", "walk",
                     ("--dense-crowd",))
LOCALISATION_VARIANTS = (
    ("dlivo", ()),
    ("no_dynamic", ("--no-dynamic",)),
    ("no_vio", ("--no-vio",)),
    ("no_vio_no_dynamic", ("--no-vio", "--no-dynamic")),
    # The camera branch's ablation: movers give depth, map points and patches.
    ("no_patch_mask", ("--no-dynamic-patch-mask",)),
)
# A corridor whose LiDAR geometry leaves its axis unconstrained and whose walls are textured:
# what the camera adds to the LIO (target: LIVO ATE <= 0.5 x the LIO's).
CORRIDOR_SETUP = ("OS1-32 corridor walk", "os1-32", "corridor", "walk", ())
CORRIDOR_VARIANTS = (("dlivo", ()), ("no_vio", ("--no-vio",)))


class Runner:
    """Runs the tools, remembers every command, and renders commands without machine paths."""

    def __init__(self, build, work, jobs, reuse=False):
        self.build = build
        self.work = work
        self.jobs = jobs
        self.reuse = reuse
        self.reused = 0
        self.reused_timed = False  # a reused run of the timing table
        self.cpu_seconds = {}

    def tool(self, name):
        return os.path.join(self.build, "bin", name)

    def show(self, cmd):
        """The command as a user types it from the repository root, scratch folder as $WORK."""
        out = []
        for arg in cmd:
            arg = arg.replace(self.work, "$WORK")
            if arg.startswith(REPO + os.sep):
                arg = os.path.relpath(arg, REPO)
            out.append(arg if "$WORK" in arg else shlex.quote(arg))
        return " ".join(out)

    def finished_before(self, cmd):
        """--reuse: the output folder of a dlivo_sim / dlivo_run command is complete already."""
        if not self.reuse or "--out" not in cmd:
            return False
        out = cmd[cmd.index("--out") + 1]
        marker = "gt/trajectory.tum" if cmd[0].endswith("dlivo_sim") else "summary.json"
        return os.path.exists(os.path.join(out, marker))

    def run(self, cmd, capture=False):
        if self.finished_before(cmd):
            self.reused += 1
            print("  reused   %s" % self.show(cmd), flush=True)
            return ""
        started = time.time()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        stdout = subprocess.PIPE if capture else subprocess.DEVNULL
        res = subprocess.run(cmd, cwd=REPO, stdout=stdout, stderr=subprocess.PIPE, text=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        # CPU seconds of this command; exact when commands run one at a time (the timed runs).
        self.cpu_seconds[tuple(cmd)] = ((after.ru_utime - before.ru_utime) +
                                        (after.ru_stime - before.ru_stime))
        if res.returncode != 0:
            sys.exit("failed (%d): %s\n%s" % (res.returncode, self.show(cmd), res.stderr[-2000:]))
        print("  %5.1f s  %s" % (time.time() - started, self.show(cmd)), flush=True)
        return res.stdout

    def parallel(self, fn, items, jobs=None):
        with concurrent.futures.ThreadPoolExecutor(max_workers=jobs or self.jobs) as pool:
            return list(pool.map(fn, items))


class Sequence:
    """One dlivo_sim sequence: its folder and the command that writes it."""

    def __init__(self, runner, lidar, scene, motion, seconds, seed, extra):
        tags = "".join("_" + f.strip("-").replace("-", "") for f in extra)
        self.name = "%s_%s_%s%s_s%d" % (scene, motion, lidar, tags, seed)
        self.path = os.path.join(runner.work, "seq", self.name)
        self.seed = seed
        self.cmd = [runner.tool("dlivo_sim"), "--scene", scene, "--lidar", lidar,
                    "--motion", motion, "--seconds", "%g" % seconds, "--seed", str(seed), *extra,
                    "--out", self.path]


def run_and_eval(runner, seq, variant, flags):
    """dlivo_run SEQ with FLAGS, then dlivo_eval --json; returns (out dir, eval JSON, commands)."""
    out = os.path.join(runner.work, "run", seq.name + "_" + variant)
    run_cmd = [runner.tool("dlivo_run"), seq.path, "--out", out, "--quiet", *flags]
    eval_cmd = [runner.tool("dlivo_eval"), out, seq.path, "--json"]
    runner.run(run_cmd)
    report = json.loads(runner.run(eval_cmd, capture=True))
    cpu = runner.cpu_seconds.get(tuple(run_cmd))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return {"out": out, "eval": report, "summary": summary, "cmds": [run_cmd, eval_cmd],
            "cpu_seconds": cpu}


# ---------------------------------------------------------------------------------------------
# File readers (numpy only)


def read_tum(path):
    data = np.loadtxt(path, comments="#", ndmin=2)
    return data[:, 0], data[:, 1:4]


def read_ply_xyzrgb(path):
    """Binary little-endian PLY with float x, y, z and uchar red, green, blue (dlivo_run's map)."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                sys.exit("%s: no end_header" % path)
            header.append(line.decode("ascii", "replace").strip())
            if header[-1] == "end_header":
                break
        count = 0
        props = []
        types = {"float": "<f4", "float32": "<f4", "double": "<f8", "uchar": "u1", "uint8": "u1"}
        for line in header:
            parts = line.split()
            if parts[:2] == ["element", "vertex"]:
                count = int(parts[2])
            elif parts and parts[0] == "property":
                props.append((parts[2], types[parts[1]]))
        if "format binary_little_endian 1.0" not in header:
            sys.exit("%s: not a binary little-endian PLY" % path)
        return np.frombuffer(f.read(), dtype=np.dtype(props), count=count)


def color_share(ev, both=False):
    """The colour-from-movers shares [%] of a dlivo_eval report, or n/a."""
    c = ev.get("colors")
    if not c or not c.get("colored_points"):
        return "n/a"
    text = fmt(pct(c["mover_point_share"]))
    return text + " / " + fmt(pct(c["mover_voxel_share"])) if both else text


def read_timing_csv(path):
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


# ---------------------------------------------------------------------------------------------
# Formatting


def fmt(value, digits=2):
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "n/a"
    return "%.*f" % (digits, value)


def pct(value):
    return None if value is None else 100.0 * value


def commands_block(runner, cmds):
    lines = ["```"] + [runner.show(c) for c in cmds] + ["```"]
    return "\n".join(lines)


def machine_description():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()
    nproc = subprocess.run(["nproc"], stdout=subprocess.PIPE, text=True).stdout.strip()
    return {"cpu": cpu, "nproc": nproc, "load": load, "os": platform.platform()}


def git_commit():
    res = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    return res.stdout.strip() or "unknown"


# ---------------------------------------------------------------------------------------------
# Figures


def save(fig, path):
    fig.savefig(path, dpi=80)
    plt.close(fig)
    size_kb = os.path.getsize(path) / 1000.0
    print("  wrote %s (%.0f kB)%s" % (os.path.relpath(path, REPO), size_kb,
                                      "  WARNING: over 150 kB" if size_kb > 150 else ""))


def apply_alignment(report, xyz):
    ate = report.get("ate") or {}
    if "rotation" not in ate:
        return xyz
    R = np.array(ate["rotation"])
    t = np.array(ate["translation"])
    return (ate.get("scale", 1.0) * (R @ xyz.T)).T + t


def figure_trajectories(loc, path):
    """Top view of the ground truth and the aligned estimates (seed 1 of each sensor), and
    below each the position error of the aligned estimate over time."""
    rows = [r for r in loc if r["seed"] == loc[0]["seed"] and not r["crowd"]]
    fig, axes = plt.subplots(2, len(rows), figsize=(4.2 * len(rows), 5.6),
                             gridspec_kw={"height_ratios": [2.2, 1]}, squeeze=False)
    for col, row in enumerate(rows):
        ax, ax_err = axes[0, col], axes[1, col]
        t_gt, gt = read_tum(os.path.join(row["seq"].path, "gt", "trajectory.tum"))
        ax.plot(gt[:, 0], gt[:, 1], "k-", lw=2.5, alpha=0.35, label="ground truth")
        for variant, style, name in (("dlivo", "C0-", "dlivo"),
                                     ("no_dynamic", "C3--", "--no-dynamic"),
                                     ("no_vio", "C2:", "--no-vio")):
            res = row["runs"][variant]
            t_est, est = read_tum(os.path.join(res["out"], "trajectory.tum"))
            est = apply_alignment(res["eval"], est)
            rmse = res["eval"]["ate"]["rmse"] * 100.0
            label = "%s (ATE %.2f cm)" % (name, rmse)
            ax.plot(est[:, 0], est[:, 1], style, lw=1, label=label)
            j = np.clip(np.searchsorted(t_gt, t_est), 0, len(t_gt) - 1)
            ok = np.abs(t_gt[j] - t_est) < 1e-3
            err = np.linalg.norm(est[ok] - gt[j[ok]], axis=1) * 100.0
            ax_err.plot(t_est[ok] - t_est[0], err, style, lw=1)
        ax.set_title(row["label"], fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", "datalim")
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
        ax_err.set_xlabel("time [s]")
        ax_err.set_ylabel("position error [cm]")
        ax_err.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, path)


def top_view(ply, cell=0.04):
    """Rasterised top view: per cell, the highest point below the ceiling (an indoor top view
    would otherwise show only the ceiling). Returns (index image, extent, chosen points)."""
    z = ply["z"]
    ceiling = np.percentile(z, 99.5)
    pts = ply[z < ceiling - 0.3]
    pts = pts[np.argsort(pts["z"], kind="stable")]  # the highest point of a cell is written last
    x0, y0 = float(pts["x"].min()), float(pts["y"].min())
    ix = ((pts["x"] - x0) / cell).astype(np.int64)
    iy = ((pts["y"] - y0) / cell).astype(np.int64)
    w, h = int(ix.max()) + 1, int(iy.max()) + 1
    index = np.full(w * h, -1, dtype=np.int64)
    index[iy * w + ix] = np.arange(len(pts))
    extent = (x0, x0 + w * cell, y0, y0 + h * cell)
    return index.reshape(h, w), extent, pts


def figure_map_before_after(before_ply, after_ply, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharex=True, sharey=True)
    views = [top_view(read_ply_xyzrgb(p)) for p in (before_ply, after_ply)]
    floor = np.percentile(views[0][2]["z"], 1)
    z_hi = np.percentile(views[0][2]["z"], 99)
    cmap = plt.get_cmap("viridis")
    for ax, name, (index, extent, pts) in zip(
            axes, ("--no-dynamic (static-world map)", "dlivo (dynamic points removed)"), views):
        img = np.ones(index.shape + (3,))
        hit = index >= 0
        img[hit] = cmap(np.clip((pts["z"][index[hit]] - floor) / (z_hi - floor), 0, 1))[:, :3]
        ax.imshow(img, origin="lower", extent=extent, interpolation="nearest")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, z_hi - floor))
    fig.colorbar(sm, ax=list(axes), shrink=0.8, label="height above the floor [m]")
    fig.suptitle(title + ": static_map.ply seen from above (highest point below the ceiling)",
                 fontsize=9)
    save(fig, path)


def figure_colored_map(ply_path, path, title):
    index, extent, pts = top_view(read_ply_xyzrgb(ply_path), cell=0.04)
    img = np.ones(index.shape + (3,))
    hit = index >= 0
    chosen = pts[index[hit]]
    img[hit] = np.stack([chosen["red"], chosen["green"], chosen["blue"]], axis=1) / 255.0
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.imshow(img, origin="lower", extent=extent, interpolation="nearest")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save(fig, path)


def figure_timing(stage_rows, path):
    labels = [r[0] for r in stage_rows[0][1]]
    width = 0.8 / (len(stage_rows) + 1)
    x = np.arange(len(labels))
    fig, ax = plt.subplots(figsize=(8, 4))
    for i, (name, rows) in enumerate(stage_rows):
        ax.bar(x + i * width, [r[1] for r in rows], width, label=name)
    paper = [PAPER_TIMING_MS.get(lbl, np.nan) for lbl in labels]
    ax.bar(x + len(stage_rows) * width, paper, width, label="paper (mean, Corridor)", color="0.6")
    ax.set_xticks(x + 0.4 - width / 2)
    ax.set_xticklabels(labels, fontsize=8, rotation=25, ha="right")
    ax.set_yscale("log")
    ax.set_ylabel("median ms / frame (log)")
    ax.legend(fontsize=7)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    save(fig, path)


# ---------------------------------------------------------------------------------------------
# The experiments


def run_variants(runner, seqs, jobs):
    """Runs the (sequence, variant, flags) jobs in parallel; one row of runs per sequence."""
    results = runner.parallel(lambda j: run_and_eval(runner, j[0], j[1], j[2]), jobs)
    rows = {}
    cmds = [s.cmd for s in seqs]
    for (s, variant, _), res in zip(jobs, results):
        rows.setdefault(s.name, {"seq": s, "runs": {}})["runs"][variant] = res
        cmds.extend(res["cmds"])
    return list(rows.values()), cmds


def filtering_experiment(runner, seconds, seeds):
    seqs = [Sequence(runner, "os1-32", scene, "fixed", seconds, seed, ("--no-camera",))
            for scene in FILTER_SCENES for seed in seeds]
    print("filtering: %d sequences" % len(seqs), flush=True)
    runner.parallel(lambda s: runner.run(s.cmd), seqs)
    jobs = []
    for s in seqs:
        poses = os.path.join(s.path, "gt", "trajectory_imu.tum")
        for variant, flags in (("td", ()), ("no_td", ("--no-td",)),
                               ("no_vis", ("--no-visibility",))):
            jobs.append((s, variant, ("--poses", poses, *flags)))
    return run_variants(runner, seqs, jobs)


def localisation_experiment(runner, seconds, seeds):
    setups = [(lbl, lidar, scene, motion, extra, seed)
              for (lbl, lidar, scene, motion, extra) in LOCALISATION_SETUPS for seed in seeds]
    setups.append(CROWD_SETUP + (seeds[0],))
    setups += [DENSE_CROWD_SETUP + (seed,) for seed in seeds]
    seqs = [Sequence(runner, lidar, scene, motion, seconds, seed, extra)
            for (_, lidar, scene, motion, extra, seed) in setups]
    print("localisation: %d sequences" % len(seqs), flush=True)
    runner.parallel(lambda s: runner.run(s.cmd), seqs)
    rows = []
    cmds = [s.cmd for s in seqs]
    # One run at a time: these runs' timing.csv feeds the timing table and the real-time factor.
    for (lbl, _, _, _, extra, seed), s in zip(setups, seqs):
        row = {"label": lbl, "seed": seed, "seq": s, "runs": {},
               "crowd": bool({"--crowd", "--dense-crowd"} & set(extra))}
        for variant, flags in LOCALISATION_VARIANTS:
            reused_before = runner.reused
            res = run_and_eval(runner, s, variant, flags)
            if variant == "dlivo" and runner.reused > reused_before:
                runner.reused_timed = True
            row["runs"][variant] = res
            cmds.extend(res["cmds"])
        rows.append(row)
    return rows, cmds


def corridor_experiment(runner, seconds, seeds):
    _, lidar, scene, motion, extra = CORRIDOR_SETUP
    seqs = [Sequence(runner, lidar, scene, motion, seconds, seed, extra) for seed in seeds]
    print("corridor: %d sequences" % len(seqs), flush=True)
    runner.parallel(lambda s: runner.run(s.cmd), seqs)
    jobs = [(s, variant, flags) for s in seqs for variant, flags in CORRIDOR_VARIANTS]
    return run_variants(runner, seqs, jobs)


# ---------------------------------------------------------------------------------------------
# The page


def filtering_section(runner, rows, cmds, seconds):
    out = ["## Dynamic filtering with and without the time-delayed re-evaluation", ""]
    out.append(
        "The paper's Table (Dynamic Point Detection): a fixed OS1-32, %g s per sequence, no "
        "camera, the known poses of the sequence (`--poses SEQ/gt/trajectory_imu.tum`), so only "
        "the map cleaning is scored. SRR = share of the reference static voxels (0.1 m) the "
        "cleaned map lost, RNR = share of the map's voxels that are not static scene (both "
        "lower is better); precision / recall / F1 of the per-point dynamic labels against "
        "`gt/labels/`. The paper's reference map comes from a static recording processed by "
        "FAST-LIVO2; ours is the generator's exact static cloud "
        "(`gt/static_points.pcd`). The map of both columns has been through the output map's "
        "visibility filter (points near movers wait 2 s and are dropped when later scans see "
        "through them); the RNR column without it is `--no-visibility` (TD on)." % seconds)
    out.append("")
    out.append("| sequence | seed | w/o TD SRR [%] | w/o TD RNR [%] | w/o TD F1 | "
               "SRR [%] | RNR [%] | precision | recall | F1 | w/o visibility SRR / RNR [%] | "
               "paper w/o TD SRR / RNR | paper SRR / RNR |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        scene = row["seq"].name.split("_fixed")[0]
        r_td, r_no = row["runs"]["td"]["eval"], row["runs"]["no_td"]["eval"]
        r_nv = row["runs"]["no_vis"]["eval"]
        paper = PAPER_FILTERING[scene]
        cells = (
            scene.replace("_", " "), row["seq"].seed,
            fmt(pct(r_no["map"]["srr"])), fmt(pct(r_no["map"]["rnr"])),
            fmt(r_no["labels"]["f1"], 3),
            fmt(pct(r_td["map"]["srr"])), fmt(pct(r_td["map"]["rnr"])),
            fmt(r_td["labels"]["precision"], 3), fmt(r_td["labels"]["recall"], 3),
            fmt(r_td["labels"]["f1"], 3),
            "%s / %s" % (fmt(pct(r_nv["map"]["srr"])), fmt(pct(r_nv["map"]["rnr"]))),
            *paper["no_td"], *paper["td"])
        out.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %.2f / %.2f | "
                   "%.2f / %.2f |" % cells)
    out += ["", "Commands (`$WORK` is the scratch folder):", "", commands_block(runner, cmds), ""]
    return out


def localisation_section(runner, rows, cmds, seconds):
    out = ["## Localisation on dynamic sequences", ""]
    out.append(
        "ATE RMSE [cm] after SE(3) Umeyama alignment (`dlivo_eval`, as `evo_ape -a`), %g s per "
        "sequence with camera. `--no-dynamic` is the static-world setting of FAST-LIVO2 (every "
        "point enters the LIO and the VIO), `--no-vio` the LIO alone with dynamic removal, "
        "`--no-vio --no-dynamic` the LIO alone without it (the static-world LiDAR-inertial "
        "baseline), `--no-dynamic-patch-mask` the camera branch's ablation (movers give depth, "
        "map points and patches, as a static-world VIO takes them; the LIO still leaves them "
        "out). "
        "The F1 column scores dlivo's per-point dynamic labels; the map columns give SRR / RNR "
        "[%%] of the static map of dlivo and of `--no-dynamic` (the map before / after dynamic "
        "removal), computed after the ATE alignment, whose rotation angle is listed because a "
        "large one moves the whole map off the reference. The colour columns give the share "
        "[%%] of the map's camera-coloured points (one per 2 cm output voxel) whose colour was "
        "read at a pixel that shows a mover in the generator's instance image (or next to one), "
        "then the share of the 0.1 m voxels holding such a point; target: below 1 %%." % seconds)
    out.append("")
    out.append("| sequence | seed | dlivo | --no-dynamic | --no-vio | --no-vio --no-dynamic | "
               "--no-dynamic-patch-mask | "
               "dlivo F1 | dlivo map SRR / RNR | --no-dynamic map SRR / RNR | "
               "dlivo alignment [deg] | dlivo colours from movers: points / 0.1 m voxels | "
               "--no-dynamic colours from movers |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        ev = {k: v["eval"] for k, v in row["runs"].items()}
        cells = (
            row["label"], row["seed"],
            fmt(100.0 * ev["dlivo"]["ate"]["rmse"]), fmt(100.0 * ev["no_dynamic"]["ate"]["rmse"]),
            fmt(100.0 * ev["no_vio"]["ate"]["rmse"]),
            fmt(100.0 * ev["no_vio_no_dynamic"]["ate"]["rmse"]),
            fmt(100.0 * ev["no_patch_mask"]["ate"]["rmse"]),
            fmt(ev["dlivo"]["labels"]["f1"], 3),
            fmt(pct(ev["dlivo"]["map"]["srr"])), fmt(pct(ev["dlivo"]["map"]["rnr"])),
            fmt(pct(ev["no_dynamic"]["map"]["srr"])), fmt(pct(ev["no_dynamic"]["map"]["rnr"])),
            fmt(rotation_deg(ev["dlivo"])),
            color_share(ev["dlivo"], both=True), color_share(ev["no_dynamic"]))
        out.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s / %s | %s / %s | %s | %s | "
                   "%s |" % cells)
    notes = sorted({n for row in rows for r in row["runs"].values()
                    for n in r["eval"].get("notes", []) + r["summary"].get("warnings", [])})
    if notes:
        out += ["", "Notes and warnings the tools printed:", ""] + ["- " + n for n in notes]
    out += ["", "![trajectories](img/trajectories.png)", "",
            "Top view of the ground truth and the aligned estimates of seed %d." % rows[0]["seed"],
            "", "![map before and after](img/map_before_after.png)", "",
            "The static map of the crowd sequence without (left) and with (right) dynamic "
            "removal: the ghost trails of the pedestrians are the difference.", "",
            "Commands:", "", commands_block(runner, cmds), ""]
    return out


def corridor_section(runner, rows, cmds, seconds):
    out = ["## The camera on a LiDAR-degenerate corridor", ""]
    out.append(
        "ATE RMSE [cm] as above, %g s walks along a corridor whose walls give the LiDAR no hold "
        "along its axis and are textured for the camera: dlivo against the LIO alone "
        "(`--no-vio`); target: a ratio of at most 0.5. These runs are not timed." % seconds)
    out.append("")
    out.append("| sequence | seed | dlivo | --no-vio | dlivo / --no-vio |")
    out.append("|---|---|---|---|---|")
    for row in rows:
        livo = 100.0 * row["runs"]["dlivo"]["eval"]["ate"]["rmse"]
        lio = 100.0 * row["runs"]["no_vio"]["eval"]["ate"]["rmse"]
        out.append("| %s | %d | %s | %s | %s |" % (
            CORRIDOR_SETUP[0], row["seq"].seed, fmt(livo), fmt(lio), fmt(livo / lio)))
    out += ["", "Commands:", "", commands_block(runner, cmds), ""]
    return out


def rotation_deg(report):
    """Angle of the ATE alignment's rotation [deg]."""
    R = np.array(report["ate"]["rotation"])
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))))


def timing_rows(rows):
    """Median over all frames of the given runs, per stage [ms/frame], and the real-time factor."""
    cols = {}
    seq_seconds, wall_seconds, cpu_seconds = 0.0, 0.0, 0.0
    for res in rows:
        if cpu_seconds is not None and res.get("cpu_seconds") is not None:
            cpu_seconds += res["cpu_seconds"]
        else:
            cpu_seconds = None
        t = read_timing_csv(os.path.join(res["out"], "timing.csv"))
        for name, values in t.items():
            cols.setdefault(name, []).append(values)
        seq_seconds += res["summary"]["sequence_seconds"]
        wall_seconds += res["summary"]["wall_seconds"]
    cat = {k: np.concatenate(v) for k, v in cols.items()}
    dynamic = sum(cat[c] for c in DYNAMIC_STAGES)
    table = [("dynamic pipeline", float(np.median(dynamic))),
             ("S-T normals", float(np.median(cat["st_normals_ms"]))),
             ("short-term map update", float(np.median(cat["short_term_map_ms"]))),
             ("spatial consistency", float(np.median(cat["consistency_ms"]))),
             ("LIO", float(np.median(cat["lio_ms"]))),
             ("VIO", float(np.median(cat["vio_ms"]))),
             ("maps", float(np.median(cat["map_ms"]))),
             ("read + preprocess + write",
              float(np.median(cat["read_ms"] + cat["preprocess_ms"] + cat["write_ms"]))),
             ("total", float(np.median(cat["total_ms"])))]
    return (table, len(cat["total_ms"]), seq_seconds / wall_seconds if wall_seconds else None,
            seq_seconds / cpu_seconds if cpu_seconds else None)


def timing_section(runner, loc_rows, machine, jobs_note):
    out = ["## Per-module timing", ""]
    out.append(
        "Medians over all frames of the dlivo runs (not the ablations) of the localisation table, "
        "from each run's `timing.csv` [ms/frame]; *dynamic pipeline* is the per-frame sum of the "
        "short-term map, S-T normal (with temporal bins and the delayed queue) and spatial "
        "consistency columns. The real-time factor is sequence seconds / wall seconds summed over "
        "the runs (`summary.json`); above 1 is faster than real time. The CPU-time factor divides "
        "by the CPU seconds (user + system) the runs consumed instead, which a shared machine "
        "inflates less than wall time (the runs use one thread). The paper measured means on "
        "its Corridor sequence on its own computer; these are medians on this machine: %s, "
        "`nproc` = %s, load average %.2f / %.2f / %.2f at the start of the runs (%s)." % (
            machine["cpu"], machine["nproc"], *machine["load"], jobs_note))
    out.append("")
    groups = []
    for setup in LOCALISATION_SETUPS + (CROWD_SETUP, DENSE_CROWD_SETUP):
        runs = [r["runs"]["dlivo"] for r in loc_rows if r["label"] == setup[0]]
        if runs:
            groups.append((setup[0], runs))
    stats = [(name, timing_rows(runs)) for name, runs in groups]
    header = "| stage | " + " | ".join(name for name, _ in stats) + " | paper |"
    out += [header, "|---" * (len(stats) + 2) + "|"]
    for i, (stage, _) in enumerate(stats[0][1][0]):
        cells = [fmt(s[1][0][i][1]) for s in stats]
        out.append("| %s | %s | %s |" % (stage, " | ".join(cells),
                                         fmt(PAPER_TIMING_MS.get(stage))))
    out.append("| frames | %s | |" % " | ".join(str(s[1][1]) for s in stats))
    out.append("| real-time factor | %s | |" % " | ".join(fmt(s[1][2]) for s in stats))
    out.append("| real-time factor on CPU time | %s | |" % " | ".join(fmt(s[1][3]) for s in stats))
    figure_timing([(name, s[0]) for name, s in stats], os.path.join(REPO, "docs", "img",
                                                                     "timing.png"))
    out += ["", "![per-stage timing](img/timing.png)", "",
            "Commands: the dlivo runs of the localisation table above.", ""]
    return out


def invocation(args, runner):
    """The options this page was made with, as typed (the scratch folder as $WORK)."""
    opts = []
    if args.build != "build":
        opts.append("--build " + args.build)
    if args.work:
        opts.append("--work $WORK")
    if args.quick:
        opts.append("--quick")
    if runner.jobs != 1:
        opts.append("--jobs %d" % runner.jobs)
    if args.reuse:
        opts.append("--reuse")
    return "".join(" " + o for o in opts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build",
                    help="build folder with bin/dlivo_* (default build)")
    ap.add_argument("--work", help="scratch folder for sequences and runs (default: a temp dir)")
    ap.add_argument("--quick", action="store_true", help="short sequences, one seed")
    ap.add_argument("--jobs", type=int, default=1,
                    help="parallel sequence generation and known-pose runs (the timed "
                         "localisation runs always run one at a time)")
    ap.add_argument("--keep", action="store_true", help="keep the default temp scratch folder")
    ap.add_argument("--reuse", action="store_true",
                    help="development: skip sequences and runs whose outputs exist in --work "
                         "(the page then says so; timing comes from the earlier runs)")
    args = ap.parse_args()

    build = os.path.abspath(os.path.join(REPO, args.build) if not os.path.isabs(args.build)
                            else args.build)
    for tool in ("dlivo_sim", "dlivo_run", "dlivo_eval"):
        if not os.access(os.path.join(build, "bin", tool), os.X_OK):
            sys.exit("%s/bin/%s not found: build first (scripts/build.sh %s)" % (build, tool,
                                                                                 args.build))
    docs = os.path.join(REPO, "docs")
    own_tmp = args.work is None
    work = os.path.abspath(args.work or tempfile.mkdtemp(prefix="dlivo_results_"))
    if os.path.commonpath([work, docs]) == docs:
        sys.exit("--work must not be inside docs/")
    os.makedirs(work, exist_ok=True)
    os.makedirs(os.path.join(docs, "img"), exist_ok=True)
    runner = Runner(build, work, max(1, args.jobs), args.reuse)

    filter_seconds, loc_seconds = (4.0, 8.0) if args.quick else (10.0, 20.0)
    seeds = (1,) if args.quick else (1, 2)
    machine = machine_description()
    commit = git_commit()
    started = time.time()

    filt_rows, filt_cmds = filtering_experiment(runner, filter_seconds, seeds)
    loc_rows, loc_cmds = localisation_experiment(runner, loc_seconds, seeds)
    corr_rows, corr_cmds = corridor_experiment(runner, loc_seconds, seeds)

    img = os.path.join(docs, "img")
    figure_trajectories(loc_rows, os.path.join(img, "trajectories.png"))
    crowd = next(r for r in loc_rows if r["crowd"])
    figure_map_before_after(os.path.join(crowd["runs"]["no_dynamic"]["out"], "static_map.ply"),
                            os.path.join(crowd["runs"]["dlivo"]["out"], "static_map.ply"),
                            os.path.join(img, "map_before_after.png"), crowd["label"])
    first = loc_rows[0]
    figure_colored_map(os.path.join(first["runs"]["dlivo"]["out"], "static_map.ply"),
                       os.path.join(img, "colored_map.png"),
                       "dlivo's cleaned colored static map, %s, seed %d\n(seen from above, "
                       "below the ceiling)" % (first["label"], first["seed"]))

    jobs_note = ("`--jobs %d`: sequence generation and the known-pose runs in parallel, "
                 "the timed runs one at a time" % runner.jobs)
    page = ["# Results", "",
            "Generated by `scripts/results.py%s` at commit `%s` on %s, in %.0f min. "
            "Do not edit by hand: rerun the script." % (
                invocation(args, runner), commit, datetime.date.today().isoformat(),
                (time.time() - started) / 60.0),
            "",
            "All sequences are synthetic (`dlivo_sim`, exact ground truth in each sequence's "
            "`gt/`); the paper's numbers come from real recordings and are shown for orientation, "
            "not as a like-for-like comparison. How the metrics are defined: "
            "[evaluation.md](evaluation.md).", ""]
    if runner.reused:
        page += ["**%d outputs were reused** from an earlier invocation in the same scratch "
                 "folder (`--reuse`), made with the same build; the timed runs are %s." % (
                     runner.reused, "among them" if runner.reused_timed else "all fresh"), ""]
    if args.quick:
        page += ["**Quick mode**: short sequences and one seed; not the published tables.", ""]
    page += filtering_section(runner, filt_rows, filt_cmds, filter_seconds)
    page += localisation_section(runner, loc_rows, loc_cmds, loc_seconds)
    page += corridor_section(runner, corr_rows, corr_cmds, loc_seconds)
    page += timing_section(runner, loc_rows, machine, jobs_note)
    page += ["## Machine", "",
             "%s, `nproc` = %s, %s; load average at the start %.2f / %.2f / %.2f (the machine "
             "was shared with other jobs)." % (machine["cpu"], machine["nproc"], machine["os"],
                                                *machine["load"]), ""]
    with open(os.path.join(docs, "results.md"), "w") as f:
        f.write("\n".join(page))
    print("wrote docs/results.md in %.1f min" % ((time.time() - started) / 60.0))
    if own_tmp and not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    elif own_tmp:
        print("scratch kept in %s" % work)


if __name__ == "__main__":
    main()
