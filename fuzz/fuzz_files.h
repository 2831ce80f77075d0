// Scratch files for the harnesses that fuzz file readers: one folder per process.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

inline std::string fuzzScratchDir()
{
  const char* base = std::getenv("TMPDIR");
  std::string dir = std::string(base && *base ? base : "/tmp") + "/hfr_fuzz_" + std::to_string(getpid());
  mkdir(dir.c_str(), 0700);
  return dir;
}

inline void writeFile(const std::string& path, const uint8_t* data, size_t size)
{
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f)
    std::abort();
  if (size)
    std::fwrite(data, 1, size, f);
  std::fclose(f);
}
