// A main for the fuzz targets in a build without libFuzzer (g++): runs the
// target once on every file named on the command line or found in a named
// directory, so the ordinary test suite replays the seed corpus and any
// finding saved as a regression input. Exit 0 when all ran (a broken
// invariant aborts).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

void run_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t runs = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path p(argv[i]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p))
        if (e.is_regular_file()) run_file(e.path()), ++runs;
    } else {
      run_file(p);
      ++runs;
    }
  }
  std::printf("%zu inputs ran, no invariant broken\n", runs);
  return runs > 0 ? 0 : 1;
}
