#!/usr/bin/env python3
"""The two halves of scripts/bench.sh that are easier in Python than in bash.

  bench_report.py startup RAYSPACE OUT.json
      Times `rayspace --version`, `--help`, `render --help` and one small command
      (wall and CPU time of the process, median of 20 runs).
  bench_report.py report DIR OUT.md --compiler CXX --load BEFORE AFTER --repetitions N
      Writes OUT.md from DIR/*_bench.json (Google Benchmark JSON) and DIR/startup.json.
  bench_report.py kernel-table TILER.json PAGE.md --load BEFORE AFTER --repetitions N
      Writes docs/render.md's kernel-cost table (tiler_bench's ratio_to_remap medians
      of the copy path and the plane proxy per kernel) between PAGE.md's markers.
"""
import argparse
import datetime
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

STARTUP_CASES = [
    ["--version"],
    ["--help"],
    ["render", "--help"],
    ["glc", "classify", "examples/glc/pinhole.json"],
]
STARTUP_RUNS = 20


def time_process(argv):
    """Wall and CPU (user + system) seconds of one run of argv."""
    start = time.perf_counter()
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"bench_report.py: {' '.join(argv)} failed")
    return wall, usage.ru_utime + usage.ru_stime


def startup(binary, out):
    cases = []
    for arguments in STARTUP_CASES:
        time_process([binary] + arguments)  # warm the page cache
        runs = [time_process([binary] + arguments) for _ in range(STARTUP_RUNS)]
        cases.append({
            "command": " ".join(["rayspace"] + arguments),
            "wall_ms": 1e3 * statistics.median(wall for wall, _ in runs),
            "cpu_ms": 1e3 * statistics.median(cpu for _, cpu in runs),
        })
    pathlib.Path(out).write_text(json.dumps({"runs": STARTUP_RUNS, "cases": cases}, indent=2))


def number(value):
    """Three significant digits, no exponent for the usual ranges."""
    if value == 0:
        return "0"
    if abs(value) >= 100:
        return f"{value:.0f}"
    return f"{value:.3g}"


