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
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p out
cargo build --release --locked --quiet -p rehab -p rehab-hal -p rehab-sim --bins
bin=./target/release/rehab

echo "== 1. The planner: one single support replanned at 1 kHz, target velocity down to 60 %"
$bin plan --level 0.6

echo
echo "== 2. A 10-step walk driven by a patient whose intended velocity varies from 60 % to 150 %"
$bin walk --plant lip --strategy op --steps 10 \
  --profile torque:rates=1.0,0.6,0.6,1.3,1.5,0.7,1.0,1.4,0.65,1.0 \
  --log out/walk.mcap --json > out/walk.json
echo "summary: out/walk.json; log: out/walk.mcap (open it in Foxglove, or rehab.read_log in Python)"

echo
echo "== 3. The same 60 % square wave under TR and OP (the seed's Figs. 3 and 5)"
for s in tr op; do
  $bin walk --plant lip --strategy $s --steps 10 --profile square:level=0.6,start=0.0,length=2.0 \
    --log out/square60_$s.mcap --json > out/square60_$s.json
done

echo
echo "== 4. The full-body rapier plant and the executive as two processes over iceoryx2"
ns="demo-$$"
# The balance law (DCM admittance + the stack of tasks SoT1) in the executive,
# a 50 N push of 0.2 s at the pelvis 1 s in; then the conformance checker.
mkdir -p out/processes
./target/release/rehab-sim --namespace "$ns" --push-n 50,0,0 --push-at-s 1.0 --push-s 0.2 --realtime-priority 50 \
  > out/processes/plant.jsonl &
plant=$!
./target/release/rehab-exec --namespace "$ns" --law balance --duration-s 3 --realtime-priority 50 \
  --log out/processes/exec.mcap | tee out/processes/exec.json
./target/release/rehab-hal check --namespace "$ns" --states 1000 | tee out/processes/check.json
kill -INT "$plant"; wait "$plant" || true
echo "in out/processes: plant.jsonl (plant events), exec.mcap (executive log), check.json (conformance)"

echo
echo "== 5. The seed's controller on the full body: ten steps over iceoryx2, then in-process, logged"
# The walk law (Controller::tick inside the whole-body walk: planner, guides,
# DCM admittance, SoT1/SoT2) in the executive; the plant starts in the gait's
# staggered stance. Ten steps, back to rest, then 3 s of standing balance.
ns="walk-$$"
./target/release/rehab-sim --namespace "$ns" --stance staggered --realtime-priority 50 \
  > out/processes/walk_plant.jsonl &
plant=$!
./target/release/rehab-exec --namespace "$ns" --law walk --steps 10 --duration-s 3 --realtime-priority 50 \
  --log out/processes/walk_exec.mcap | tee out/processes/walk_exec.jsonl
kill -INT "$plant"; wait "$plant" || true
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
mkdir -p out/rapier
$bin walk --plant rapier --strategy op --steps 10 --log out/rapier/op_nominal.mcap --json \
  > out/rapier/op_nominal.json
$bin walk --plant rapier --strategy op --steps 10 \
  --profile torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=350 \
  --log out/rapier/op_patient.mcap --json > out/rapier/op_patient.json
$bin walk --plant rapier --strategy op --steps 10 \
  --profile torque:rates=0.7,gain=300 \
  --log out/rapier/op_patient_steady.mcap --json > out/rapier/op_patient_steady.json
$bin walk --plant rapier --strategy op --steps 10 --reading dynamic \
  --profile torque:rates=1.0,0.9,0.8,0.7,0.6,0.6,0.7,0.8,0.9,1.0,gain=350 \
  --log out/rapier/op_patient_dynamic.mcap --json > out/rapier/op_patient_dynamic.json
# A weak patient (a push of gain 300 bounded at 25 N m) who alternates
# slow and nominal steps, with the device's sensor noise (seed 2), read
# clean, and the double support's foot damping on (docs/controller.md,
# "The double support's soles"): ten steps and standing. Without the
# damping the same walk falls after five.
$bin walk --plant rapier --strategy op --steps 10 --reading dynamic --noise-seed 2 \
  --set whole_body.foot_damping.double_support_gain_rad_per_m_s=5 \
  --profile torque:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0,gain=300,limit=25 \
  --log out/rapier/op_patient_weak_noisy.mcap --json > out/rapier/op_patient_weak_noisy.json
echo "summaries: out/rapier/op_nominal.json, out/rapier/op_patient.json, out/rapier/op_patient_steady.json, out/rapier/op_patient_dynamic.json, out/rapier/op_patient_weak_noisy.json"
# Another patient in the exoskeleton: 1.55 m / 50 kg on their own gait
# (0.14 m steps; the URDF and the gait built for them, --patient), with
# the gains tuned on the committed patient: ten steps and standing.
mkdir -p out/rapier/patients
$bin walk --plant rapier --strategy op --steps 10 --patient 1.55,50,0.14 \
  --log out/rapier/patients/small.mcap --json > out/rapier/patients/small.json
echo "summary: out/rapier/patients/small.json"
# The alternating patient's wishes as a pre-recorded schedule, one rate per
# step and no push (--profile steps:...): online planning walks the ten
# steps, each lasting 0.95 s over its rate, and stands; time rescaling
# falls after three steps (the seed's contrast for the changes of pace).
mkdir -p out/rapier/steps
for s in tr op; do
  $bin walk --plant rapier --strategy $s --steps 10 \
    --profile steps:rates=1.0,0.6,1.0,0.7,1.0,0.6,0.9,0.7,1.0,1.0 \
    --log out/rapier/steps/$s.mcap --json > out/rapier/steps/$s.json
done
echo "summaries: out/rapier/steps/tr.json, out/rapier/steps/op.json"

echo
echo "== 6. Figures"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
.venv/bin/pip install --quiet --disable-pip-version-check --force-reinstall --no-deps .
.venv/bin/python -m rehab.figures out --out out/figures
.venv/bin/python -m rehab.figures out/rapier --out out/figures/rapier
.venv/bin/python -m rehab.figures out/rapier/steps --out out/figures/rapier_steps
echo "figures in out/figures (reduced plant), out/figures/rapier (full body) and out/figures/rapier_steps (TR vs OP, a rate per step)"
