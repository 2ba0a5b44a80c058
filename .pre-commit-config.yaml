# pre-commit hooks (Debian package pre-commit; `pre-commit install` once per clone).
# Every hook is a local command: nothing is downloaded.
#   format        clang-format (.clang-format) on the changed C++ files
#   clang-tidy    the repository's .clang-tidy on the changed files (needs build/release,
#                 or FLEXARM_BUILD_DIR, configured: cmake --preset release)
#   embedded      the firmware/hal rules: no heap, exceptions, RTTI, OS headers
#   layering      the dependency direction (a configure of the tree checks it)
repos:
  - repo: local
    hooks:
      - id: format
        name: clang-format
        entry: clang-format -i
        language: system
        types_or: [c++]
      - id: clang-tidy
        name: clang-tidy (changed files)
        entry: tools/lint/clang-tidy-changed.sh
        language: system
        types_or: [c++]
      - id: embedded
        name: embedded rules (firmware/, hal/, plant_sim/canopen_slave/)
        entry: bash tools/lint/embedded-rules.sh
        language: system
        pass_filenames: false
        files: ^(firmware|hal|plant_sim/canopen_slave)/
      - id: layering
        name: dependency direction (cmake/Layering.cmake)
        entry: cmake --preset release
        language: system
        pass_filenames: false
        files: (CMakeLists\.txt|\.cmake)$
