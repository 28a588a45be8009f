#!/usr/bin/env bash
# read_agreement.sh BIN WORK - makes images in every layout the comparison tool's banded reader
# (tools/compare/image_io.cpp, read_pixels) handles differently and runs BIN (read_agreement)
# on them: pn::read_image must agree bit for bit with OpenImageIO's whole-image read. Then
# WebP headers declaring a canvas beyond the film limits, in each form the WebP pre-check
# parses: each must be refused as too large, with its declared size in the message (without
# the pre-check OpenImageIO would allocate the canvas, then fail or be refused later).
# Exit: 0 all passed, 1 a failure; 77 (skipped) without oiiotool, a failure with CI=true
# (tests/support/pn_skip.sh).
set -euo pipefail
BIN=$1
WORK=$2
SKIP_SH=$(cd "$(dirname "$0")/../support" && pwd)/pn_skip.sh
if ! command -v oiiotool >/dev/null || sh "$SKIP_SH" --hidden oiiotool; then
  exec sh "$SKIP_SH" compare_read_agreement "oiiotool (openimageio-tools)"
fi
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
"$BIN" ./*.exr ./*.tif ./*.png ./*.hdr || exit 1

# name, bytes (printf escapes), the size the message must name
fails=0
refuse() {
  printf "$2" >"$1"
  local out rc=0
  out=$("$BIN" "$1" 2>&1) || rc=$?
  if [ "$rc" -eq 2 ] && [[ $out == *": image too large ($3; at most"* ]]; then
    echo "$1: refused: $out"
  else
    echo "FAIL: $1: exit $rc, expected 'image too large ($3; ...)', got: $out" >&2
    fails=1
  fi
}
riff='RIFF\x40\x00\x00\x00WEBP'
refuse vp8l_bare.webp '\x2f\x00\x1e\x74\x1e\x6c\x65\x64\x69\x6d\x61\x67\x65' 7681x14801
refuse vp8l_riff.webp "${riff}VP8L\\x20\\x00\\x00\\x00\\x2f\\x01\\x16\\x00\\x1e\\x6b\\x00\\xf6" 5634x14337
refuse vp8x_riff.webp "${riff}VP8X\\x0a\\x00\\x00\\x00\\x00\\x00\\x00\\x00\\x1f\\x4e\\x00\\x1f\\x4e\\x00" 20000x20000
refuse vp8_riff.webp "${riff}VP8 \\x20\\x00\\x00\\x00\\x10\\x02\\x00\\x9d\\x01\\x2a\\xff\\x3f\\xff\\x3f" 16383x16383
refuse vp8_bare.webp '\x10\x00\x00\x9d\x01\x2a\x00\x30\x00\x30\x00\x00' 12288x12288
exit $fails
