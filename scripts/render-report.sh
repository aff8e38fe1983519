#!/usr/bin/env bash
# Render a guideline report to PNG pages for a look, as a reader would see it
# printed: headless Chromium prints report.html to PDF, pdftoppm splits it into
# pages. Needs Debian's chromium and poppler-utils (apt-get install chromium
# poppler-utils). Usage: scripts/render-report.sh REPORT_DIR [OUT_DIR]
set -euo pipefail
report_dir=${1:?usage: render-report.sh REPORT_DIR [OUT_DIR]}
out_dir=${2:-$report_dir/pages}
mkdir -p "$out_dir"
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$profile" --no-pdf-header-footer \
  --print-to-pdf="$out_dir/report.pdf" "file://$(realpath "$report_dir/report.html")" 2>/dev/null
pdftoppm -png -r 60 "$out_dir/report.pdf" "$out_dir/page"
ls "$out_dir"/page-*.png
