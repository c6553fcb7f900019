#!/usr/bin/env bash
# Make sure a Chromium browser is present for the studio's browser tests (Playwright drives the
# system's chromium; Playwright's own browser download is not used). Installs Debian's
# `chromium` with apt-get when run as root; otherwise prints the exact command to run.
# Idempotent: prints nothing and exits 0 when chromium is there.
set -u
for b in chromium chromium-browser; do command -v "$b" >/dev/null 2>&1 && exit 0; done

echo "the studio's browser tests need Chromium (Debian/Ubuntu package: chromium)."
if command -v apt-get >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then
    echo "installing: apt-get install -y --no-install-recommends chromium"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium >/dev/null \
      || { echo "error: apt-get could not install chromium" >&2; exit 1; }
    command -v chromium >/dev/null 2>&1 && exit 0
    echo "error: chromium installed but not on PATH" >&2
    exit 1
  fi
  echo "error: run as root:  sudo apt-get install -y --no-install-recommends chromium" >&2
else
  echo "error: install Chromium with your system's package manager" >&2
fi
exit 1
