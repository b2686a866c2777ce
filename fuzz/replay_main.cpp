// A main() for the fuzz targets where libFuzzer is not available (the g++ build): runs
// every file named on the command line, or found in a named folder, through
// LLVMFuzzerTestOneInput once. The ctests fuzz_*_corpus use it to keep the seed corpora
// (and every crash once found and added there) passing in the ordinary build.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
void run_file(const std::filesystem::path& p, int& runs) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  ++runs;
}
}  // namespace

int main(int argc, char** argv) {
  int runs = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path arg(argv[i]);
    if (std::filesystem::is_directory(arg)) {
      for (const auto& e : std::filesystem::directory_iterator(arg))
        if (e.is_regular_file()) run_file(e.path(), runs);
    } else {
      run_file(arg, runs);
    }
  }
  std::printf("%s: %d input(s) run, no finding\n", argv[0], runs);
  return runs > 0 ? 0 : 1;  // an empty corpus is a mistake, not a pass
}
