#!/usr/bin/env bash
# Screenshot a local HTML page with headless Chromium, with networking disabled, so the
# picture shows what an offline reader sees (the book serves MathJax from its own _static/).
#
# Usage: tools/screenshot.sh PATH/TO/page.html OUT.png [WIDTH,HEIGHT]   (default 1280,2000)
# Example: tools/screenshot.sh _build/html/book/intro.html /tmp/intro.png
#
# Chromium runs in a new network namespace (`unshare -n`, or `unshare -rn` when not root)
# that has no interface but a downed loopback. Where namespaces are not available, it falls
# back to Chromium's own switches: every host name but localhost fails to resolve, and every
# request to a non-loopback address (IP literals too) goes to a proxy on a closed local port.
# The page itself is never modified.
# Needs Chromium (Debian: apt-get install -y chromium).
set -euo pipefail
if [ "$#" -lt 2 ]; then
    echo "usage: $0 PAGE.html OUT.png [WIDTH,HEIGHT (default 1280,2000)]" >&2
    exit 2
fi
page=$(realpath "$1")
out=$(realpath -m "$2")
size=${3:-1280,2000}
[ -f "$page" ] || { echo "no such file: $page" >&2; exit 1; }
command -v chromium >/dev/null || { echo "chromium not found (apt-get install -y chromium)" >&2; exit 1; }

profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
rm -f "$out"

offline=()
if unshare -n true 2>/dev/null; then
    offline=(unshare -n)
elif unshare -rn true 2>/dev/null; then
    offline=(unshare -rn)
else
    echo "note: no network namespace available; blocking the network with Chromium switches only" >&2
fi

"${offline[@]}" chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --disable-domain-reliability --no-pings \
    --host-resolver-rules="MAP * ~NOTFOUND, EXCLUDE localhost" \
    --proxy-server="http://127.0.0.1:9" \
    --user-data-dir="$profile" --window-size="$size" \
    --allow-file-access-from-files --virtual-time-budget=15000 \
    --screenshot="$out" "file://$page" 2>"$profile/chromium.log" || true
[ -s "$out" ] || { tail -20 "$profile/chromium.log" >&2; echo "screenshot failed: $out" >&2; exit 1; }
echo "$out"
