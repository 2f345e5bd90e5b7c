#!/usr/bin/env bash
# Checks that the lines of *.c and *.h that the commits since BASE changed
# are formatted as .clang-format says (git clang-format --diff BASE HEAD):
# only those lines, as committed (not the working tree), and not the
# shaders. The rest of the tree was formatted by hand and is not checked.
# Prints the diff that would fix them and exits 1; exits 0 when they are
# formatted, 2 when it cannot check.
# Usage: scripts/check-format.sh [BASE]
#   BASE defaults to HEAD~1 (the last commit). A branch, e.g. origin/main,
#   checks the commits since HEAD forked from it. With no parent (a single
#   commit), every line of the commit's *.c and *.h is checked.
# To fix: git clang-format BASE (formats those lines in the working tree).
set -euo pipefail
cd "$(dirname "$0")/.."
die() { echo "check-format.sh: $*" >&2; exit 2; }

command -v clang-format >/dev/null || die "clang-format is missing (scripts/setup.sh installs it)"
command -v git-clang-format >/dev/null || die "git-clang-format is missing (Debian's clang-format has it)"
[[ -f .clang-format ]] || die "no .clang-format at the top of the tree"
head=$(git rev-parse --verify -q 'HEAD^{commit}') || die "no commit to check"
version=$(clang-format --version | sed -n 's/.*version \([0-9][0-9.]*\).*/\1/p')

if (($#)); then
  base=$(git rev-parse --verify -q "$1^{commit}") || die "'$1' is not a commit"
  base=$(git merge-base "$base" "$head") || die "'$1' and HEAD have no common ancestor"
elif ! base=$(git rev-parse --verify -q 'HEAD~1^{commit}'); then
  [[ $(git rev-parse --is-shallow-repository) == false ]] ||
    die "a shallow clone without HEAD's parent: fetch it (git fetch --deepen=1) or name a BASE"
  base=
fi

if [[ -z $base ]]; then
  # the root commit: all of its lines are new
  files=()
  while IFS= read -r -d '' f; do
    if [[ $f == *.[ch] ]]; then files+=("$f"); fi
  done < <(git ls-tree -r -z --name-only "$head")
  echo "check-format: clang-format $version on every line of the ${#files[@]} *.c/*.h files of" \
       "$(git rev-parse --short "$head") (a commit with no parent)"
  out=""
  for f in "${files[@]}"; do
    formatted=$(git cat-file blob "$head:$f" | clang-format --style=file --assume-filename="$f") ||
      die "clang-format failed on $f"
    d=$(diff -u --label "a/$f" --label "b/$f" <(git cat-file blob "$head:$f") \
        <(printf '%s\n' "$formatted")) || true
    if [[ -n $d ]]; then out+="$d"$'\n'; fi
  done
  fix="clang-format -i FILE"
else
  commits=$(git rev-list --count "$base..$head")
  nfiles=$(git diff-tree -r --name-only --diff-filter=d "$base" "$head" -- '*.c' '*.h' | wc -l)
  echo "check-format: clang-format $version on the lines of *.c/*.h that" \
       "$(git rev-parse --short "$base")..$(git rev-parse --short "$head") changes" \
       "($commits commit(s), $nfiles file(s))"
  ((commits > 0)) || exit 0
  # git clang-format's exit status says only whether a file was looked at, so
  # the diff it prints decides
  rc=0
  out=$(git -c color.ui=never -c color.diff=never \
        clang-format --diff --style=file --extensions c,h "$base" "$head" --) || rc=$?
  ((rc <= 1)) || { printf '%s\n' "$out"; die "git clang-format failed (exit $rc)"; }
  fix="git clang-format ${1:-HEAD~1}"
fi

if grep -q '^@@' <<<"$out"; then
  printf '%s\n' "$out"
  echo "check-format: not formatted as .clang-format says; fix with: $fix" >&2
  exit 1
fi
echo "check-format: formatted"
