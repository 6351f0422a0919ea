// Corpus replay driver: runs every file of the given folders (or the given files) through the fuzz target's
// LLVMFuzzerTestOneInput, without libFuzzer, so the normal (gcc) build exercises the committed corpus in ctest.
// A failed invariant aborts, naming the file on stderr first. Prints the number of inputs and the slowest one.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {
char g_current[4096] = "";  // the input being run, named if it crashes
void onCrash(int sig) {
  const char* a = "replay: crashed on input ";
  ssize_t rc = write(2, a, std::strlen(a));
  rc = write(2, g_current, std::strlen(g_current));
  rc = write(2, "\n", 1);
  (void)rc;
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const fs::path p(argv[i]);
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(p, ec)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "replay: '%s' is neither a file nor a folder\n", argv[i]);
      return 2;
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "replay: no input files (usage: %s CORPUS_DIR_OR_FILES...)\n", argv[0]);
    return 2;
  }
  std::sort(files.begin(), files.end());
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, onCrash);
  double slowest = 0;
  std::string slowest_name;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::snprintf(g_current, sizeof g_current, "%s", f.string().c_str());
    const auto t0 = std::chrono::steady_clock::now();
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (s > slowest) {
      slowest = s;
      slowest_name = f.filename().string();
    }
  }
  std::printf("replay: %zu inputs ok, slowest %.1f ms (%s)\n", files.size(), slowest * 1e3, slowest_name.c_str());
  return 0;
}
