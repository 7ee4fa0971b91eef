#!/usr/bin/env bash
# Creates the virtual environment $1 (default .venv) with Python ≥ 3.11, once.
# On Debian, installs python3-venv where the interpreter lacks venv/ensurepip.
set -euo pipefail
venv=${1:-.venv}
if [[ -x $venv/bin/python ]] && "$venv/bin/python" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  exit 0
fi

interpreter=""
for candidate in python3.11 python3.12 python3; do
  if command -v "$candidate" >/dev/null 2>&1 &&
    "$candidate" -c 'import sys; sys.exit(not (3, 11) <= sys.version_info < (3, 13))'; then
    interpreter=$(command -v "$candidate")
    break
  fi
done
if [[ -z $interpreter ]]; then
  echo "otmorph needs Python 3.11 or 3.12 (the lock's wheels are built for them); none was found." >&2
  echo "On Debian 12: apt-get install python3 python3-venv" >&2
  exit 1
fi

if ! "$interpreter" -c 'import ensurepip, venv' >/dev/null 2>&1; then
  version=$("$interpreter" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')
  if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null 2>&1; then
    echo "Installing python$version-venv (Python's venv module)"
    DEBIAN_FRONTEND=noninteractive apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "python$version-venv" >/dev/null
  else
    echo "$interpreter lacks the venv module; install it with: sudo apt-get install python$version-venv" >&2
    exit 1
  fi
fi

rm -rf "$venv"
"$interpreter" -m venv "$venv"
