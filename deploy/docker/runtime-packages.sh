#!/bin/sh
# Prints, one per line as PACKAGE=VERSION, the Debian packages that own the
# shared libraries the given binaries load (ldd, i.e. transitively). Run in the
# Dockerfile's build stage, where exactly scripts/packages.txt was installed, so
# the runtime stage installs the runtime subset of that list's dependency
# closure at the very versions the binaries were linked against.
# Libraries under the folders in $MG_COPIED_LIBRARY_DIRS (colon-separated,
# e.g. /opt/libtorch/lib for a CUDA LibTorch) are skipped: the image copies
# those folders instead of installing packages for them.
set -eu
[ "$#" -gt 0 ] || { echo "usage: $0 BINARY..." >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# ldd prints "name => /path (addr)" or "/path (addr)"; keep the paths.
for binary in "$@"; do
  [ -f "$binary" ] || { echo "$0: no such file: $binary" >&2; exit 1; }
  ldd "$binary" >"$work/ldd" || { echo "$0: ldd failed on $binary" >&2; exit 1; }
  if grep 'not found' "$work/ldd" >&2; then
    echo "$0: unresolved libraries in $binary" >&2
    exit 1
  fi
  sed -n -e 's/.*=> \(\/[^ ]*\) .*/\1/p' \
    -e 's/^[[:space:]]*\(\/[^ ]*\) .*/\1/p' "$work/ldd"
done >"$work/ldd-paths"
sort -u "$work/ldd-paths" >"$work/all-libraries"
cp "$work/all-libraries" "$work/libraries"
echo "${MG_COPIED_LIBRARY_DIRS:-}" | tr ':' '\n' | while read -r dir; do
  [ -n "$dir" ] || continue
  grep -v -F "${dir%/}/" "$work/libraries" >"$work/kept" || true
  mv "$work/kept" "$work/libraries"
done

# dpkg records the path a package ships; ldd may report it through the
# merged-/usr symlinks or an alternatives link, so look up every spelling:
# "LIBRARY CANDIDATE" pairs, then one dpkg-query call for all candidates.
while read -r library; do
  real="$(readlink -f "$library")"
  for candidate in "$library" "$real" "${library#/usr}" "${real#/usr}" \
    "/usr$library" "/usr$real"; do
    echo "$library $candidate"
  done
done <"$work/libraries" | sort -u >"$work/candidates"
# dpkg-query exits 1 when some spelling is unowned; the check below decides.
cut -d' ' -f2 "$work/candidates" | sort -u | xargs dpkg-query -S \
  2>/dev/null >"$work/owners" || true

# owners lines: "package[:arch][, package...]: /path".
awk -v prog="$0" '
  FILENAME == ARGV[1] {
    split($0, parts, ": ")
    n = split(parts[1], names, ", ")
    for (i = 1; i <= n; i++) { sub(/:.*/, "", names[i]); owner[parts[2]] = owner[parts[2]] " " names[i] }
    next
  }
  { libs[$1] = 1; if ($2 in owner) found[$1] = owner[$2] }
  END {
    bad = 0
    for (l in libs) {
      if (!(l in found)) { print prog ": no package owns " l > "/dev/stderr"; bad = 1; continue }
      n = split(found[l], names, " ")
      for (i = 1; i <= n; i++) print names[i]
    }
    exit bad
  }' "$work/owners" "$work/candidates" >"$work/packages"

[ -s "$work/packages" ] || { echo "$0: no libraries found" >&2; exit 1; }
# shellcheck disable=SC2016 # dpkg-query expands ${Package}, not the shell.
sort -u "$work/packages" | xargs dpkg-query -W -f='${Package}=${Version}\n'
