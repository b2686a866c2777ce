// LD_PRELOAD probe for test_pki (issue 22, "Private keys are briefly world-readable"): every
// file and directory a program creates, with its mode at the moment it exists (fstat on the
// descriptor open() or fopen() just returned, stat right after mkdir()), before the program can
// chmod it. Appends "<octal mode> <path>" lines to $TELEOP_CREATE_PROBE_LOG. A mode that is
// right only after a later chmod shows up here as the mode another user could open it with.
#undef _FORTIFY_SOURCE  // its inline open() wrappers would clash with the ones defined here
#include <dlfcn.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

// The next definition of `name` (libc's), looked up once per wrapper.
template <typename F>
static F real_fn(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_NEXT, name));
}

extern "C" {

using open_fn = int (*)(const char*, int, ...);
using openat_fn = int (*)(int, const char*, int, ...);

static void note(const char* path, mode_t mode) {
  const char* log = getenv("TELEOP_CREATE_PROBE_LOG");
  if (log == nullptr || path == nullptr) return;
  static const open_fn real_open = reinterpret_cast<open_fn>(dlsym(RTLD_NEXT, "open"));
  const int fd = real_open(log, O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) return;
  char line[4200];
  const int n = snprintf(line, sizeof line, "%04o %s\n", static_cast<unsigned>(mode & 07777), path);
  if (n > 0 && static_cast<size_t>(n) < sizeof line) (void)!write(fd, line, static_cast<size_t>(n));
  close(fd);
}

static void note_fd(const char* path, int fd) {
  struct stat st;
  if (fd >= 0 && fstat(fd, &st) == 0) note(path, st.st_mode);
}

// The mode argument of an open(2)-like call, there only with O_CREAT or O_TMPFILE.
#define CREATION_MODE(flags, mode)               \
  mode_t mode = 0;                               \
  if ((flags) & (O_CREAT | __O_TMPFILE)) {       \
    va_list ap;                                  \
    va_start(ap, flags);                         \
    mode = static_cast<mode_t>(va_arg(ap, int)); \
    va_end(ap);                                  \
  }

// What every open-like wrapper does with the descriptor the real call returned.
static int created(const char* path, int flags, int fd) {
  if (flags & O_CREAT) note_fd(path, fd);
  return fd;
}

int open(const char* path, int flags, ...) {
  static const open_fn real = real_fn<open_fn>("open");
  CREATION_MODE(flags, mode);
  return created(path, flags, real(path, flags, mode));
}
int open64(const char* path, int flags, ...) {
  static const open_fn real = real_fn<open_fn>("open64");
  CREATION_MODE(flags, mode);
  return created(path, flags, real(path, flags, mode));
}
int openat(int dir, const char* path, int flags, ...) {
  static const openat_fn real = real_fn<openat_fn>("openat");
  CREATION_MODE(flags, mode);
  return created(path, flags, real(dir, path, flags, mode));
}
int openat64(int dir, const char* path, int flags, ...) {
  static const openat_fn real = real_fn<openat_fn>("openat64");
  CREATION_MODE(flags, mode);
  return created(path, flags, real(dir, path, flags, mode));
}

static FILE* fopen_like(const char* sym, const char* path, const char* how) {
  const auto real = real_fn<FILE* (*)(const char*, const char*)>(sym);
  FILE* f = real(path, how);
  if (f != nullptr && strpbrk(how, "wa+") != nullptr) note_fd(path, fileno(f));
  return f;
}
FILE* fopen(const char* path, const char* how) { return fopen_like("fopen", path, how); }
FILE* fopen64(const char* path, const char* how) { return fopen_like("fopen64", path, how); }

int mkdir(const char* path, mode_t mode) {
  static const auto real = real_fn<int (*)(const char*, mode_t)>("mkdir");
  const int r = real(path, mode);
  struct stat st;
  if (r == 0 && stat(path, &st) == 0) note(path, st.st_mode);
  return r;
}

}  // extern "C"
