#!/usr/bin/env bash
# cpack -G DEB in the build tree makes a package holding the binaries, the presets, the man page and the
# desktop entry, whose dependencies name the runtime packages of scripts/debian-packages.txt.
#   tests/install/test_deb.sh BUILD_DIR
set -euo pipefail
build=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$build" && cpack -G DEB -B "$tmp" >/dev/null)
deb=$(ls "$tmp"/*.deb)
fail() { echo "test_deb: $*" >&2; exit 1; }
files=$(dpkg-deb -c "$deb" | awk '{print $6}')
for f in ./usr/bin/sphx ./usr/bin/sphx-gui ./usr/share/sphx/presets/fig3.json ./usr/share/sphx/presets/fig13.json \
         ./usr/share/man/man1/sphx.1 ./usr/share/applications/sphx-gui.desktop; do
  grep -qx -- "$f" <<<"$files" || fail "the package lacks $f"
done
# The Python module where Debian's python3 finds it (/usr/lib/python3.X/dist-packages).
for f in '__init__\.py' '_core\.cpython-3[0-9]*-[^/]*\.so'; do
  grep -Eqx -- "\./usr/lib/python3\.[0-9]+/dist-packages/sphx/$f" <<<"$files" || fail "the package lacks sphx/$f"
done
depends=$(dpkg-deb -f "$deb" Depends)
for d in xvfb fonts-dejavu-core libvtk9.1 libqt6widgets6 python3-numpy; do
  grep -q "$d" <<<"$depends" || fail "Depends lacks $d: $depends"
done
echo "test_deb: ok ($(basename "$deb"), $(wc -l <<<"$files") entries)"
