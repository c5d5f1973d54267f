# Functions of packaging/build_wheels.sh and packaging/check_wheel.sh (sourced, from the
# checkout's root). Progress goes to stderr; a function's result (a path) to stdout.

TOOLS=$(realpath -m "${TOOLS:-build/wheel-tools}")
shopt -s inherit_errexit  # a failing step inside $(...) fails the script

# The virtual environment of packaging/wheel-tools.txt (build, scikit-build-core,
# auditwheel, patchelf), made once.
tools_venv() {
    if [ ! -x "$TOOLS/bin/auditwheel" ] || [ packaging/wheel-tools.txt -nt "$TOOLS/bin/auditwheel" ]; then
        echo "== tools venv $TOOLS" >&2
        python3 -m venv "$TOOLS"
        "$TOOLS/bin/python" -m pip install --quiet --upgrade -r packaging/wheel-tools.txt >&2
        touch "$TOOLS/bin/auditwheel"
    fi
}

# The interpreter of CPython X.Y: pyenv's newest X.Y, else pythonX.Y on PATH (checked to
# run: a pyenv shim of a version not selected does not).
find_python() {
    local version=$1 found
    found=$(ls -d "${PYENV_ROOT:-$HOME/.pyenv}/versions/$version".*/bin/python 2>/dev/null | sort -V | tail -1 || true)
    [ -n "$found" ] || found=$(command -v "python$version" || true)
    if [ -z "$found" ] || [ "$("$found" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null)" != "$version" ]; then
        echo "no CPython $version: neither under pyenv's versions/ nor python$version on PATH" >&2
        return 1
    fi
    echo "$found"
}

# The sdist of the checkout, built into $1 (no isolation: it needs scikit-build-core only).
build_sdist() {
    local out=$1 start=$SECONDS
    mkdir -p "$out"
    echo "== sdist" >&2
    "$TOOLS/bin/python" -m build --sdist --no-isolation --skip-dependency-check --outdir "$out" . >&2
    ls -t "$out"/smcvel_pin-*.tar.gz | head -1
    echo "   sdist built in $((SECONDS - start)) s" >&2
}

# The repaired wheel of interpreter $1 built from sdist $2, into folder $3. The sdist is
# unpacked and built as a folder of a new name: pip caches the wheels it builds by their
# source's path, and would hand back a stale one for a rebuilt sdist of the same path.
build_wheel() {
    local python=$1 sdist=$2 out=$3 tmp start=$SECONDS wheel
    tmp=$(mktemp -d)
    echo "== wheel for $("$python" -V) from $(basename "$sdist")" >&2
    tar -xzf "$sdist" -C "$tmp"
    "$python" -m pip wheel --no-deps --wheel-dir "$tmp/raw" "$tmp"/smcvel_pin-*/ >&2
    "$python" -m pip cache remove smcvel_pin >/dev/null 2>&1 || true  # pip kept a copy
    echo "   built in $((SECONDS - start)) s: $(ls "$tmp/raw")" >&2
    # the native module must be inside: a wheel without it is the pure-Python package
    if ! "$TOOLS/bin/python" -c 'import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
sys.exit(not any(n.startswith("smcvel_pin/_native") for n in names))' "$tmp"/raw/*.whl; then
        echo "the wheel has no smcvel_pin/_native module (no C++ compiler?)" >&2
        return 1
    fi
    # auditwheel runs patchelf, which the tools venv has from its PyPI wheel
    PATH="$TOOLS/bin:$PATH" "$TOOLS/bin/auditwheel" repair --wheel-dir "$out" "$tmp"/raw/*.whl >&2
    wheel="$out/$(cd "$out" && ls -t smcvel_pin-*manylinux*.whl | head -1)"
    "$TOOLS/bin/auditwheel" show "$wheel" >&2
    rm -rf "$tmp"
    echo "   built and repaired in $((SECONDS - start)) s" >&2
    echo "$wheel"
}
