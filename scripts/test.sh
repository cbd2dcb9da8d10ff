#!/usr/bin/env bash
# Installs what the tests need (Debian chromium for the browser tests, the project with its
# test extras) and runs the whole test suite. Usage: bash scripts/test.sh [pytest args]
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null 2>&1 || ! command -v espeak-ng >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium espeak-ng >/dev/null
  else
    echo "note: chromium/espeak-ng missing and not root: browser tests will be skipped" >&2
  fi
fi
python3 -m pip install -q -e '.[test]'
exec python3 -m pytest "$@"
