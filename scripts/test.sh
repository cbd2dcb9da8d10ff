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
python3 -m pip install -q -e '.[test,skeleton]'
# The BlazePose model for the skeleton baseline: fetched here, at install time (npm pack,
# checksum-verified), cached outside the repo. Its tests skip with a reason if this fails.
if ! command -v npm >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq npm >/dev/null || true
fi
python3 scripts/fetch_blazepose.py || echo "note: BlazePose model not fetched; its inference test will skip" >&2
exec python3 -m pytest "$@"
