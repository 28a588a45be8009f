#!/usr/bin/env bash
# read_agreement.sh BIN WORK - makes images in every layout the comparison tool's banded reader
# (tools/compare/image_io.cpp, read_pixels) handles differently and runs BIN (read_agreement)
# on them: pn::read_image must agree bit for bit with OpenImageIO's whole-image read.
# Exit: BIN's status; 77 (skipped) without oiiotool.
set -euo pipefail
BIN=$1
WORK=$2
command -v oiiotool >/dev/null || { echo "read_agreement: SKIPPED: no oiiotool" >&2; exit 77; }
rm -rf "$WORK"
mkdir -p "$WORK"
cd "$WORK"
# 517 x 301 x 3 floats = 1.8 MB: several 256 KiB bands; noise, so a band misplaced by any
# number of rows or a channel out of place changes values.
oiiotool --pattern noise:type=uniform:seed=7 517x301 3 -o noise.exr
oiiotool --pattern noise:type=gaussian:mean=1:stddev=0.5:seed=8 517x301 3 -o var.exr
oiiotool noise.exr var.exr --chappend --chnames R,G,B,variance.R,variance.G,variance.B \
  -d R=half,G=float,B=half -o mixed_var.exr                     # per-channel formats
oiiotool noise.exr --chnames R,G,B -d R=float,G=half,B=float -o mixed.exr
oiiotool noise.exr --tile 64 32 -d half -o tiled_half.exr       # tiles, partial edge tiles
oiiotool noise.exr --tile 32 32 --origin +5+3 -o tiled_origin.exr
oiiotool noise.exr --origin +13+7 -o origin.exr                 # data window not at 0,0
oiiotool noise.exr --attrib openexr:lineOrder decreasingY -o decreasing_y.exr
oiiotool noise.exr --compression piz -o piz.exr
oiiotool noise.exr -d uint16 --attrib tiff:RowsPerStrip 7 -o strips16.tif
oiiotool noise.exr -d float --tile 48 48 -o tiled.tif
oiiotool noise.exr -d uint8 -o noise8.png
oiiotool noise.exr -o noise.hdr
oiiotool --pattern noise:type=uniform:seed=9 1500x700 4 -d half -o big_rgba.exr   # 1 row > band
oiiotool --pattern noise:type=uniform:seed=10 2 1 3 -o tiny.exr 2>/dev/null ||
  oiiotool --pattern noise:type=uniform:seed=10 2x1 3 -o tiny.exr
exec "$BIN" ./*.exr ./*.tif ./*.png ./*.hdr
