#!/usr/bin/env bash
# The Slurm path on a real cluster: starts a single-node Slurm cluster on this
# machine (munged, slurmctld and slurmd on localhost, generated slurm.conf, all
# state in a temporary folder, free ports), renders a small layout in 3 parts
# through `rayspace slurm` (job array + dependent merge job), waits for both jobs
# and checks that the merged image has the bytes of the single-process render.
# Stops the daemons it started and removes the folder on exit.
#
# Usage: scripts/slurm_test.sh [RAYSPACE_BINARY]   (default build/cli/rayspace)
# Installs slurm-wlm and munge with apt-get when they are missing (as root).
# Exit codes: 0 passed, 1 failed, 77 skipped: this machine cannot run a Slurm
# node (not root, packages missing and not installable, or a daemon does not
# start); the reason is printed. ctest reports 77 as skipped (SKIP_RETURN_CODE).
set -euo pipefail

readonly skip_code=77
readonly wait_seconds=${SLURM_TEST_WAIT:-240}
rayspace=$(realpath "${1:-build/cli/rayspace}")
say() { echo "slurm_test: $*" >&2; }
skip() { say "SKIPPED: $*"; exit "$skip_code"; }
fail() { say "FAILED: $*"; exit 1; }
[ -x "$rayspace" ] || fail "$rayspace: no rayspace binary"

# --- Packages and privileges. slurmd starts jobs as their user: it runs as root.
[ "$(id -u)" -eq 0 ] || skip "slurmd must run as root to start jobs; run this as root"
missing=()
for package in slurm-wlm munge; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$package")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}"; } \
    >/dev/null 2>&1 || skip "cannot install ${missing[*]} with apt-get"
fi
for program in munged slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$program" >/dev/null || skip "$program: not found after installing slurm-wlm and munge"
done

# --- A private cluster in a temporary folder.
dir=$(mktemp -d /tmp/rayspace_slurm.XXXXXX)
chmod 755 "$dir"  # munge wants its socket's folders world-executable
mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
chmod 700 "$dir/munge"
started=()  # pid files of the daemons this script started
cleanup() {
  local code=$?
  set +e
  for pid_file in "${started[@]}"; do
    [ -s "$pid_file" ] && kill "$(cat "$pid_file")" 2>/dev/null
  done
  for pid_file in "${started[@]}"; do  # wait for them to exit (at most ~10 s)
    for _ in $(seq 50); do
      [ -s "$pid_file" ] && kill -0 "$(cat "$pid_file")" 2>/dev/null || break
      sleep 0.2
    done
  done
  if [ "$code" -ne 0 ] && [ "$code" -ne "$skip_code" ]; then
    for log in "$dir"/log/*.log "$dir"/out/.merged.png.slurm/*.log; do
      [ -f "$log" ] && { say "--- $log"; tail -n 20 "$log" >&2; }
    done
  fi
  rm -rf "$dir"
  exit "$code"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

free_port() {  # a port nothing listens on
  local port
  for _ in $(seq 100); do
    port=$((20000 + RANDOM % 20000))
    ss -ltnH "sport = :$port" 2>/dev/null | grep -q . || { echo "$port"; return; }
  done
  fail "no free TCP port"
}

dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/socket" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
  --seed-file="$dir/munge/seed" || skip "munged does not start: $(tail -n 1 "$dir/log/munged.log" 2>/dev/null)"
started+=("$dir/munge/munged.pid")

host=$(hostname -s)
node=$(slurmd -C 2>/dev/null | head -n 1) || true
[[ "$node" == NodeName=* ]] || skip "slurmd -C cannot describe this machine"
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done
cat >"$dir/slurm.conf" <<CONF
ClusterName=rayspace-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=rayspace Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
slurmctld -f "$SLURM_CONF" >/dev/null 2>&1 || skip "slurmctld does not start: $(tail -n 1 "$dir/log/slurmctld.log" 2>/dev/null)"
started+=("$dir/slurmctld.pid")
slurmd -f "$SLURM_CONF" >/dev/null 2>&1 || skip "slurmd does not start on this machine: $(tail -n 1 "$dir/log/slurmd.log" 2>/dev/null)"
started+=("$dir/slurmd.pid")
state=""
for _ in $(seq 60); do
  state=$(sinfo -h -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.5
done
[ "$state" = idle ] || skip "the node does not come up (sinfo: '${state}'): $(tail -n 1 "$dir/log/slurmd.log" 2>/dev/null)"
say "cluster up: node $host, slurmctld :$ctld_port, slurmd :$slurmd_port"

# --- A small layout: three views of a 6-frame flight, blended where they overlap.
"$rayspace" synth flight -o "$dir/flight" --frames 6 --from -30 0 --to 30 0 --width 96 \
  --height 72 -q
cat >"$dir/layout.json" <<JSON
{"version": 1, "sequence": "flight/views.json",
 "output": {"width": 136, "height": 96}, "mesh": {"cell_px": 8},
 "radiance": {"proxy": "auto", "views": 2},
 "fragments": [
  {"source": {"view": "000000"}, "placement": {"translate": [72, 0.5], "rotate_deg": 90}},
  {"source": {"view": "000003"}, "placement": {"translate": [109, 0.5], "rotate_deg": 90}},
  {"source": {"view": "000005"}, "placement": {"translate": [136, 0.5], "rotate_deg": 90}}]}
JSON
"$rayspace" render "$dir/layout.json" -o "$dir/single.png" -q

# --- Through Slurm: 3 array tasks and the merge job.
mkdir -p "$dir/out"
ids=$(cd "$dir" && "$rayspace" slurm layout.json -o out/merged.png --parts 3 --time 5) ||
  fail "rayspace slurm did not submit"
render_job=$(awk '$1 == "render" {print $2}' <<<"$ids")
merge_job=$(awk '$1 == "merge" {print $2}' <<<"$ids")
[ -n "$render_job" ] && [ -n "$merge_job" ] || fail "no job ids in: $ids"
say "submitted: render array $render_job, merge $merge_job"
deadline=$((SECONDS + wait_seconds))
while [ -n "$(squeue -h -j "$render_job,$merge_job" 2>/dev/null)" ]; do
  [ "$SECONDS" -lt "$deadline" ] || fail "jobs still queued or running after ${wait_seconds} s: $(squeue -h -j "$render_job,$merge_job")"
  sleep 1
done
work="$dir/out/.merged.png.slurm"
for k in 1 2 3; do
  [ -f "$work/part-$k-of-3.exr" ] || fail "part $k/3 was not written"
done
[ -f "$dir/out/merged.png" ] || fail "the merge job wrote no image"
cmp "$dir/single.png" "$dir/out/merged.png" ||
  fail "merged image differs from the single-process render"
say "passed: 3 parts merged through Slurm equal the single-process render byte for byte"
