#!/usr/bin/env bash
# layering.sh SOURCE_DIR — the include rule of docs/architecture.md, checked on the code.
# layering.sh --self-test SOURCE_DIR — shows that the check catches what it is meant to catch.
#
# The table of layers is read from docs/architecture.md itself (the rows between the markers
# "layering-table-begin" and "layering-table-end"), so the page and this test cannot disagree:
# one row per directory of src/, giving its layer and the other modules whose headers it may
# include. The check then fails when
#   - the table lets a module include a module of its own or a higher layer;
#   - a directory of src/ has no row, or a row no directory;
#   - two modules have a header of the same name (an include could not say whose it is);
#   - a file of src/MODULE/ has an #include "..." of a header of a module MODULE may not include
#     (upward: a higher layer; sideways: another module of the same layer; or simply not listed),
#     of another module's private header (NAME_int.h), or of a header that is in no module.
# Angle-bracket includes (system and third-party headers) are not the project's and are not
# looked at. On success it prints which modules each module includes today.
#
# --self-test copies src/ and the page into a temporary directory, checks that the copy passes,
# then adds one bad include at a time (an upward one, a sideways one, another module's private
# header, a header that does not exist) and checks that each is reported with its file and
# line. Exit 0 when every expectation held.
set -euo pipefail

die() { echo "layering: $*" >&2; exit 2; }

