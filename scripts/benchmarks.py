#!/usr/bin/python3
"""Run every bench_* executable of a build and write docs/benchmarks.md.

Each benchmark runs with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true and
the page shows the medians of the five repetitions; bench_lio runs each whole sequence once
(Iterations(1), its counters are already medians over the frames of the sequence). Speed-ups
are baseline CPU time / CPU time against the bench's own baseline (e.g. the naive kd-tree
S-T normals of bench_st_normal); nothing on the page is typed by hand.

Usage (Debian's python3, from the repository root):
    scripts/benchmarks.py [--build build] [--work DIR] [--only bench_st_normal,...]
"""

import argparse
import datetime
import fnmatch
import json
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# How each bench is run: extra arguments (the bench's own source comments say which).
DEFAULT_ARGS = ["--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true"]
BENCH_ARGS = {
    # One pass over each 20 s sequence per case; counters are per-frame medians already.
    "bench_lio": [],
}
# Each bench's own baseline: benchmark name pattern -> the baseline benchmark's name.
BASELINES = {
    "bench_st_normal": [("BM_StNormal_Ours/*", "BM_StNormal_NaiveKdTree"),
                        ("BM_Eigen4_Jacobi", "BM_Eigen4_EigenGeneric")],
    "bench_voxel_map": [("BM_KnnPlaneFit/5", "BM_Knn/5"), ("BM_KnnPlaneFit/10", "BM_Knn/10")],
    "bench_dynamic": [("BM_Dynamic_Office_NoTD*", "BM_Dynamic_Office/iterations:40"),
                      ("BM_Dynamic_Corridor_Walk/*", "BM_Dynamic_Corridor_Walk_NoSkip/iterations:40")],
    "bench_io": [("BM_PngDecode", "BM_PngDecode_Libpng")],
}
# The paper's per-frame means (Computational Time Analysis), to read next to a counter [ms].
PAPER_MS = {
    "bench_dynamic": ("total_ms", 36.22, "dynamic pipeline"),
    "bench_lio": ("lio_ms", 9.53, "LIO"),
}
WHAT = {
    "bench_st_normal": "S-T normals of one frame's query points on a 10-sweep office "
                       "short-term map (ours: incremental voxel grid, bin-capped exact knn, "
                       "Jacobi 4x4; baseline: nanoflann kd-tree rebuilt per frame, plain knn, "
                       "Eigen's generic solver); items = query points, for the Eigen4 rows "
                       "4x4 eigen-decompositions. Arguments of Ours: per-bin cap / map voxel "
                       "[mm].",
    "bench_dynamic": "The whole dynamic stage (`classify()`) per frame on simulated OS1-32 "
                     "sequences and the Mid-360 street drive (its sensor's detector settings) "
                     "with true poses, 40 frames after a 20-frame warm-up; counters are "
                     "per-stage medians [ms] and per-frame counts.",
    "bench_lio": "The LIO stage per frame on generated 20 s sequences, one pass each, with the "
                 "estimator settings dlivo_run takes for each sensor (its traits' downsampling "
                 "and map voxels) and the generator's static labels as a perfect dynamic "
                 "detector; ATE in cm. The "
                 "counters are per-frame medians of thread CPU time [ms]; the wall-time column "
                 "is the bench's manual time (the sum of those CPU times over the sequence), the "
                 "CPU-time column also counts generating the sequence.",
    "bench_io": "Decoding one 640 x 480 RGB camera PNG (the generator's office frames, "
                "encoded as its sequence writer does): `decode_png`, which takes the fast path "
                "(libdeflate and our unfilter) when built with libdeflate, against libpng alone.",
    "bench_manifold": "SO(3) operations, one IESKF update (4 iterations) against the number of "
                      "residuals, IMU propagation of one 0.1 s scan.",
    "bench_vio": "VIO building blocks at 640 x 480 and the whole VIO stage of one camera frame. "
                 "Argument of ResidualsAndJacobians500: pyramid level.",
    "bench_voxel_map": "Long-term voxel map: insert and k-nearest-neighbour queries (argument: "
                       "k), with and without the plane fit.",
}
# Counters that Google Benchmark stores as seconds per item (kIsRate | kInvert).
INVERSE_RATES = {"per_point": "point", "ns_per_patch": "patch",
                 "ns_per_residual_iteration": "residual-iteration"}
# Counters not worth a column (constant bookkeeping).
SKIP_COUNTERS = {"repetitions", "threads", "iterations"}


def show(cmd, work):
    out = []
    for arg in cmd:
        arg = arg.replace(work, "$WORK")
        if arg.startswith(REPO + os.sep):
            arg = os.path.relpath(arg, REPO)
        out.append(arg if "$WORK" in arg else shlex.quote(arg))
    return " ".join(out)


def machine():
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    nproc = subprocess.run(["nproc"], stdout=subprocess.PIPE, text=True).stdout.strip()
    return cpu, nproc, platform.platform()


def git_commit():
    res = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    return res.stdout.strip() or "unknown"


def num(v):
    if abs(v) >= 100:
        return "%.0f" % v
    if abs(v) >= 10:
        return "%.1f" % v
    if abs(v) >= 1:
        return "%.2f" % v
    return "%.3g" % v


UNITS = (("ns", 1.0), ("us", 1e3), ("ms", 1e6), ("s", 1e9))


def duration(value, unit):
    """A time in the largest unit that keeps it at or above 1 (4407092 ns -> 4.41 ms)."""
    ns = value * dict(UNITS)[unit]
    name, scale = UNITS[0]
    for n, sc in UNITS:
        if ns >= sc:
            name, scale = n, sc
    return "%s %s" % (num(ns / scale), name)


