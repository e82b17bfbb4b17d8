#!/usr/bin/env bash
# Make sure Debian's chromium is there for the console's browser tests (test/ros/chromium.py).
# Called by `./run test` (and so by CI, which runs `./run test`): installs it with apt-get when it
# is missing and this user may (root, or sudo without a password); otherwise says in one line why
# the browser tests will not run. Never fails the caller: without chromium the browser tests skip
# on a developer machine and fail under CI=true. PREF_LEARNING_CHROMIUM names another binary;
# PREF_LEARNING_NO_INSTALL=1 only checks.
set -uo pipefail
chromium="${PREF_LEARNING_CHROMIUM:-/usr/bin/chromium}"
[[ -x "$chromium" ]] && exit 0
say() { echo "[run] chromium: $*" >&2; }
if [[ "${PREF_LEARNING_NO_INSTALL:-}" == 1 ]]; then
  say "$chromium is missing and PREF_LEARNING_NO_INSTALL=1: the browser tests will skip"
  exit 0
fi
if [[ "$chromium" != /usr/bin/chromium ]]; then
  say "$chromium (PREF_LEARNING_CHROMIUM) is missing: the browser tests will skip"
  exit 0
fi
if ! command -v apt-get >/dev/null; then
  say "$chromium is missing and there is no apt-get here: install chromium, or the browser tests skip"
  exit 0
fi
as_root=()
if [[ "$(id -u)" != 0 ]]; then
  if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
    as_root=(sudo -n)
  else
    say "$chromium is missing and this user cannot install it (not root, no password-less sudo): the browser tests will skip; run: sudo apt-get install chromium"
    exit 0
  fi
fi
say "installing Debian's chromium with apt-get (once)"
if "${as_root[@]}" apt-get update -q >&2 &&
   DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -q chromium >&2 &&
   [[ -x "$chromium" ]]; then
  exit 0
fi
say "apt-get could not install chromium (see above): the browser tests will skip"
exit 0
