// Test helpers of the DDS link: a random domain id (runs side by side do not meet) and the
// local addresses of a process's sockets (from /proc/<pid>/fd to /proc/net/{udp,udp6,tcp,tcp6}).
#pragma once

#include <dirent.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

namespace hfr_egomotion
{
namespace test
{
/// A domain in [100, 199], drawn from the clock and the process id.
inline int randomDomainId()
{
  std::mt19937 g(static_cast<unsigned>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
                 static_cast<unsigned>(getpid()));
  return 100 + static_cast<int>(g() % 100);
}

struct SocketReport
{
  int loopback = 0;    ///< sockets bound to 127.0.0.1 (or ::1)
  int other = 0;       ///< sockets bound to anything else, 0.0.0.0 and :: included
  std::string others;  ///< their "proto address" list
};

/// Every UDP and TCP socket of process `pid` with its local address.
inline SocketReport socketsOf(int pid)
{
  std::map<std::string, bool> inodes;  // socket inodes of the process
  const std::string fd_dir = "/proc/" + std::to_string(pid) + "/fd";
  if (DIR* d = opendir(fd_dir.c_str()))
  {
    while (dirent* e = readdir(d))
    {
      char buf[256];
      const std::string path = fd_dir + "/" + e->d_name;
      const ssize_t n = readlink(path.c_str(), buf, sizeof(buf) - 1);
      if (n <= 0)
        continue;
      const std::string link(buf, static_cast<size_t>(n));
      if (link.rfind("socket:[", 0) == 0)
        inodes[link.substr(8, link.size() - 9)] = true;
    }
    closedir(d);
  }
  SocketReport r;
  for (const char* proto : { "udp", "udp6", "tcp", "tcp6" })
  {
    std::ifstream f(std::string("/proc/") + std::to_string(pid) + "/net/" + proto);
    std::string line;
    std::getline(f, line);  // header
    while (std::getline(f, line))
    {
      std::istringstream s(line);
      std::string sl, local, remote, st, queues, tr, retr, uid, timeout, inode;
      s >> sl >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode;
      if (!inodes.count(inode))
        continue;
      const std::string addr = local.substr(0, local.find(':'));
      const bool loop = addr == "0100007F" || addr == "00000000000000000000000001000000";
      (loop ? r.loopback : r.other) += 1;
      if (!loop)
        r.others += std::string(proto) + " " + local + "; ";
    }
  }
  return r;
}
}  // namespace test
}  // namespace hfr_egomotion
