#!/usr/bin/env bash
# Installs what the builds and tests need on a Debian machine: the cross
# toolchains from Debian when missing, and the pinned Python packages in .venv.
set -euo pipefail
cd "$(dirname "$0")/.."

# zlib1g-dev and perl build brickEmu (make test-rcx); iproute2 and
# util-linux give each emulated RCX a network namespace of its own.
DEBS=(gcc make gcc-h8300-hms binutils-h8300-hms brickos gcc-arm-none-eabi
      libnewlib-arm-none-eabi qemu-user valgrind python3-venv
      zlib1g-dev perl iproute2 util-linux)
missing=()
for p in "${DEBS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.installed
if [ ! -f "$stamp" ] || [ requirements.txt -nt "$stamp" ] || [ pyproject.toml -nt "$stamp" ] \
   || [ setup.py -nt "$stamp" ]; then
  # The pins first (reproducible runs), then brickrl itself with its [dev]
  # extra (pytest, hypothesis, ruff, build): pip keeps the pinned versions
  # and adds only what pyproject.toml declares beyond them. Editable: a
  # checkout uses make's build/host and the repository's DBC.
  .venv/bin/pip install -q --disable-pip-version-check -r requirements.txt
  .venv/bin/pip install -q --disable-pip-version-check -e ".[dev]"
  touch "$stamp"
fi
