#!/usr/bin/env bash
# The main job, from a fresh checkout: the planner demo, then a 10-step
# patient-driven walk on the reduced plant (the LIP, where the seed's
# claims are checked first), logged to out/walk.mcap, with the seed's
# figures; then the full-body rapier plant and the executive as two
# processes over iceoryx2: the balance law under a push, and the walking
# controller for the nominal ten steps and 3 s of standing; then the same
# walk in-process, logged (every foot within 1 cm of its footstep, back to
# rest and standing) and its
# patient-driven walks (a patient who wants 70 % throughout walks the ten
# steps, and one who alternates slow and nominal steps walks ten steps at a
# push gain of 350, docs/controller.md; a weak one under sensor noise walks
# with the double support's foot damping), and TR against OP on a schedule
# of one rate per step, with their figures.
# Installs what it needs: a release build, and a .venv with the Python side.
#
# A failing step fails its section: the demo reports "section N failed: ..."
# and goes on with the next one; at the end it lists the failed sections and
# exits 1 (0 when every section passed). Every background process it starts
# is tracked and stopped when its section ends, and on every exit path of
# the script (trap on EXIT, INT, TERM).
set -uo pipefail
cd "$(dirname "$0")/.." || exit 1

# ---------------------------------------------------------------- processes

# PIDs of the background processes started and not yet stopped.
pids=()
# PID of the last process start_bg started.
last_pid=
# Why the running section failed (the first failed step).
why=
# "N (title): why" of every failed section.
failures=()

