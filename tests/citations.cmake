# Every citation in code and docs points into this repository (docs/conventions.md,
# "Naming and style"): scripts/check-citations over the source tree, and its self-test on a
# scratch tree with known bad citations, so that a checker that stopped finding anything
# fails too. python3 from Debian, nothing else.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME citations
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-citations
          --root ${PROJECT_SOURCE_DIR})
add_test(NAME citations_self_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-citations --self-test)
set_tests_properties(citations citations_self_test PROPERTIES TIMEOUT 120 LABELS docs)

# Every XML file the project ships (DDS configurations and profiles) is well-formed XML:
# Cyclone's and Fast DDS's parsers are lenient (both took comments with "--" in them, which
# XML forbids), other tools that read them are not.
file(GLOB_RECURSE teleop_xml_files CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/config/*.xml ${PROJECT_SOURCE_DIR}/deploy/*.xml)
add_test(NAME xml_well_formed
  COMMAND ${Python3_EXECUTABLE} -c
    "import sys, xml.dom.minidom as m\nfor f in sys.argv[1:]:\n    m.parse(f)\nprint(len(sys.argv) - 1, 'files')"
    ${teleop_xml_files})
set_tests_properties(xml_well_formed PROPERTIES TIMEOUT 60 LABELS docs
  PASS_REGULAR_EXPRESSION "^[1-9][0-9]* files")

# No function outside tests over 80 lines unless docs/architecture.md names it ("Functions
# over 80 lines"), and a named one does not grow (scripts/check-function-lengths; Universal
# Ctags gives the line ranges). Its self-test plants each kind of problem in a scratch tree.
find_program(TELEOP_CTAGS ctags REQUIRED)
add_test(NAME function_lengths
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-function-lengths
          --root ${PROJECT_SOURCE_DIR})
add_test(NAME function_lengths_self_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-function-lengths --self-test)
set_tests_properties(function_lengths function_lengths_self_test PROPERTIES TIMEOUT 120 LABELS docs
  PASS_REGULAR_EXPRESSION " 0 problem\\(s\\)|self-test: [1-9]")
