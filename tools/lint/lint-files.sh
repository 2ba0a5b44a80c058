# Sourced by tools/lint/{cppcheck,clang-tidy}.sh and clang-tidy-changed.sh.
# shellcheck shell=bash

# lint_tus BUILD_DIR PROFILE: the first-party translation units of the compile database
# BUILD_DIR/compile_commands.json (files inside the repository, outside any build tree),
# relative to the repository root, sorted; derived, not listed by hand, so every
# first-party .cpp the build compiles is analysed. PROFILE:
#   embedded  firmware/, hal/, plant_sim/canopen_slave/ and tests/unit/lint/all_headers.cpp
#             (which includes every firmware/hal header): the repository's .clang-tidy
#   host      every other one (can_bridge, plant_sim, tools, tests): clang-tidy-host.yaml
lint_tus() {
  /usr/bin/python3 - "$1" "$2" "$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)" <<'PY'
import json, os, sys
build, profile, root = sys.argv[1], sys.argv[2], os.path.realpath(sys.argv[3])
db = json.load(open(os.path.join(build, "compile_commands.json")))
builds = {os.path.realpath(build)}
out = set()
for c in db:
    f = os.path.realpath(os.path.join(c.get("directory", ""), c["file"]))
    if not f.startswith(root + os.sep) or any(f.startswith(b + os.sep) for b in builds):
        continue
    rel = os.path.relpath(f, root)
    if rel.startswith("build/") or not rel.endswith(".cpp"):
        continue
    embedded = rel.startswith(("firmware/", "hal/", "plant_sim/canopen_slave/")) or rel == "tests/unit/lint/all_headers.cpp"
    if (profile == "embedded") == embedded:
        out.add(rel)
print("\n".join(sorted(out)))
PY
}

# The translation units cppcheck analyses (explicit; clang-tidy uses lint_tus).
lint_firmware_hal_tus=(
  firmware/src/instantiations.cpp
  hal/src/canopen.cpp
  hal/src/canopen_master.cpp
  hal/src/cia402.cpp
  hal/src/pdo.cpp
  hal/src/sdo.cpp
  hal/src/units.cpp
  plant_sim/canopen_slave/src/object_dictionary.cpp
  plant_sim/canopen_slave/src/sdo_server.cpp
  tests/unit/lint/all_headers.cpp
)
# Host-side code linted by cppcheck only (OS and MuJoCo code: not under the embedded
# clang-tidy profile).
lint_host_tus=(
  can_bridge/src/socketcan_port.cpp
  can_bridge/src/filter_drop_counter.cpp
  plant_sim/src/mujoco_plant.cpp
)
