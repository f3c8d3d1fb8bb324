#!/usr/bin/env bash
# Take a screenshot of a local HTML page with headless Chromium (no network needed).
#
# Usage: tools/screenshot.sh PATH/TO/page.html OUT.png [WIDTH,HEIGHT]   (default 1280,2000)
# Example: tools/screenshot.sh _build/html/book/intro.html /tmp/intro.png
#
# The built book loads MathJax from a CDN. Offline, formulas would show as raw TeX. If a local
# MathJax 2 is installed (Debian: apt-get install libjs-mathjax fonts-mathjax), the page is
# screenshotted from a temporary copy next to the original whose MathJax <script> points at the
# local copy instead. The original page is never modified. Set SCREENSHOT_NO_LOCAL_MATHJAX=1 to
# skip this.
set -euo pipefail
if [ "$#" -lt 2 ]; then
    echo "usage: $0 PAGE.html OUT.png [WIDTH,HEIGHT (default 1280,2000)]" >&2
    exit 2
fi
page=$(realpath "$1")
out=$(realpath -m "$2")
size=${3:-1280,2000}
[ -f "$page" ] || { echo "no such file: $page" >&2; exit 1; }

profile=$(mktemp -d)
target=$page
tmp_page=""
cleanup() { rm -rf "$profile"; [ -n "$tmp_page" ] && rm -f "$tmp_page"; return 0; }
trap cleanup EXIT

local_mj=/usr/share/javascript/mathjax/MathJax.js
if [ -z "${SCREENSHOT_NO_LOCAL_MATHJAX:-}" ] && [ -f "$local_mj" ] \
        && grep -q 'cdn.jsdelivr.net/npm/mathjax' "$page"; then
    tmp_page=$(mktemp -p "$(dirname "$page")" .screenshot-XXXXXX.html)
    # MathJax 2 ignores the page's v3 options; the theme marks sections "tex2jax_ignore",
    # so tell MathJax 2 to process elements of class "math" (what Sphinx emits). Its default
    # delimiters \(..\) and \[..\] are the ones Sphinx writes.
    mj2_config='window.MathJax = {tex2jax: {processClass: "math|output_area|tex2jax_process|mathjax_process", ignoreClass: "tex2jax_ignore|mathjax_ignore"}, TeX: {extensions: ["AMSmath.js","AMSsymbols.js"]}}'
    sed -E -e "s#<script>window\.MathJax = [^<]*</script>#<script>${mj2_config}</script>#" \
           -e "s#<script[^>]*src=\"https://cdn\.jsdelivr\.net/npm/mathjax[^\"]*\"[^>]*>#<script src=\"file://$local_mj?config=TeX-AMS_CHTML\">#" \
        "$page" > "$tmp_page"
    target=$tmp_page
fi

chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$profile" --window-size="$size" \
    --allow-file-access-from-files --virtual-time-budget=15000 \
    --screenshot="$out" "file://$target" 2>/dev/null
[ -s "$out" ] || { echo "screenshot failed: $out" >&2; exit 1; }
echo "$out"
