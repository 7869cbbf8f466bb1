#!/usr/bin/env bash
# The installed tool works from its own files alone: install into a temporary prefix, move the prefix,
# hide the source and build trees (a private mount namespace with an empty tmpfs over each), and run
# the installed binaries and import the installed Python module from there.
#   tests/install/test_install.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
fail() { echo "test_install: $*" >&2; exit 1; }
# Run again in a mount namespace of our own (root, as CI is; util-linux's unshare).
if [ -z "${SPHX_INSTALL_NS:-}" ] && unshare -m true 2>/dev/null; then
  exec unshare -m env SPHX_INSTALL_NS=1 bash "${BASH_SOURCE[0]}" "$@"
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/first" >/dev/null
mv "$tmp/first" "$tmp/moved"
p=$tmp/moved
hidden="no (unshare -m is not allowed here: only the prefix was moved)"
if [ -n "${SPHX_INSTALL_NS:-}" ]; then
  mount --make-rprivate / 2>/dev/null || true
  mount -t tmpfs none "$src"
  case "$build/" in "$src"/*) ;; *) mount -t tmpfs none "$build" ;; esac
  [ -z "$(ls -A "$src")" ] || fail "the source tree is still visible"
  hidden="yes ($src and $build are empty here)"
fi
for f in bin/sphx bin/sphx-gui share/sphx/presets/fig3.json share/man/man1/sphx.1 \
         share/applications/sphx-gui.desktop share/icons/hicolor/scalable/apps/sphx.svg; do
  [ -e "$p/$f" ] || fail "missing $f"
done
# The Python module, imported by Debian's python3 from the installed files alone.
module=$(ls -d "$p"/lib/python3*/dist-packages/sphx 2>/dev/null | head -1)
[ -n "$module" ] && [ -e "$module/__init__.py" ] && ls "$module"/_core*.so >/dev/null 2>&1 || fail "no installed Python module under $p/lib"
(cd "$tmp" && PYTHONPATH=$(dirname "$module") /usr/bin/python3 -c '
import sys, sphx
assert sphx.__file__.startswith(sys.argv[1]), sphx.__file__
x = sphx.sample(2000, 0.25, seed=1)
f = sphx.field(x, 0.25, 5/3, neighbours=40)
assert f["grad"].shape == (2000, 3) and (f["E_r"] >= 0).all()
' "$p") || fail "import sphx from $module"
"$p/bin/sphx" --version | grep -Eq '^sphx [0-9.]+ \(whole-field kernels: (avx512|avx2|sse2)\)$' || fail "sphx --version"
env -u DISPLAY "$p/bin/sphx-gui" --version | grep -Eq '^sphx-gui [0-9.]+ \(whole-field kernels: ' || fail "sphx-gui --version"
# The presets are the installed ones, found relative to the moved binary; SPHX_PRESETS is not set.
[ "$(env -u SPHX_PRESETS "$p/bin/sphx" render --list | head -1)" = "presets from $p/share/sphx/presets" ] ||
  fail "presets not found beside the installed binary: $("$p/bin/sphx" render --list | head -1)"
# A figure from the installed files, with no display at all.
(cd "$tmp" && env -u DISPLAY -u SPHX_PRESETS "$p/bin/sphx" render --preset fig3 --out "$tmp/fig3.png" --quiet 2>/dev/null)
[ -s "$tmp/fig3.png" ] || fail "render --preset fig3 wrote nothing"
# The man page is the command line: every subcommand, and options of each.
page=$(MANWIDTH=120 man -l "$p/share/man/man1/sphx.1" 2>/dev/null)
for s in "sphx sample" "sphx field" "sphx sweep" "sphx summary" "sphx bench sweep" "sphx render" "sphx reproduce" \
         "--memory-limit" "--probes-per-shell"; do
  grep -q -- "$s" <<<"$page" || fail "the man page lacks '$s'"
done
grep -q '^Exec=sphx-gui$' "$p/share/applications/sphx-gui.desktop" || fail "desktop entry"
echo "test_install: ok ($p; source tree hidden: $hidden)"