check() {
  local root=$1
  local doc=$root/docs/architecture.md
  [[ -f $doc ]] || die "$doc not found"
  [[ -d $root/src ]] || die "$root/src not found"

  declare -A layer=() allow=()
  local row mod lay inc n_rows=0 in_table=0
  while IFS= read -r row; do
    if [[ $row == *layering-table-begin* ]]; then in_table=1; continue; fi
    if [[ $row == *layering-table-end* ]]; then in_table=0; continue; fi
    (( in_table )) || continue
    # | layer | `module` | may include | what it is |
    [[ $row =~ ^\|[[:space:]]*([0-9]+)[[:space:]]*\|[[:space:]]*\`([a-z_]+)\`[[:space:]]*\|([^|]*)\| ]] || continue
    lay=${BASH_REMATCH[1]}
    mod=${BASH_REMATCH[2]}
    inc=${BASH_REMATCH[3]//[\`,]/ }
    inc=${inc//—/}
    [[ -z ${layer[$mod]+x} ]] || die "docs/architecture.md: module $mod has two rows"
    layer[$mod]=$lay
    allow[$mod]=$(echo $inc)
    n_rows=$((n_rows + 1))
  done < "$doc"
  (( n_rows > 0 )) || die "no layer table between layering-table-begin and layering-table-end in $doc"

  local bad=0 m t
  for m in "${!layer[@]}"; do
    for t in ${allow[$m]}; do
      if [[ -z ${layer[$t]+x} ]]; then
        echo "docs/architecture.md: $m may include '$t', which has no row"; bad=1
      elif (( layer[$t] >= layer[$m] )); then
        echo "docs/architecture.md: $m (layer ${layer[$m]}) may include $t (layer ${layer[$t]}): the table itself points sideways or up"; bad=1
      fi
    done
    [[ -d $root/src/$m ]] || { echo "docs/architecture.md: row $m has no directory src/$m"; bad=1; }
  done
  local d
  for d in "$root"/src/*/; do
    m=$(basename "$d")
    [[ -n ${layer[$m]+x} ]] || { echo "src/$m: not in the layer table of docs/architecture.md"; bad=1; }
  done
  (( bad == 0 )) || return 1

  # Header name -> owning module.
  declare -A owner=()
  local h base
  for m in "${!layer[@]}"; do
    while IFS= read -r h; do
      base=${h##*/}
      if [[ -n ${owner[$base]+x} && ${owner[$base]} != "$m" ]]; then
        echo "header $base is in src/${owner[$base]} and in src/$m: an include cannot say which"; bad=1
      fi
      owner[$base]=$m
    done < <(find "$root/src/$m" -name '*.h' -type f)
  done
  (( bad == 0 )) || return 1

  # Every quoted include of every file.
  declare -A uses=()
  local f line name tm n rel
  for m in $(printf '%s\n' "${!layer[@]}" | sort); do
    while IFS= read -r f; do
      while IFS= read -r line; do
        n=${line%%:*}
        name=${line#*:}
        name=${name#*\"}
        name=${name%%\"*}
        base=${name##*/}
        rel=${f#"$root"/}
        if [[ -z ${owner[$base]+x} ]]; then
          echo "$rel:$n: includes \"$name\", a header of no module in src/"; bad=1; continue
        fi
        tm=${owner[$base]}
        [[ $tm == "$m" ]] && continue
        if [[ $base == *_int.h ]]; then
          echo "$rel:$n: $m includes $base, the private header of $tm"; bad=1; continue
        fi
        if [[ " ${allow[$m]} " != *" $tm "* ]]; then
          local how="not in its row"
          if (( layer[$tm] > layer[$m] )); then how="upward"; elif (( layer[$tm] == layer[$m] )); then how="sideways"; fi
          echo "$rel:$n: $m (layer ${layer[$m]}) includes $base of $tm (layer ${layer[$tm]}): $how"; bad=1; continue
        fi
        uses[$m]+=" $tm"
      done < <(grep -n -E '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f" || true)
    done < <(find "$root/src/$m" -type f \( -name '*.c' -o -name '*.h' \) | sort)
  done
  if (( bad )); then
    echo "layering: FAILED (the rule and its table: docs/architecture.md, \"Layers\")"
    return 1
  fi
  echo "layering: every #include \"...\" in src/ follows docs/architecture.md. Included today:"
  for m in $(for k in "${!layer[@]}"; do echo "${layer[$k]} $k"; done | sort -n | cut -d' ' -f2); do
    printf '  %-9s (layer %s): %s\n' "$m" "${layer[$m]}" \
      "$(printf '%s\n' ${uses[$m]:-} | sort -u | tr '\n' ' ' | sed 's/ $//; s/^$/(none of the project)/')"
  done
  return 0
}

self_test() {
  local src=$1 tmp fails=0
  tmp=$(mktemp -d "${TMPDIR:-/tmp}/layering.XXXXXX")
  trap 'rm -rf "$tmp"' RETURN
  mkdir -p "$tmp/docs"
  cp "$src/docs/architecture.md" "$tmp/docs/"
  tar -C "$src" -cf - src | tar -C "$tmp" -xf -

  expect() { # expect WANT_RC PATTERN WHAT
    local out rc=0
    out=$(check "$tmp" 2>&1) || rc=$?
    if [[ $rc -ne $1 ]] || ! grep -q -e "$2" <<<"$out"; then
      echo "self-test: $3: exit $rc (wanted $1), output:"; echo "$out" | sed 's/^/    /'; fails=1
    else
      echo "self-test: $3: caught ($(grep -m1 -e "$2" <<<"$out"))"
    fi
  }
  expect 0 "follows docs/architecture.md" "the unchanged copy passes"
  # FILE|INCLUDE LINE|what the report must say|name of the case
  local c file inc want what
  local cases=(
    'src/codec/key.c|#include "store.h"|src/codec/key.c:[0-9]*: codec (layer 1) includes store.h of store (layer 2): upward|an upward include'
    'src/render/render_csv.c|#include "store_codec.h"|src/render/render_csv.c:[0-9]*: render (layer 2) includes store_codec.h of store (layer 2): sideways|a sideways include'
    'src/server/api.c|#include "codec_int.h"|src/server/api.c:[0-9]*: server includes codec_int.h, the private header of codec|another module'"'"'s private header'
    'src/engine/sim.c|#include "no_such_header.h"|src/engine/sim.c:[0-9]*: includes "no_such_header.h", a header of no module|a header of no module'
  )
  for c in "${cases[@]}"; do
    IFS='|' read -r file inc want what <<<"$c"
    cp "$tmp/$file" "$tmp/$file.orig"
    printf '%s\n' "$inc" >> "$tmp/$file"
    expect 1 "$want" "$what"
    mv "$tmp/$file.orig" "$tmp/$file"
  done
  mkdir "$tmp/src/newmod"
  expect 1 'src/newmod: not in the layer table' "a module without a row"
  rmdir "$tmp/src/newmod"
  return $fails
}

if [[ ${1:-} == --self-test ]]; then
  [[ $# -eq 2 ]] || die "usage: layering.sh --self-test SOURCE_DIR"
  self_test "$2"
else
  [[ $# -eq 1 ]] || die "usage: layering.sh SOURCE_DIR | --self-test SOURCE_DIR"
  check "$1"
fi