# Whether process $1 runs (a zombie, dead but not reaped, does not).
alive() {
  kill -0 "$1" 2>/dev/null || return 1
  local st
  st=$(ps -o stat= -p "$1" 2>/dev/null) || return 0
  st=${st//[[:space:]]/}
  [[ $st != Z* ]]
}

# start_bg OUT CMD...: starts CMD in the background, its stdout in OUT, and
# tracks it; its PID is in $last_pid.
start_bg() {
  local out=$1
  shift
  "$@" >"$out" &
  last_pid=$!
  pids+=("$last_pid")
}

# stop_bg PID: asks a tracked process to stop with SIGINT (a plant prints its
# summary and exits 0), kills it if it is still running 5 s later, reaps it
# and stops tracking it. Its exit status is not checked.
stop_bg() {
  local pid=$1 i p
  local -a keep=()
  if alive "$pid"; then
    kill -INT "$pid" 2>/dev/null
    for ((i = 0; i < 50; i++)); do
      alive "$pid" || break
      sleep 0.1
    done
    if alive "$pid"; then
      echo "demo: process $pid still runs 5 s after SIGINT: killing it" >&2
      kill -KILL "$pid" 2>/dev/null
    fi
  fi
  wait "$pid" 2>/dev/null
  for p in ${pids[@]+"${pids[@]}"}; do
    [ "$p" = "$pid" ] || keep+=("$p")
  done
  pids=(${keep[@]+"${keep[@]}"})
  return 0
}

# Stops every tracked process.
stop_all() {
  local pid
  for pid in ${pids[@]+"${pids[@]}"}; do
    stop_bg "$pid"
  done
}

# On exit, whatever the path: stop what still runs, undisturbed by a second
# interrupt.
cleanup() {
  trap '' INT TERM
  stop_all
}
trap cleanup EXIT
trap 'echo "demo: interrupted" >&2; exit 130' INT
trap 'echo "demo: terminated" >&2; exit 143' TERM

# -------------------------------------------------------------------- steps

# failed CMD STATUS: records the failed step of the running section.
failed() {
  why="\`$1\` exited $2"
  echo "demo: $why" >&2
  return "$2"
}

# run CMD...: runs one step; its status is the command's.
run() {
  "$@"
  local rc=$?
  [ "$rc" -eq 0 ] || failed "$*" "$rc"
}

# run_tee OUT CMD...: runs one step, its stdout shown and copied to OUT.
run_tee() {
  local out=$1
  local -a st
  shift
  "$@" | tee "$out"
  st=("${PIPESTATUS[@]}")
  if [ "${st[0]}" -ne 0 ]; then
    failed "$*" "${st[0]}"
    return
  fi
  [ "${st[1]}" -eq 0 ] || failed "tee $out" "${st[1]}"
}

# section N TITLE FUNCTION: runs one section; a failure is reported and the
# demo goes on. The section's background processes are stopped either way.
section() {
  local n=$1 title=$2 fn=$3 rc
  [ "$n" = 1 ] || echo
  echo "== $n. $title"
  why=
  "$fn"
  rc=$?
  stop_all
  if [ "$rc" -ne 0 ]; then
    echo "section $n failed: ${why:-exit status $rc}" >&2
    failures+=("$n ($title): ${why:-exit status $rc}")
  fi
  return 0
}

# ----------------------------------------------------------------- sections

bin=./target/release/rehab

section_1() {
  run "$bin" plan --level 0.6 || return
}

section_2() {
  run "$bin" walk --plant lip --strategy op --steps 10 \
    --profile torque:rates=1.0,0.6,0.6,1.3,1.5,0.7,1.0,1.4,0.65,1.0 \
    --log out/walk.mcap --json >out/walk.json || return
  echo "summary: out/walk.json; log: out/walk.mcap (open it in Foxglove, or rehab.read_log in Python)"
}

section_3() {
  local s
  for s in tr op; do
    run "$bin" walk --plant lip --strategy $s --steps 10 --profile square:level=0.6,start=0.0,length=2.0 \
      --log out/square60_$s.mcap --json >out/square60_$s.json || return
  done
}

section_4() {
  local ns="demo-$$" plant
  # The balance law (DCM admittance + the stack of tasks SoT1) in the executive,
  # a 50 N push of 0.2 s at the pelvis 1 s in; both processes at real-time
  # priority.
  run mkdir -p out/processes || return
  start_bg out/processes/plant.jsonl \
    ./target/release/rehab-sim --namespace "$ns" --push-n 50,0,0 --push-at-s 1.0 --push-s 0.2 --realtime-priority 50
  plant=$last_pid
  run_tee out/processes/exec.json \
    ./target/release/rehab-exec --namespace "$ns" --law balance --duration-s 3 --realtime-priority 50 \
    --log out/processes/exec.mcap || return
  stop_bg "$plant"
  # Then the conformance checker. `rehab-hal check` has no real-time
  # priority, so it checks a plant of its own started without one either:
  # on 2 cores a SCHED_FIFO plant could starve it into deadlines it misses.
  ns="check-$$"
  start_bg out/processes/check_plant.jsonl ./target/release/rehab-sim --namespace "$ns"
  plant=$last_pid
  run_tee out/processes/check.json ./target/release/rehab-hal check --namespace "$ns" --states 1000 || return
  stop_bg "$plant"
  echo "in out/processes: plant.jsonl (plant events), exec.mcap (executive log), check_plant.jsonl (the checked plant's events), check.json (conformance)"
}

section_5() {
  local ns="walk-$$" plant s
  # The walk law (Controller::tick inside the whole-body walk: planner, guides,
  # DCM admittance, SoT1/SoT2) in the executive; the plant starts in the gait's
  # staggered stance. Ten steps, back to rest, then 3 s of standing balance.
  start_bg out/processes/walk_plant.jsonl \
    ./target/release/rehab-sim --namespace "$ns" --stance staggered --realtime-priority 50
  plant=$last_pid
  run_tee out/processes/walk_exec.jsonl \
    ./target/release/rehab-exec --namespace "$ns" --law walk --steps 10 --duration-s 3 --realtime-priority 50 \
    --log out/processes/walk_exec.mcap || return
  stop_bg "$plant"
  # The nominal 10-step walk on the full body, logged; then two patient-driven
  # ones (Eq. (5) read on the whole robot): the patient of docs/results.md
  # who alternates slow and nominal steps (velocity changes of 40-67 %),
  # pushing with a gain of 350, who walks the ten steps and stands (at 300,
  # the results' main row, the same wish falls in the tenth single support:
  # docs/results.md, section 6, has the gains that walk), and a patient who
  # wants 70 % in every step, who walks the ten steps too. Last, a patient
  # who slows from the nominal pace to 60 % and back (+67 %), read clean of
  # the swing leg's own dynamics (--reading dynamic, docs/controller.md,
  # "Reading the patient"): each step lasts what the patient wishes.
  run mkdir -p out/rapier || return
  run "$bin" walk --plant rapier --strategy op --steps 10 --log out/rapier/op_nominal.mcap --json \
    >out/rapier/op_nominal.json || return
  run "$bin" walk --plant rapier --strategy op --steps 10 \
    --profile torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=350 \
    --log out/rapier/op_patient.mcap --json >out/rapier/op_patient.json || return
  run "$bin" walk --plant rapier --strategy op --steps 10 \
    --profile torque:rates=0.7,gain=300 \
    --log out/rapier/op_patient_steady.mcap --json >out/rapier/op_patient_steady.json || return
  run "$bin" walk --plant rapier --strategy op --steps 10 --reading dynamic \
    --profile torque:rates=1.0,0.9,0.8,0.7,0.6,0.6,0.7,0.8,0.9,1.0,gain=350 \
    --log out/rapier/op_patient_dynamic.mcap --json >out/rapier/op_patient_dynamic.json || return
  # A weak patient (a push of gain 300 bounded at 25 N m) who alternates
  # slow and nominal steps, with the device's sensor noise (seed 2), read
  # clean, and the double support's foot damping on (docs/controller.md,
  # "The double support's soles"): ten steps and standing. Without the
  # damping the same walk falls after five.
  run "$bin" walk --plant rapier --strategy op --steps 10 --reading dynamic --noise-seed 2 \
    --set whole_body.foot_damping.double_support_gain_rad_per_m_s=5 \
    --profile torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=300,limit=25 \
    --log out/rapier/op_patient_weak_noisy.mcap --json >out/rapier/op_patient_weak_noisy.json || return
  echo "summaries: out/rapier/op_nominal.json, out/rapier/op_patient.json, out/rapier/op_patient_steady.json, out/rapier/op_patient_dynamic.json, out/rapier/op_patient_weak_noisy.json"
  # Another patient in the exoskeleton: 1.55 m / 50 kg on their own gait
  # (0.14 m steps; the URDF and the gait built for them, --patient), with
  # the gains tuned on the committed patient: ten steps and standing.
  run mkdir -p out/rapier/patients || return
  run "$bin" walk --plant rapier --strategy op --steps 10 --patient 1.55,50,0.14 \
    --log out/rapier/patients/small.mcap --json >out/rapier/patients/small.json || return
  echo "summary: out/rapier/patients/small.json"
  # The alternating patient's wishes as a pre-recorded schedule, one rate per
  # step and no push (--profile steps:...): online planning walks the ten
  # steps, each lasting 0.95 s over its rate, and stands; time rescaling
  # falls after three steps (the seed's contrast for the changes of pace).
  run mkdir -p out/rapier/steps || return
  for s in tr op; do
    run "$bin" walk --plant rapier --strategy $s --steps 10 \
      --profile steps:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0 \
      --log out/rapier/steps/$s.mcap --json >out/rapier/steps/$s.json || return
  done
  echo "summaries: out/rapier/steps/tr.json, out/rapier/steps/op.json"
}

section_6() {
  if [ ! -x .venv/bin/python ]; then
    run python3 -m venv .venv || return
  fi
  run .venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt || return
  run .venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps . || return
  run .venv/bin/python -m rehab.figures out --out out/figures || return
  run .venv/bin/python -m rehab.figures out/rapier --out out/figures/rapier || return
  run .venv/bin/python -m rehab.figures out/rapier/steps --out out/figures/rapier_steps || return
  echo "figures in out/figures (reduced plant), out/figures/rapier (full body) and out/figures/rapier_steps (TR vs OP, a rate per step)"
}

# --------------------------------------------------------------------- main

mkdir -p out || exit 1
# Without the binaries no section can run.
if ! run cargo build --release --locked --quiet -p rehab -p rehab-hal -p rehab-sim --bins; then
  echo "demo: the build failed: no section can run" >&2
  exit 1
fi

section 1 "The planner: one single support replanned at 1 kHz, target velocity down to 60 %" section_1
section 2 "A 10-step walk driven by a patient whose intended velocity varies from 60 % to 150 %" section_2
section 3 "The same 60 % square wave under TR and OP (the seed's Figs. 3 and 5)" section_3
section 4 "The full-body rapier plant and the executive as two processes over iceoryx2" section_4
section 5 "The seed's controller on the full body: ten steps over iceoryx2, then in-process, logged" section_5
section 6 "Figures" section_6

echo
if [ "${#failures[@]}" -ne 0 ]; then
  echo "demo: ${#failures[@]} of 6 sections failed:" >&2
  printf '  section %s\n' "${failures[@]}" >&2
  exit 1
fi
echo "demo: every section passed"
