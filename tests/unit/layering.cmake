# No module includes a header of a layer above it (nor of a module beside it, nor another
# module's private NAME_int.h): every #include "..." in src/ against the layer table of
# docs/architecture.md, which the script reads from the page itself.
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/layering.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS unit)
# The check's self-test: on a copy of src/, an upward, a sideways, a private and an unknown
# include and a module without a row must each be reported with its file and line.
add_test(NAME layering_selftest COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/layering.sh --self-test ${CMAKE_SOURCE_DIR})
set_tests_properties(layering_selftest PROPERTIES LABELS unit)
