#!/usr/bin/env bash
# Writes assets/fonts/DejaVuSans-subset.ttf, the font figures are rasterised with: DejaVu
# Sans cut down to printable ASCII, Latin-1 and the few symbols figure labels use.
# Needs the Debian package fonts-dejavu-core and fonttools (scripts/requirements-fonts.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
.venv/bin/pip install -q -r scripts/requirements-fonts.txt
.venv/bin/pyftsubset /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf \
  --unicodes="U+0020-007E,U+00A0-00FF,U+2013,U+2014,U+2022,U+2026,U+2212,U+2264,U+2265,U+00B1,U+00B5,U+03C3,U+2248" \
  --layout-features='kern,liga' --no-hinting --desubroutinize \
  --output-file=assets/fonts/DejaVuSans-subset.ttf