def first_line(argv):
    try:
        return subprocess.run(argv, capture_output=True, text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "unknown"


def machine(args, context):
    cpuinfo = pathlib.Path("/proc/cpuinfo").read_text().splitlines()
    model = next((l.split(":", 1)[1].strip() for l in cpuinfo if l.startswith("model name")),
                 platform.processor() or "unknown")
    meminfo = pathlib.Path("/proc/meminfo").read_text().splitlines()
    mem_kb = next(int(l.split()[1]) for l in meminfo if l.startswith("MemTotal"))
    os_release = dict(
        l.split("=", 1) for l in pathlib.Path("/etc/os-release").read_text().splitlines() if "=" in l)
    commit = first_line(["git", "describe", "--always", "--dirty"])
    rows = [
        ("CPU", model),
        ("cores", f"{os.cpu_count()} (benchmark library: {context.get('num_cpus', '?')} at "
                  f"{context.get('mhz_per_cpu', '?')} MHz)"),
        ("memory", f"{mem_kb / 1024 / 1024:.1f} GiB"),
        ("OS", f"{os_release.get('PRETTY_NAME', 'unknown').strip(chr(34))}, "
               f"Linux {platform.release()}"),
        ("compiler", first_line([args.compiler, "--version"])),
        ("build", "Release (scripts/bench.sh)"),
        ("commit", commit),
        ("date", datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")),
        ("load average (1, 5, 15 min)", f"{args.load[0]} before, {args.load[1]} after"),
    ]
    lines = ["| | |", "|---|---|"] + [f"| {key} | {value} |" for key, value in rows]
    return "\n".join(lines)


def benchmark_table(results):
    """One row per benchmark case: the median over the repetitions."""
    rows = [b for b in results["benchmarks"]
            if b.get("aggregate_name", "median") == "median"]
    skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads",
            "iterations", "real_time", "cpu_time", "time_unit", "aggregate_name",
            "aggregate_unit", "family_index", "per_family_instance_index", "label",
            "error_occurred", "error_message"}
    counters = []
    for row in rows:
        for key in row:
            if key not in skip and key not in counters:
                counters.append(key)
    has_label = any(row.get("label") for row in rows)
    header = ["case"] + (["label"] if has_label else []) + ["real time", "CPU time"] + counters
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        unit = row.get("time_unit", "ns")
        cells = [f"`{row['run_name']}`"] + ([row.get("label", "")] if has_label else [])
        cells += [f"{number(row['real_time'])} {unit}", f"{number(row['cpu_time'])} {unit}"]
        cells += [number(row[c]) if c in row else "" for c in counters]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def report(args):
    directory = pathlib.Path(args.directory)
    benches = sorted(directory.glob("*_bench.json"))
    contexts = [json.loads(p.read_text())["context"] for p in benches]
    parts = [
        "# Benchmarks",
        "",
        "Written by `scripts/bench.sh` (do not edit by hand; run it again). Each table is one",
        "program of `bench/` (Google Benchmark), one row per case: the median of "
        f"{args.repetitions} repetitions.",
        "Rates are per second of real time. Source comments in `bench/` say what each case",
        "measures; `ratio_to_remap` is the case's output rate over `cv::remap` (INTER_LINEAR,",
        "same output size) measured in the same run, so it is comparable across machines.",
        "",
        "## Machine",
        "",
        machine(args, contexts[0] if contexts else {}),
    ]
    startup_file = directory / "startup.json"
    if startup_file.exists():
        startup_results = json.loads(startup_file.read_text())
        parts += [
            "",
            "## Start-up (`rayspace`)",
            "",
            "Median of " + str(startup_results["runs"]) + " runs of the process: wall time and "
            "CPU time (user + system). `--version` and `--help` do not load the library "
            "(docs/cli.md); `glc classify` does.",
            "",
            "| command | wall | CPU |",
            "|---|---|---|",
        ]
        for case in startup_results["cases"]:
            parts.append(f"| `{case['command']}` | {case['wall_ms']:.0f} ms | "
                         f"{case['cpu_ms']:.0f} ms |")
    for path in benches:
        parts += ["", f"## {path.stem}", "", benchmark_table(json.loads(path.read_text()))]
    pathlib.Path(args.output).write_text("\n".join(parts) + "\n")


# docs/render.md's kernel-cost table: (row label, case per kernel bilinear, bicubic, lanczos3).
KERNEL_TABLE_ROWS = [
    ("copy path", ["BM_Tiler/mode:0/views:1/real_time",
                   "BM_TilerKernel/mode:0/views:1/kernel:1/real_time",
                   "BM_TilerKernel/mode:0/views:1/kernel:2/real_time"]),
    ("light field, plane, 1 view", ["BM_Tiler/mode:1/views:1/real_time",
                                    "BM_TilerKernel/mode:1/views:1/kernel:1/real_time",
                                    "BM_TilerKernel/mode:1/views:1/kernel:2/real_time"]),
]


KERNEL_TABLE_MARKERS = ("<!-- scripts/bench.sh: kernel costs begin -->",
                        "<!-- scripts/bench.sh: kernel costs end -->")


def ratio(value):
    """A ratio to cv::remap with two significant digits: 0.55x, 0.040x, 1.2x, 12x."""
    return f"{value:#.2g}".rstrip(".") + "x"


def kernel_table(args):
    results = json.loads(pathlib.Path(args.results).read_text())
    medians = {b["run_name"]: b for b in results["benchmarks"]
               if b.get("aggregate_name", "median") == "median"}
    missing = [case for _, cases in KERNEL_TABLE_ROWS for case in cases if case not in medians]
    if missing:
        sys.exit(f"bench_report.py: {args.results} has no median of {', '.join(missing)}")
    cpuinfo = pathlib.Path("/proc/cpuinfo").read_text().splitlines()
    model = next((l.split(":", 1)[1].strip() for l in cpuinfo if l.startswith("model name")),
                 platform.processor() or "unknown")
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
    lines = [
        f"Measured {date} on {platform.node()} ({model}, {os.cpu_count()} cores; load average "
        f"{args.load[0]} before, {args.load[1]} after) by `scripts/bench.sh`: medians of "
        f"{args.repetitions} repetitions of `ratio_to_remap`.",
        "",
        "| | bilinear | bicubic | lanczos3 |",
        "|---|---|---|---|",
    ]
    for label, cases in KERNEL_TABLE_ROWS:
        cells = [ratio(medians[case]["ratio_to_remap"]) for case in cases]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    page = pathlib.Path(args.page)
    text = page.read_text()
    begin, end = KERNEL_TABLE_MARKERS
    if begin not in text or end not in text:
        sys.exit(f"bench_report.py: {page} has no markers {begin} ... {end}")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    page.write_text(head + begin + "\n" + "\n".join(lines) + "\n" + end + tail)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    startup_parser = commands.add_parser("startup")
    startup_parser.add_argument("binary")
    startup_parser.add_argument("output")
    report_parser = commands.add_parser("report")
    report_parser.add_argument("directory")
    report_parser.add_argument("output")
    report_parser.add_argument("--compiler", required=True)
    report_parser.add_argument("--load", nargs=2, required=True)
    report_parser.add_argument("--repetitions", required=True)
    table_parser = commands.add_parser("kernel-table")
    table_parser.add_argument("results")
    table_parser.add_argument("page")
    table_parser.add_argument("--load", nargs=2, required=True)
    table_parser.add_argument("--repetitions", required=True)
    args = parser.parse_args()
    if args.command == "startup":
        startup(args.binary, args.output)
    elif args.command == "kernel-table":
        kernel_table(args)
    else:
        report(args)


if __name__ == "__main__":
    main()