def medians(report):
    """name -> benchmark entry: the median aggregate, or the single iteration run."""
    out = {}
    for b in report.get("benchmarks", []):
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                out[b["run_name"]] = b
        else:
            out.setdefault(b.get("run_name", b["name"]), b)
    return out


def counters(entry):
    std = {"name", "family_index", "per_family_instance_index", "run_name", "run_type",
           "repetitions", "repetition_index", "threads", "iterations", "real_time", "cpu_time",
           "time_unit", "aggregate_name", "aggregate_unit", "label", "error_occurred",
           "error_message"}
    return {k: v for k, v in entry.items() if k not in std and k not in SKIP_COUNTERS and
            isinstance(v, (int, float))}


def fmt_counter(name, v):
    if name == "items_per_second":
        return "%s items/s" % num(v)
    if name in INVERSE_RATES:  # kInvert rate counters hold seconds per item
        return "%s ns/%s" % (num(v * 1e9), INVERSE_RATES[name])
    return "%s=%s" % (name, num(v))


def section(bench, entries, cmd, work):
    out = ["## %s" % bench, "", WHAT.get(bench, ""), ""]
    base = {}
    for pattern, baseline in BASELINES.get(bench, []):
        for name in entries:
            if fnmatch.fnmatchcase(name, pattern) and baseline in entries:
                base[name] = baseline
    paper = PAPER_MS.get(bench)
    head = "| benchmark | median wall time | median CPU time | speed-up vs baseline (CPU) |"
    if paper:
        head += " paper %s [ms] |" % paper[2]
    out += [head + " counters (medians) |", "|---" * (head.count("|") - 1 + 1) + "|"]
    for name, e in entries.items():
        unit = e.get("time_unit", "ns")
        cells = ["`%s`" % name, duration(e["real_time"], unit), duration(e["cpu_time"], unit)]
        if name in base:
            b = entries[base[name]]
            # CPU time: on a shared machine the wall time also counts the waits for a core.
            ratio = b["cpu_time"] / e["cpu_time"] if e["cpu_time"] > 0 else float("nan")
            cells.append("%s x (vs `%s`)" % (num(ratio), base[name]))
        else:
            cells.append("")
        c = counters(e)
        if paper:
            cells.append("%s (ours %s)" % (paper[1], num(c[paper[0]])) if paper[0] in c else "")
        cells.append(", ".join(fmt_counter(k, v) for k, v in sorted(c.items())))
        out.append("| " + " | ".join(cells) + " |")
    out += ["", "```", show(cmd, work), "```", ""]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build",
                    help="build folder with bin/bench_* (default build)")
    ap.add_argument("--work", help="folder for the JSON reports (default: a temp dir)")
    ap.add_argument("--only", help="comma-separated bench names (default: every bench/*.cpp)")
    ap.add_argument("--out", default=os.path.join("docs", "benchmarks.md"),
                    help="page to write (default docs/benchmarks.md)")
    args = ap.parse_args()

    build = os.path.join(REPO, args.build) if not os.path.isabs(args.build) else args.build
    names = sorted(f[:-4] for f in os.listdir(os.path.join(REPO, "bench")) if f.endswith(".cpp"))
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    work = os.path.abspath(args.work or tempfile.mkdtemp(prefix="dlivo_bench_"))
    os.makedirs(work, exist_ok=True)
    cpu, nproc, osname = machine()
    load_before = os.getloadavg()
    started = time.time()
    body = []
    for bench in names:
        exe = os.path.join(build, "bin", bench)
        if not os.access(exe, os.X_OK):
            sys.exit("%s not found: build first (scripts/build.sh %s)" % (exe, args.build))
        report_path = os.path.join(work, bench + ".json")
        cmd = [exe, *BENCH_ARGS.get(bench, DEFAULT_ARGS), "--benchmark_out=" + report_path,
               "--benchmark_out_format=json"]
        t0 = time.time()
        res = subprocess.run(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True)
        if res.returncode != 0:
            sys.exit("failed: %s\n%s" % (show(cmd, work), res.stderr[-2000:]))
        print("  %6.1f s  %s" % (time.time() - t0, show(cmd, work)), flush=True)
        with open(report_path) as f:
            report = json.load(f)
        body += section(bench, medians(report), cmd, work)
    load_after = os.getloadavg()
    page = ["# Benchmarks", "",
            "Generated by `scripts/benchmarks.py` at commit `%s` on %s (%.0f min). Do not edit by "
            "hand: rerun the script." % (git_commit(), datetime.date.today().isoformat(),
                                          (time.time() - started) / 60.0), "",
            "Machine: %s, `nproc` = %s, %s. Load average %.2f / %.2f / %.2f before and "
            "%.2f / %.2f / %.2f after the runs: the machine was shared with other builds, so "
            "wall times carry that noise (time waiting for a core); CPU times and the speed-ups, "
            "computed from CPU times, are steadier." % (
                cpu, nproc, osname, *load_before, *load_after), "",
            "Every number is the median of five repetitions (Google Benchmark's `median` "
            "aggregate) unless the section says otherwise; `$WORK` is the scratch folder of the "
            "JSON reports. The whole pipeline's per-stage timing on full sequences is in "
            "[results.md](results.md#per-module-timing).", ""]
    with open(os.path.join(REPO, args.out), "w") as f:
        f.write("\n".join(page + body))
    print("wrote %s" % args.out)


if __name__ == "__main__":
    main()
