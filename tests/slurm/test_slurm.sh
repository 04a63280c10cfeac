#!/bin/bash
# sweep --slurm: the job-array scripts (docs/analysis.md, "On a Slurm cluster").
#
#   test_slurm.sh hand    CLI SOURCE_DIR   the scripts run by hand, without a scheduler
#   test_slurm.sh cluster CLI SOURCE_DIR   a private single-node Slurm (Debian's slurm-wlm and
#                                          munge: its own slurm.conf, spool, state and munge key in
#                                          a temporary folder; slurmctld and slurmd on localhost),
#                                          the plan submitted with --submit
#
# Both check the merged table byte for byte against the one-process run. The cluster mode needs
# root (slurmd runs jobs as their user and must switch to it); not root: skipped (exit 77).
# Every daemon it started is stopped on exit, also when a check fails.
set -euo pipefail
mode=$1
cli=$(readlink -f "$2")
src=$(readlink -f "$3")

work=$(mktemp -d "${TMPDIR:-/tmp}/tcpfinger-slurm-$mode.XXXXXX")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cd "$work"
cp -r "$src/examples" .
"$cli" sweep examples/sweep.toml -o one.csv 2>/dev/null

# a bad request: exit 2 with one line naming the option, and nothing written
expect_bad() {
  local want=$1; shift
  local err rc=0
  err=$("$cli" "$@" 2>&1 >/dev/null) || rc=$?
  [ "$rc" = 2 ] || fail "$* exited $rc, expected 2 ($err)"
  [[ "$err" == *"$want"* ]] || fail "$*: '$err' does not say '$want'"
  [ "$(echo "$err" | wc -l)" = 1 ] || fail "$*: more than one line: $err"
}

if [ "$mode" = hand ]; then
  expect_bad "--slurm and --shard: choose one" sweep examples/sweep.toml -o m.csv --slurm p --shard 1/2
  expect_bad "--tasks needs --slurm DIR" sweep examples/sweep.toml -o m.csv --tasks 4
  expect_bad "--slurm needs -o OUT.csv" sweep examples/sweep.toml --slurm p
  expect_bad "--tasks 100: expected at most the plan's 64 runs" \
    sweep examples/sweep.toml -o m.csv --slurm p --tasks 100
  expect_bad "--time '90': expected HH:MM:SS" sweep examples/sweep.toml -o m.csv --slurm p --time 90
  for t in 1:2:3 123:00:00 1-:00:00 -01:00:00 01:00:0x 01:00:00-; do
    expect_bad "--time '$t': expected HH:MM:SS" sweep examples/sweep.toml -o m.csv --slurm p --time "$t"
  done
  expect_bad "--partition 'a b': expected a partition name" \
    sweep examples/sweep.toml -o m.csv --slurm p --partition 'a b'
  for t in 1:00:00 12-01:00:00; do
    "$cli" sweep examples/sweep.toml -o m.csv --slurm ok --time "$t" > /dev/null ||
      fail "--time $t refused"
    grep -q "^#SBATCH --time=$t\$" ok/run.sbatch || fail "time directive $t"
    rm -rf ok
  done
  expect_bad "expected a CSV file" sweep examples/sweep.toml -o m.mat --slurm p
  [ ! -e p ] || fail "a refused plan left its folder"

  "$cli" sweep examples/sweep.toml -o merged.csv --slurm plan --tasks 5 --max-running 2 \
    --partition debug --time 00:10:00 > said.txt
  grep -q "64 runs in 5 Slurm array tasks" said.txt || fail "plan summary: $(cat said.txt)"
  grep -q '^#SBATCH --array=0-4%2$' plan/run.sbatch || fail "array directive"
  grep -q '^#SBATCH --partition=debug$' plan/run.sbatch || fail "partition directive"
  grep -q '^#SBATCH --time=00:10:00$' plan/run.sbatch || fail "time directive"
  for t in 0 1 2 3 4; do SLURM_ARRAY_TASK_ID=$t bash plan/run.sbatch 2>/dev/null; done
  # a missing shard: the merge names the task and how to rerun it, and writes nothing
  rm plan/shards/shard_3.csv
  rc=0; err=$(bash plan/merge.sbatch 2>&1) || rc=$?
  [ "$rc" = 1 ] || fail "merge with a missing shard exited $rc"
  [[ "$err" == *"1 of 5 task(s) did not finish: 3 "* ]] || fail "merge message: $err"
  [[ "$err" == *"sbatch --array=3 "* ]] || fail "merge message without the rerun: $err"
  [ ! -e merged.csv ] || fail "a failed merge wrote merged.csv"
  SLURM_ARRAY_TASK_ID=3 bash plan/run.sbatch 2>/dev/null
  bash plan/merge.sbatch 2>/dev/null
  cmp merged.csv one.csv || fail "merged table differs from the one-process run"
  # an out-of-range task id and a second plan into a folder with shards are refused
  rc=0; SLURM_ARRAY_TASK_ID=5 bash plan/run.sbatch 2>/dev/null || rc=$?
  [ "$rc" = 2 ] || fail "task 5 of 5 exited $rc"
  expect_bad "holds shards of an earlier plan" sweep examples/sweep.toml -o m2.csv --slurm plan
  echo "hand: merged table identical to the one-process run (64 runs, 5 tasks)"

  # sensitivity (sobol): the tasks write run shards, the merge job merges them into
  # plan/runs.csv and computes the indices into -o and --json: the one-process run's bytes
  gsa=(sensitivity examples/sensitivity_sobol.toml --set sensitivity.samples=8)
  "$cli" "${gsa[@]}" -o gsa_one.csv --json gsa_one.json > /dev/null 2>&1
  expect_bad "--slurm and --shard: choose one" "${gsa[@]}" -o g.csv --slurm gp --shard 1/2
  expect_bad "--slurm needs -o OUT.csv" "${gsa[@]}" --slurm gp
  "$cli" "${gsa[@]}" -o gsa.csv --json gsa.json --slurm gplan --tasks 3 > said.txt
  grep -q "48 runs in 3 Slurm array tasks" said.txt || fail "sensitivity plan: $(cat said.txt)"
  for t in 0 1 2; do SLURM_ARRAY_TASK_ID=$t bash gplan/run.sbatch 2>/dev/null; done
  bash gplan/merge.sbatch > /dev/null 2>&1 || fail "sensitivity merge failed"
  cmp gsa.csv gsa_one.csv || fail "sensitivity --slurm: indices differ from the one-process run"
  cmp gsa.json gsa_one.json || fail "sensitivity --slurm: JSON differs from the one-process run"
  echo "hand: sensitivity --slurm indices identical to the one-process run (48 runs, 3 tasks)"
  exit 0
