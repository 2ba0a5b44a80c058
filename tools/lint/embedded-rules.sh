#!/usr/bin/env bash
# Embedded rules for the controller core (firmware/) and the hal (hal/): no heap, no
# exceptions, no RTTI, no dynamic-size Eigen types, no OS/Linux headers.
# Comments and string/char literals are stripped before matching (so "heap-free" in a
# comment is fine); every offending line is printed as file:line: rule: source, and the
# script exits 1 if there is any.
#
#   tools/lint/embedded-rules.sh                 check firmware/, hal/ and plant_sim/canopen_slave/ of this repo
#   tools/lint/embedded-rules.sh DIR|FILE ...    check these instead (used by the self-test)
#   tools/lint/embedded-rules.sh --self-test     check the checker on temporary files
#
# Excluded: firmware/board/ (start-up code, heap probes) and any tests/ or test/ directory.
# Run as CTests lint.embedded_rules and lint.embedded_rules_selftest (tests/unit/lint).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

# rule name | PCRE matched against the code of one line (comments and literals removed)
rules=(
  'heap: new/delete|\bnew\b|\bdelete\b(?!\s*;)'
  'heap: C allocation|\b(malloc|calloc|realloc|aligned_alloc|free)\s*\('
  'heap: owning std container/wrapper|\bstd::(vector|string|wstring|function|map|multimap|unordered_map|set|unordered_set|list|deque|unique_ptr|shared_ptr|weak_ptr|make_unique|make_shared|any)\b'
  'exceptions|\b(throw|try|catch)\b'
  'RTTI|\b(dynamic_cast|typeid)\b'
  'dynamic Eigen type|\b(Matrix|Vector|RowVector|Array)X\w*\b|\b(Matrix|Array)[1-4]X\w*\b|\bDynamic\b'
  'OS/heap header|^\s*#\s*include\s*<(thread|mutex|shared_mutex|condition_variable|future|atomic_wait|iostream|istream|ostream|sstream|fstream|chrono|vector|string|map|unordered_map|set|list|deque|memory|functional|any|regex|filesystem|sys/[^>]*|linux/[^>]*|unistd\.h|pthread\.h|fcntl\.h|signal\.h|poll\.h|termios\.h|dlfcn\.h)>'
)

# Strip //, /* */ comments and "..." / '...' literals, keeping line numbering (awk state
# machine over characters; a block comment can span lines). #include <...> is kept.
strip() {
  awk '
    BEGIN { inblock = 0 }
    {
      line = $0; out = ""; i = 1; n = length(line)
      while (i <= n) {
        c = substr(line, i, 1); c2 = substr(line, i, 2)
        if (inblock) {
          if (c2 == "*/") { inblock = 0; i += 2 } else { i++ }
          continue
        }
        if (c2 == "//") break
        if (c2 == "/*") { inblock = 1; i += 2; continue }
        if (c == "\"" || c == "\047") {
          q = c; i++
          while (i <= n) {
            d = substr(line, i, 1)
            if (d == "\\") { i += 2; continue }
            i++
            if (d == q) break
          }
          out = out q q
          continue
        }
        out = out c; i++
      }
      print out
    }' "$1"
}

check() {  # check PATH... -> prints offences, returns 1 if any
  local files=() bad=0
  while IFS= read -r -d '' f; do files+=("$f"); done < <(
    find "$@" \( -type d \( -path '*/firmware/board' -o -name tests -o -name test \) -prune \) -o \
      -type f \( -name '*.hpp' -o -name '*.h' -o -name '*.cpp' -o -name '*.cc' -o -name '*.c' -o -name '*.ipp' \) \
      -print0 | sort -z)
  local f rule name re ln
  for f in "${files[@]}"; do
    local code
    code=$(strip "$f")
    for rule in "${rules[@]}"; do
      name=${rule%%|*}
      re=${rule#*|}
      while IFS= read -r ln; do
        [[ -z "$ln" ]] && continue
        printf '%s:%s: %s: %s\n' "${f#"$root"/}" "$ln" "$name" "$(sed -n "${ln}p" "$f")"
        bad=1
      done < <(grep -nP -- "$re" <<<"$code" | cut -d: -f1 || true)
    done
  done
  echo "embedded-rules: ${#files[@]} files checked" >&2
  return "$bad"
}

self_test() {
  local t
  t=$(mktemp -d)
  trap 'rm -rf "$t"' RETURN
  mkdir -p "$t/firmware/include" "$t/firmware/board/x" "$t/hal/tests"
  # clean: the words only in comments and strings, fixed-size Eigen, allowed headers
  cat >"$t/firmware/include/clean.hpp" <<'EOF'
// Heap-free: no new, no malloc/free, no throw, no std::vector, no MatrixXd.
/* a block comment that mentions new
   and try { } catch (...) and dynamic_cast */
#include <array>
#include <cstdint>
#include <string_view>
const char* kMsg = "new std::string; throw";  // a literal
constexpr char kQuote = '"';
inline int renewal(int news) { return news; }  // identifiers containing new are fine
struct NoCopy { NoCopy(const NoCopy&) = delete; };  // deleted functions are fine
template <class S> using V3 = Eigen::Matrix<S, 3, 1>;
EOF
  # excluded directories may do what they like
  echo 'int* p = new int;' >"$t/firmware/board/x/startup.cpp"
  echo 'int* p = new int;' >"$t/hal/tests/t.cpp"
  local out
  if ! out=$(check "$t/firmware" "$t/hal" 2>&1); then
    echo "self-test FAILED: clean tree reported:"; echo "$out"; return 1
  fi
  # one offence per rule, each must be reported with file:line
  cat >"$t/hal/bad.cpp" <<'EOF'
#include <vector>
int* p = new int;
void f() { void* q = malloc(4); free(q); }
std::unique_ptr<int> u;
void g() { throw 1; }
void h(int* r) { delete r; }
auto* d = dynamic_cast<B*>(b);
Eigen::MatrixXd m;
#include <sys/socket.h>
EOF
  if out=$(check "$t/firmware" "$t/hal" 2>&1); then
    echo "self-test FAILED: 'new' and friends not detected"; return 1
  fi
  local want
  for want in 'bad.cpp:1: OS/heap header' 'bad.cpp:2: heap: new/delete' 'bad.cpp:3: heap: C allocation' \
              'bad.cpp:4: heap: owning std' 'bad.cpp:5: exceptions' 'bad.cpp:6: heap: new/delete' \
              'bad.cpp:7: RTTI' 'bad.cpp:8: dynamic Eigen type' 'bad.cpp:9: OS/heap header'; do
    if ! grep -qF "$want" <<<"$out"; then
      echo "self-test FAILED: expected '$want' in:"; echo "$out"; return 1
    fi
  done
  if grep -qE 'clean\.hpp|startup\.cpp|t\.cpp' <<<"$out"; then
    echo "self-test FAILED: clean or excluded file reported:"; echo "$out"; return 1
  fi
  echo "embedded-rules self-test passed (checker fails on 'new' etc., passes clean code)"
}

case "${1:-}" in
  --self-test) self_test ;;
  "") check "$root/firmware" "$root/hal" "$root/plant_sim/canopen_slave" && echo "embedded-rules: OK" ;;
  *) check "$@" && echo "embedded-rules: OK" ;;
esac
