# Writes the git description of SOURCE_DIR ("1a6e5df", "v0.2-3-g1a6e5df-dirty", or "unknown" without git)
# as a C++ string literal to OUT. Run at every build, not only at configure time, so a commit made
# after configuring is still seen; OUT is rewritten only when the description changed, so a build
# without a new commit recompiles nothing.
execute_process(COMMAND git -C "${SOURCE_DIR}" describe --always --dirty
                OUTPUT_VARIABLE description RESULT_VARIABLE status
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT status EQUAL 0 OR description STREQUAL "")
  set(description "unknown")
endif()
file(WRITE "${OUT}.new" "\"${description}\"\n")
file(COPY_FILE "${OUT}.new" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.new")
