#!/bin/sh
# Prints the Debian packages that provide the shared libraries the given executables link
# directly (their NEEDED entries; apt pulls in the rest), one name a line, sorted, so the runtime
# images install exactly what the build linked.
# Usage: runtime-packages.sh EXECUTABLE...   (needs ldd, objdump from binutils, dpkg)
set -eu
paths=$(for exe in "$@"; do
  deps=$(ldd "$exe")
  for so in $(objdump -p "$exe" | awk '$1 == "NEEDED" {print $2}'); do
    echo "$deps" | awk -v so="$so" '$1 == so && $3 ~ /^\// {print $3}'
  done
done | sort -u)
[ -n "$paths" ] || exit 0
# Debian 12 is merged-/usr: dpkg may know a library under /lib, /usr/lib or its real path
candidates=$(for p in $paths; do echo "$p"; echo "/usr$p"; readlink -f "$p"; done | sort -u)
# shellcheck disable=SC2086
dpkg -S $candidates 2>/dev/null | sed 's/:.*//' | sort -u
