#!/usr/bin/env bash
# Opens a campaign's report.html in headless Chromium and saves a screenshot of the page as a person
# sees it (not CI: Chromium is not one of the build's dependencies).
#   experiments/report-html/screenshot.sh <report.html> [out.png] [width=1280] [height=3200]
# Needs Debian's chromium (apt-get install chromium). The flags keep Chromium off the network (this
# machine has none) and out of the user's profile.
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 <report.html> [out.png] [width] [height]" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
page=$(realpath "$1")
out=${2:-$here/report.png} width=${3:-1280} height=${4:-3200}
command -v chromium > /dev/null || { echo "$0: chromium not found (apt-get install chromium)" >&2; exit 2; }
[ -f "$page" ] || { echo "$0: no such page: $page" >&2; exit 2; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
  --disable-component-update --disable-sync --user-data-dir="$profile" --hide-scrollbars \
  --window-size="$width,$height" --screenshot="$(realpath -m "$out")" "file://$page" 2> "$profile/chromium.log" \
  || { cat "$profile/chromium.log" >&2; exit 1; }
echo "screenshot: $out"
