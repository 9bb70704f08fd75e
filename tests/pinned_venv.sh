# Sourced by the test scripts that need PyPI packages: `pinned_venv VENV PIN...` makes VENV a
# virtualenv holding exactly the pinned versions (name==version), installing only when one is
# missing or differs, so a second run needs no network. Installs python3-venv (as root) when
# the interpreter lacks the venv module. PYTHON picks the interpreter (default python3).
pinned_venv() {
    local venv=$1
    shift
    if ! "$venv/bin/python" - "$@" <<'PY' 2>/dev/null; then
import importlib.metadata as metadata, sys
for pin in sys.argv[1:]:
    name, version = pin.split("==")
    if metadata.version(name) != version:
        sys.exit(1)
PY
        echo "-- installing $* into $venv"
        if ! "${PYTHON:-python3}" -m venv "$venv" 2>/dev/null; then
            apt-get update -qq && apt-get install -y -qq --no-install-recommends python3-venv
            "${PYTHON:-python3}" -m venv "$venv"
        fi
        "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "$@"
    fi
}
