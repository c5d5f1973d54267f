#!/usr/bin/env bash
# `make wheel`: the sdist, then from it one repaired manylinux wheel per CPython into
# dist/, each with the native closed loop inside (and the package data: the shipped
# studies and the paper arm's URDF).
#
#   PYTHONS="3.10 3.11 3.12" bash packaging/build_wheels.sh     # the default set
#
# 3.10 and 3.11 get their own wheels (cp310-cp310, cp311-cp311); 3.12 builds one abi3 wheel
# (cp312-abi3: nanobind's stable ABI, wheel.py-api = "cp312") that every CPython >= 3.12
# takes. Each Python is found as pythonX.Y on PATH or under pyenv's versions/. Every wheel
# is built from the sdist in pip's isolated build environment (the build requirements of
# pyproject.toml, pin==4.1.0 for Pinocchio's headers) and compiles the module (3-6 min on
# two cores); auditwheel then tags it manylinux_2_X for the oldest glibc its symbols allow
# (the machine's glibc and libstdc++ set X: no manylinux container here, docker does not
# run on this machine, so cibuildwheel cannot either).
set -euo pipefail
cd "$(dirname "$0")/.."
source packaging/wheel_lib.sh

PYTHONS=${PYTHONS:-"3.10 3.11 3.12"}
OUT=${OUT:-dist}

tools_venv
sdist=$(build_sdist "$OUT")
echo "sdist: $sdist ($(du -h "$sdist" | cut -f1))"
for version in $PYTHONS; do
    python=$(find_python "$version")
    wheel=$(build_wheel "$python" "$sdist" "$OUT")
    echo "wheel for $version: $wheel ($(du -h "$wheel" | cut -f1))"
done
ls -l "$OUT"
