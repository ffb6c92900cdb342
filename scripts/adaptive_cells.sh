#!/usr/bin/env bash
# Adapted cells against uniform ones on the demo's layout, for docs/layout.md:
# builds rayspace, runs `rayspace demo` (out/demo) if it has not run, renders the
# layout with uniform cells of 2, 4, 8, 16 and 32 px and with "cell_px": "auto",
# each with --ground-truth, and writes the table between the markers in
# docs/layout.md, naming the machine.
#
# Columns: triangles; how far each mesh's rays are from the 2 px grid's (the PSNR
# of the ray-traced image of its rays against the ray-traced image of the 2 px
# grid's rays, idiff over all pixels and channels; 99 = identical); the render's
# PSNR against its own truth (all compared pixels and the ray-looked-up bands,
# depth maps ray traced); CPU seconds of the whole `render -j 1` process (user
# time, the least of 3 runs).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-release.sh --demo rayspace
work=out/adaptive_cells
mkdir -p "$work"
cells=(2 4 8 16 32 auto)
for c in "${cells[@]}"; do
  python3 - out/demo/layout.json "out/demo/layout_cells_$c.json" "$c" <<'PY'
import json, sys
source, target, cell = sys.argv[1:4]
layout = json.load(open(source))
layout["mesh"] = {"cell_px": cell if cell == "auto" else int(cell)}
json.dump(layout, open(target, "w"), indent=2)
PY
  best=""
  for run in 1 2 3; do
    t=$( { /usr/bin/time -f "%U" build/cli/rayspace render "out/demo/layout_cells_$c.json" \
           -o "$work/pano_$c.png" --ground-truth "$work/truth_$c.png" \
           --report "$work/report_$c.json" -q -j 1 2>&1 >/dev/null; } | tail -1)
    if [ -z "$best" ] || python3 -c "import sys; sys.exit(not $t < $best)"; then best=$t; fi
  done
  echo "$best" > "$work/cpu_$c.txt"
  if [ "$c" = 2 ]; then
    echo 99 > "$work/field_$c.txt"
  else
    snr=$( (idiff "$work/truth_2.png" "$work/truth_$c.png" 2>&1 || true) | sed -n 's/.*Peak SNR = //p')
    echo "${snr:-99}" > "$work/field_$c.txt"
  fi
done

cpu=$(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //')
load=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$work" docs/layout.md "$cpu" "$(nproc)" "$load" "${cells[@]}" <<'PY'
import json, sys
work, doc_path, cpu, cores, load = sys.argv[1:6]
cells = sys.argv[6:]
begin, end = "<!-- adaptive_cells.sh: begin -->", "<!-- adaptive_cells.sh: end -->"
lines = [begin, "",
         f"Measured by `scripts/adaptive_cells.sh` on {cpu} ({cores} cores, load average "
         f"{load} at the end); the demo's layout with its ray-traced depth maps.", "",
         "| cells | triangles | rays vs the 2 px grid (PSNR dB) | PSNR dB | transition PSNR dB | CPU s |",
         "| --- | ---: | ---: | ---: | ---: | ---: |"]
for c in cells:
    report = json.load(open(f"{work}/report_{c}.json"))
    mesh, accuracy = report["mesh"], report["accuracy"]
    field = float(open(f"{work}/field_{c}.txt").read())
    cpu_s = float(open(f"{work}/cpu_{c}.txt").read())
    name = f"{c} px" if c != "auto" else "auto (" + "..".join(
        str(v) for v in mesh["adaptive"]["cell_px_range"]) + " px, " + str(
        mesh["adaptive"]["cells"]) + " cells)"
    lookup = accuracy["regions"]["ray_lookup"]["psnr_db"]
    lines.append(f"| {name} | {mesh['triangles']} | {field:.2f} | {accuracy['psnr_db']:.2f} | "
                 f"{lookup:.2f} | {cpu_s:.2f} |")
lines += ["", end]
doc = open(doc_path).read()
head, rest = doc.split(begin, 1)
_, tail = rest.split(end, 1)
open(doc_path, "w").write(head + "\n".join(lines) + tail)
PY
echo "adaptive_cells: wrote docs/layout.md" >&2
