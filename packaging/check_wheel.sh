#!/usr/bin/env bash
# `make wheel-check` (CI runs it before `make test`): what a user without a compiler gets.
#
#   1. the sdist, and from it the repaired wheel of python3 (as `make wheel` builds them),
#      unless WHEEL=path names a wheel already built;
#   2. a fresh virtual environment that installs it with `pip install --only-binary=:all:`
#      on a PATH that holds no compiler (the venv's bin/ and a link to env), with
#      CC=/bin/false CXX=/bin/false;
#   3. from a folder outside the checkout: the quick start on the native loop (and the native
#      and hybrid loops against the Python loop, bit for bit), `smcvel-pin info`, and a
#      shipped study by name (`study run ur5`, one run).
#
# It prints the time of each step, the wheel's size and the install's.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
source packaging/wheel_lib.sh

OUT=${OUT:-build/wheel-check}
PYTHON=${PYTHON:-python3}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

tools_venv
if [ -z "${WHEEL:-}" ]; then
    rm -rf "$OUT"
    sdist=$(build_sdist "$OUT")
    WHEEL=$(build_wheel "$(command -v "$PYTHON")" "$sdist" "$OUT")
fi
echo "wheel: $WHEEL ($(du -k "$WHEEL" | cut -f1) kB)"

# -- a fresh venv, on a PATH without a compiler -------------------------------------------
venv=$scratch/venv
"$PYTHON" -m venv "$venv"
mkdir "$scratch/tools"
ln -s "$(command -v env)" "$scratch/tools/env"
path="$venv/bin:$scratch/tools"
clean=(env -i "HOME=$HOME" "PATH=$path" "CC=/bin/false" "CXX=/bin/false" "LANG=C.UTF-8"
       "MPLBACKEND=Agg")
for var in $(compgen -e | grep -E '^PIP_' || true); do
    clean+=("$var=${!var}")
done
for tool in c++ g++ gcc cc clang; do
    if PATH=$path type -P "$tool" >/dev/null; then
        echo "a compiler ($tool) is on the check's PATH $path" >&2
        exit 1
    fi
done
start=$SECONDS
"${clean[@]}" python -m pip install --quiet --only-binary=:all: "$WHEEL"
echo "installed from the wheel with its dependencies in $((SECONDS - start)) s" \
     "(venv $(du -sm "$venv" | cut -f1) MB)"

# -- used from outside the checkout --------------------------------------------------------
work=$scratch/work
mkdir "$work"
cd "$work"
start=$SECONDS
"${clean[@]}" python - "$ROOT" <<'EOF'
import sys
from pathlib import Path

import smcvel_pin
from smcvel_pin import *  # the README's quick start, on the native loop
from smcvel_pin.data import shipped_study, shipped_study_names
from smcvel_pin.model.robots import paper_arm_urdf
from smcvel_pin.sim import native

checkout = Path(sys.argv[1]).resolve()
installed = Path(smcvel_pin.__file__).resolve().parent
assert checkout not in installed.parents, f"imported from the checkout: {installed}"
assert native.available(), native.unavailable_reason()
assert installed in Path(native._native.__file__).resolve().parents
assert installed in paper_arm_urdf().parents and paper_arm_urdf().is_file()
assert {"paper_robustness", "ur5"} <= set(shipped_study_names())
assert installed in shipped_study("ur5").parents

arm = load_robot("paper")
plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
settings = SimulationSettings(duration=0.2)
controller = SlidingModeCompensatedController.paper(arm)
result = simulate(plant, controller, PaperReference(), settings, loop="native")
assert result.loop == "native" and result.completed, result
print(f"quick start, native loop: L2_T = {result.metrics.L2:.3g} rad/s ({installed})")

# the wheel's module gives the Python loop's numbers bit for bit: the native loop, and
# the hybrid one (the controller's Python step called from C++: the stable-ABI code path)
import numpy as np

from smcvel_pin.sim import LOG_FIELDS

def trip(loop):
    plant = Plant(arm.perturbed(inertia_scale=1.5, payload=3.0))
    law = SlidingModeCompensatedController.paper(arm)
    run = simulate(plant, law, PaperReference(), SimulationSettings(duration=0.05),
                   loop=loop)
    assert run.loop == loop, (run.loop, loop)
    return run

python = trip("python")
for other in (trip("native"), trip("hybrid")):
    for name in ("t", *LOG_FIELDS):
        np.testing.assert_array_equal(getattr(python.log, name), getattr(other.log, name))
    assert python.metrics.L2 == other.metrics.L2
print("native and hybrid loops: the Python loop's log bit for bit (0.05 s trip)")
EOF
"${clean[@]}" smcvel-pin info
"${clean[@]}" smcvel-pin study run ur5 --limit 1 --executor serial --quiet --out "$work/ur5"
test -n "$(ls -A "$work/ur5")"
echo "the installed wheel ran from $work in $((SECONDS - start)) s: quick start (native)," \
     "smcvel-pin info, study run ur5 (shipped, by name)"
