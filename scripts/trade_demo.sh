#!/usr/bin/env bash
# The speed-accuracy trade of the demo's layout, for docs/trade.md: builds
# rayspace, runs `rayspace demo` (out/demo) if it has not run, sweeps the default
# grid with `rayspace trade` (out/trade) and writes docs/trade.md's measured
# table, the README's short one (the Pareto front and the layout's own row) and
# docs/figures/trade_demo.png, naming the machine they come from.
# Extra arguments go to `rayspace trade` (e.g. --repeat 5).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-release.sh --demo rayspace
build/cli/rayspace trade out/demo/layout.json -o out/trade --target-db 35 "$@"
mkdir -p docs/figures
cp out/trade/trade.png docs/figures/trade_demo.png

cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
load=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - out/trade/trade.json docs/trade.md "$cpu" "$(nproc)" "$load" <<'PY'
import json, sys
trade_path, doc_path, cpu, cores, load = sys.argv[1:6]
trade = json.load(open(trade_path))
doc = open(doc_path).read()
begin, end = "<!-- trade_demo.sh: begin -->", "<!-- trade_demo.sh: end -->"
lines = [begin, "",
         f"Measured by `scripts/trade_demo.sh` on {cpu} ({cores} cores, load average {load} "
         f"at the end), {trade['repeat']} timed runs per configuration, truth: "
         f"{trade['truth']['kind'].replace('_', ' ')} (supersampling "
         f"{trade['truth'].get('supersampling', '-')}).", "",
         "| cell px | samples | views | proxy | seconds | PSNR dB | transition PSNR dB | SSIM | Pareto | layout |",
         "| ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | :---: | :---: |"]
def f(v, d):
    return "-" if v is None else f"{v:.{d}f}"
for r in sorted(trade["rows"], key=lambda r: r["seconds"]):
    c = r["config"]
    lines.append(f"| {c['cell_px']} | {c['supersampling']} | {c['views']} | {c['proxy']} | "
                 f"{r['seconds']:.2f} | {f(r['psnr_db'], 2)} | {f(r['ray_lookup_psnr_db'], 2)} | "
                 f"{f(r['ssim'], 3)} | {'yes' if r['pareto'] else ''} | "
                 f"{'yes' if r['layout_default'] else ''} |")
if "target" in trade:
    t = trade["target"]
    if t.get("row") is not None:
        c = t["config"]
        lines += ["", f"Fastest configuration reaching {t['psnr_db']} dB: cell {c['cell_px']} px, "
                  f"{c['supersampling']} samples, {c['views']} views, {c['proxy']} "
                  f"({t['reached_db']:.2f} dB, {t['seconds']:.2f} s)."]
    else:
        lines += ["", f"No configuration reaches {t['psnr_db']} dB."]
lines += ["", "![time against PSNR](figures/trade_demo.png)", "", end]
head, rest = doc.split(begin, 1)
_, tail = rest.split(end, 1)
open(doc_path, "w").write(head + "\n".join(lines) + tail)

# README: the Pareto front and the layout's own row, and the plot.
readme_path = "README.md"
readme = open(readme_path).read()
short = [begin, "",
         f"The demo's trade, measured by `scripts/trade_demo.sh` on {cpu} ({cores} cores, load "
         f"average {load}): {len(trade['rows'])} configurations, of which the Pareto front "
         f"and the layout's own are below (all of them in [docs/trade.md](docs/trade.md)). "
         f"PSNR against the ray-traced truth of each configuration's own rays; the "
         f"transition PSNR is over the ray-looked-up bands.", "",
         "| cell px | samples | views | proxy | seconds | PSNR dB | transition PSNR dB | Pareto | layout |",
         "| ---: | ---: | ---: | --- | ---: | ---: | ---: | :---: | :---: |"]
for r in sorted(trade["rows"], key=lambda r: r["seconds"]):
    if not (r["pareto"] or r["layout_default"]):
        continue
    c = r["config"]
    short.append(f"| {c['cell_px']} | {c['supersampling']} | {c['views']} | {c['proxy']} | "
                 f"{r['seconds']:.2f} | {f(r['psnr_db'], 2)} | {f(r['ray_lookup_psnr_db'], 2)} | "
                 f"{'yes' if r['pareto'] else ''} | {'yes' if r['layout_default'] else ''} |")
short += ["", "![time against PSNR](docs/figures/trade_demo.png)", "", end]
head, rest = readme.split(begin, 1)
_, tail = rest.split(end, 1)
open(readme_path, "w").write(head + "\n".join(short) + tail)
PY
echo "trade_demo: wrote docs/trade.md, README.md and docs/figures/trade_demo.png" >&2
