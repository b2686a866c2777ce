# The docker-compose demo "paper" built and run for real (issue 15; docs/deploy.md,
# "docker-compose demos"): scripts/compose-demo builds the image (deploy/docker/Dockerfile, on
# the local debootstrap base), runs the three programs in three containers on a network of
# the test's own (172.28.9.0/24, project teleop-ctest), and checks that every service exited 0,
# that teleop merge wrote summary.json and that it equals teleop sim within 3 %, and that no
# container or network of the project is left. It uses a running dockerd (also one of the host
# namespace from inside a network namespace: the socket is a file) or starts one and stops it.
# Where no Docker engine can run (not root and none running, dockerd refused) it exits 77:
# skipped, with the reason in the output. Serial: the image build compiles the programs on
# both cores. TIMEOUT: a first run makes the base image (debootstrap, minutes on a loaded
# machine) and compiles the image (about 4 min); later runs reuse both (about 1 min).
add_test(NAME compose_demo
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/compose-demo paper
    --bin-dir ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --out ${CMAKE_BINARY_DIR}/compose-demo
    --project teleop-ctest --subnet 172.28.9 --duration 8)
set_tests_properties(compose_demo PROPERTIES
  SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 2400 LABELS "compose;docker")

# Demo "mixed" (issue 15, demo c): the same image (built by compose_demo, which runs first;
# run alone it builds it), leader and follower on Fast DDS, the channel on Cyclone DDS, each
# program's log and <role>.json naming its vendor, and the same checks. With the image cached
# it takes well under a minute.
add_test(NAME compose_demo_mixed
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/compose-demo mixed
    --bin-dir ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --out ${CMAKE_BINARY_DIR}/compose-demo-mixed
    --project teleop-ctest-mixed --subnet 172.28.10 --duration 8)
set_tests_properties(compose_demo_mixed PROPERTIES
  SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 2400 DEPENDS compose_demo LABELS "compose;docker")

# What scripts/compose-demo judges a run by (scripts/compose_results.py: the comparison with
# teleop sim, the real-time report, the side-by-side table), on JSON files the test writes.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME compose_results
  COMMAND ${Python3_EXECUTABLE} ${TELEOP_TESTS_DIR}/scripts/test_compose_results.py)
set_tests_properties(compose_results PROPERTIES TIMEOUT 60 LABELS "compose")

# The Debian mirror the base image is made from (scripts/docker-lib.sh, debian_mirror and
# bootstrap_mirror) on the apt source layouts of tests/data/apt/ (deb822 only as in the
# official Debian 12 image, one-line .list only, both, neither, none), with mawk (Debian's
# awk) and every other awk installed. No Docker needed.
add_test(NAME debian_mirror COMMAND ${TELEOP_TESTS_DIR}/scripts/test_debian_mirror.sh)
set_tests_properties(debian_mirror PROPERTIES TIMEOUT 60 LABELS "compose")
