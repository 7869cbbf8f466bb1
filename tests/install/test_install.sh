#!/usr/bin/env bash
# The installed tool works from its own files alone: install into a temporary prefix, move the prefix
# (so nothing can point back into the build or source tree), and run the installed binaries from there.
#   tests/install/test_install.sh BUILD_DIR
set -euo pipefail
build=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/first" >/dev/null
mv "$tmp/first" "$tmp/moved"
p=$tmp/moved
fail() { echo "test_install: $*" >&2; exit 1; }
for f in bin/sphx bin/sphx-gui share/sphx/presets/fig3.json share/man/man1/sphx.1 \
         share/applications/sphx-gui.desktop share/icons/hicolor/scalable/apps/sphx.svg; do
  [ -e "$p/$f" ] || fail "missing $f"
done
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
echo "test_install: ok ($p)"
