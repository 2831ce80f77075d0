// scripts/ab_compare's host: loads two builds of src/tools/ab/ab_probe.cpp (each linked to its
// own runtime library) into one process, each in its own link-map namespace (dlmopen), and
// times them in alternating rounds on the same frames. Per part it prints the medians and the
// median and interquartile range of the per-round ratios B / A: a drift of the machine's speed
// during the run weighs on both alike. Usage: ab_host PROBE_A PROBE_B [ROUNDS]
#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv)
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: ab_host PROBE_A.so PROBE_B.so [ROUNDS]\n");
    return 2;
  }
  const int rounds = argc > 3 ? std::max(4, std::atoi(argv[3])) : 30;
  double (*run[2])(int) = { nullptr, nullptr };
  int parts = 0;
  const char* (*name)(int) = nullptr;
  for (int v = 0; v < 2; ++v)
  {
    void* h = dlmopen(LM_ID_NEWLM, argv[1 + v], RTLD_NOW | RTLD_LOCAL);
    if (!h)
    {
      std::fprintf(stderr, "ab_host: %s\n", dlerror());
      return 1;
    }
    reinterpret_cast<void (*)()>(dlsym(h, "ab_setup"))();
    run[v] = reinterpret_cast<double (*)(int)>(dlsym(h, "ab_run"));
    parts = reinterpret_cast<int (*)()>(dlsym(h, "ab_parts"))();
    name = reinterpret_cast<const char* (*)(int)>(dlsym(h, "ab_name"));
  }
  std::printf("%d alternating rounds; ms per frame, median of A and B; ratio B / A, median [interquartile range]\n",
              rounds);
  for (int w = 0; w < parts; ++w)
  {
    run[0](w);  // untimed warm-up of both
    run[1](w);
    std::vector<double> t[2], ratio;
    for (int r = 0; r < rounds; ++r)
    {
      const double a = run[0](w), b = run[1](w);
      t[0].push_back(a);
      t[1].push_back(b);
      ratio.push_back(b / a);
    }
    for (auto* v : { &t[0], &t[1], &ratio })
      std::sort(v->begin(), v->end());
    std::printf("%-14s A %.4f  B %.4f  B/A %.3f [%.3f, %.3f]\n", name(w), t[0][rounds / 2], t[1][rounds / 2],
                ratio[rounds / 2], ratio[rounds / 4], ratio[(3 * rounds) / 4]);
  }
  return 0;
}
