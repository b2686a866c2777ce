#include "teleop/util/file_input.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::util {

namespace {
std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}
std::string mib(std::size_t bytes) {
  return std::to_string(bytes >> 20) + " MiB";
}
}  // namespace

std::string read_regular_file(const std::string& path, const std::string& what,
                              std::size_t max_bytes) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) throw InputError(path + ": missing (no such " + what + ")");
    throw InputError(path + ": cannot open the " + what + " (" + std::strerror(errno) + ")");
  }
  if (!S_ISREG(st.st_mode))
    throw InputError(path + ": expected the " + what + " to be a regular file, it is " +
                     kind_of(st.st_mode));
  if (static_cast<unsigned long long>(st.st_size) > max_bytes)
    throw InputError(path + ": the " + what + " is larger than " + mib(max_bytes) + " (" +
                     std::to_string(st.st_size) + " bytes)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the " + what);
  // Chunks until the end, never more than one chunk past the limit: a file that grew
  // since stat() is refused as well.
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      throw InputError(path + ": the " + what + " is larger than " + mib(max_bytes));
  }
  if (in.bad()) throw InputError(path + ": read error in the " + what);
  return text;
}

}  // namespace teleop::util
