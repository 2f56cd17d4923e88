#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# CTest packaging.deb_install: builds the .deb from a build tree with CPack, unpacks it into a
# staging root with dpkg -x, and runs the installed programs from there. The installed programs
# must find the installed device descriptions (<root>/usr/share/hapticon/devices), not the source
# tree's: after a first run, the staged reference.json is broken on purpose, and the programs
# must then fail on that file, by its staged path. Then lintian, when given, must report no error.
#   test_deb_install.sh BUILD_DIR CPACK VERSION WITH_UI(ON|OFF) [LINTIAN]
set -euo pipefail

build_dir=$1 cpack=$2 version=$3 with_ui=$4 lintian=${5:-}
work=$(mktemp -d "${TMPDIR:-/tmp}/hapticon-deb.XXXXXX")
trap 'rm -rf "$work"' EXIT
work=$(realpath "$work")
fail() {
  echo "packaging.deb_install: $*" >&2
  exit 1
}

# Package: the build tree's CPack configuration, written into the temporary directory.
"$cpack" --config "$build_dir/CPackConfig.cmake" -B "$work/pkg" >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log" >&2; fail "cpack failed"; }
debs=("$work"/pkg/hapticon_"$version"_*.deb)
[[ -f ${debs[0]} ]] || fail "no hapticon_${version}_*.deb in $work/pkg: $(ls "$work/pkg")"
deb=${debs[0]}
echo "package: $(basename "$deb") ($(stat -c %s "$deb") bytes)"

root=$work/root
dpkg -x "$deb" "$root"
bin=$root/usr/bin
devices=$root/usr/share/hapticon/devices
for f in "$bin/hapticon-cli" "$bin/hapticon-devsim" "$devices/reference.json" \
  "$devices/reference-canopen.json" "$root/usr/share/doc/hapticon/copyright" \
  "$root/usr/share/doc/hapticon/changelog.gz"; do
  [[ -f $f ]] || fail "not in the package: ${f#"$root"}"
done

# Nothing may point the programs at a resource folder but their own location.
unset HAPTICON_RESOURCE_DIR
export QT_QPA_PLATFORM=offscreen

out=$("$bin/hapticon-cli" --version)
[[ $out =~ ^hapticon-cli\ ${version//./\\.}\ \(commit\ ([0-9a-f]+(-dirty)?|unknown)\)$ ]] ||
  fail "hapticon-cli --version printed '$out'"
echo "installed: $out"
out=$("$bin/hapticon-devsim" --version)
[[ $out == "hapticon-devsim $version (commit "* ]] || fail "hapticon-devsim --version: '$out'"

out=$("$bin/hapticon-cli" fk --q=0,0,0,0,0,0) || fail "installed hapticon-cli fk failed"
[[ $out == *'"handle": ['* ]] || fail "hapticon-cli fk printed: $out"

if [[ $with_ui == ON ]]; then
  [[ -f $bin/hapticon ]] || fail "not in the package: /usr/bin/hapticon"
  out=$("$bin/hapticon" --version)
  [[ $out == "hapticon $version (commit "* ]] || fail "hapticon --version printed '$out'"
  "$bin/hapticon" --connect sim --screenshot "$work/shot.png" --after-ms 100 ||
    fail "installed hapticon --screenshot failed"
  [[ $(head -c 8 "$work/shot.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]] ||
    fail "hapticon --screenshot wrote no PNG"
fi

# Which description did they read? Break the staged one: each program must now fail and name it.
staged=$devices/reference.json
printf '{ "format_version": 1, "name": ' >"$staged"
expect_staged_error() {
  local name=$1
  shift
  local status=0
  "$@" >/dev/null 2>"$work/err" || status=$?
  [[ $status == 2 ]] || fail "$name with a broken staged reference.json: exit $status, expected 2"
  grep -qF "$staged" "$work/err" ||
    fail "$name did not read the staged $staged; stderr: $(cat "$work/err")"
  echo "$name reads ${staged#"$root"} from the staging root"
}
expect_staged_error hapticon-cli "$bin/hapticon-cli" fk --q=0,0,0,0,0,0
if [[ $with_ui == ON ]]; then
  expect_staged_error hapticon "$bin/hapticon" --screenshot "$work/shot2.png"
fi

if [[ -n $lintian ]]; then
  # --fail-on error: warnings are printed but do not fail the test.
  "$lintian" --fail-on error --display-info "$deb" || fail "lintian reported errors"
  echo "lintian: no errors"
fi
