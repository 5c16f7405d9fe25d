#!/bin/sh
# Prints the build packages of an image: the PKGS list of scripts/install_deps.sh (the project's
# one list) without what only the tests, benchmarks and reports use (the images build with
# FIRL_BUILD_TESTS=OFF and FIRL_BUILD_BENCH=OFF); with --no-torch also without libtorch (the
# agent-only tree). A new build dependency added to install_deps.sh is picked up here by itself.
# Usage: build-packages.sh INSTALL_DEPS_SH [--no-torch]
set -eu
src=$1
drop="googletest libgtest-dev libbenchmark-dev chromium gnuplot-nox librsvg2-bin python3-torch"
drop="$drop podman runc debootstrap podman-compose"   # the container test's tools
[ "${2:-}" = "--no-torch" ] && drop="$drop libtorch-dev libopenblas0-pthread"
pkgs=$(sed -n '/^PKGS=(/,/^)/{/^PKGS=(/d;/^)/d;s/#.*//;p}' "$src" | tr -s ' \t' '\n' | grep -v '^$')
echo "$pkgs" | grep -qx libfastrtps-dev || { echo "build-packages.sh: no PKGS=( ... ) list in $src" >&2; exit 1; }
for p in $pkgs; do
  case " $drop " in *" $p "*) ;; *) echo "$p" ;; esac
done