fi

[ "$mode" = cluster ] || fail "mode '$mode': expected hand or cluster"
if [ "$(id -u)" != 0 ]; then
  echo "SKIPPED: a private Slurm needs root (slurmd switches to the job's user); run as root"
  exit 77
fi
for tool in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$tool" >/dev/null || fail "$tool not found: install Debian's slurm-wlm and munge"
done

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done

mkdir -p munge state spool log
chmod 755 "$work"
chmod 711 munge
head -c 1024 /dev/urandom > munge/key
chmod 400 munge/key
munged --force --key-file="$work/munge/key" --socket="$work/munge/socket" \
  --pid-file="$work/munge/pid" --log-file="$work/munge/log" --seed-file="$work/munge/seed"
for _ in $(seq 50); do [ -s munge/pid ] && break; sleep 0.1; done
pids+=("$(cat munge/pid)")

host=$(hostname -s)
cat > slurm.conf <<EOF
ClusterName=tcpfinger-test
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
AuthInfo=socket=$work/munge/socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=tcpfnode NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=tcpfnode Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$work/slurm.conf
slurmctld -D -f "$SLURM_CONF" > log/slurmctld.out 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N tcpfnode > log/slurmd.out 2>&1 &
pids+=($!)
up=0
for _ in $(seq 120); do
  if sinfo -h -o %T 2>/dev/null | grep -q idle; then up=1; break; fi
  sleep 0.5
done
[ "$up" = 1 ] || { tail -5 log/*.log log/*.out >&2; fail "the private Slurm did not come up"; }

"$cli" sweep examples/sweep.toml -o merged.csv --slurm plan --tasks 4 --partition test \
  --time 00:10:00 --submit > said.txt
run_id=$(sed -n 's/.*job array \([0-9]*\) .*/\1/p' said.txt)
merge_id=$(sed -n 's/.*merge job \([0-9]*\) .*/\1/p' said.txt)
[[ "$run_id" =~ ^[0-9]+$ && "$merge_id" =~ ^[0-9]+$ ]] || fail "no job ids in: $(cat said.txt)"
done_=0
for _ in $(seq 600); do
  if [ -z "$(squeue -h -j "$run_id,$merge_id" 2>/dev/null)" ]; then done_=1; break; fi
  sleep 0.5
done
[ "$done_" = 1 ] || { squeue >&2; fail "the jobs did not finish in 300 s"; }
[ -f merged.csv ] || { cat plan/logs/* >&2; fail "the merge job wrote no merged.csv"; }
cmp merged.csv one.csv || fail "merged table differs from the one-process run"
[ "$(ls plan/shards | wc -l)" = 4 ] || fail "expected 4 shards"
echo "cluster: jobs $run_id (4 tasks) and $merge_id ran on a private Slurm; merged table identical"
