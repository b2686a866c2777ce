# cmake -DFILES="a.txt|b.txt" -P check_no_dds.cmake: each file is one target's link closure
# (tests/link_closure.cmake), one entry a line, the target first. Fails naming the first
# entry that is a DDS, DDS Security or TLS library or a layer that links one.
string(REPLACE "|" ";" files "${FILES}")
set(forbidden "teleop_transport|teleop_security|teleop_runtime|CycloneDDS|ddsc|fastrtps|fastcdr|fastdds|OpenSSL|libssl|libcrypto")
set(count 0)
foreach(file IN LISTS files)
  file(STRINGS ${file} entries)
  list(GET entries 0 target)
  list(LENGTH entries n)
  foreach(entry IN LISTS entries)
    if(entry MATCHES "${forbidden}")
      message(FATAL_ERROR "${target} links ${entry} (its link closure, ${n} entries: ${file})")
    endif()
  endforeach()
  math(EXPR count "${count} + 1")
endforeach()
message("no DDS in ${count} link closure(s)")
