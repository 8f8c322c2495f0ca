#!/usr/bin/env bash
# Make sure the browser test can run: Debian's chromium and the node driver (playwright-core).
# Installs chromium with apt when it is missing (as root, or through sudo), and the node
# tools with npm ci (from tools/package-lock.json) when tools/node_modules lacks
# playwright-core. Prints what it found.
set -euo pipefail
cd "$(dirname "$0")/../.."

CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$CHROMIUM" ]; then
    if [ "$(id -u)" -eq 0 ]; then
        SUDO=""
    elif command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "ensure_chromium: $CHROMIUM is missing and installing it needs root (apt-get install chromium)" >&2
        exit 1
    fi
    echo "ensure_chromium: installing chromium with apt-get"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
if [ ! -x "$CHROMIUM" ]; then
    echo "ensure_chromium: $CHROMIUM is still missing after apt-get install chromium" >&2
    exit 1
fi

if ! command -v node >/dev/null 2>&1; then
    echo "ensure_chromium: node is missing (install nodejs >= 18)" >&2
    exit 1
fi
if [ ! -f tools/node_modules/playwright-core/package.json ]; then
    echo "ensure_chromium: installing the node tools (npm ci --prefix tools, from tools/package-lock.json)"
    npm ci --prefix tools --no-audit --no-fund --loglevel=error
fi
echo "ensure_chromium: $("$CHROMIUM" --version 2>/dev/null | head -n 1), node $(node --version)," \
     "playwright-core $(node -p "require('./tools/node_modules/playwright-core/package.json').version")"
