// Runs a command-line program of the package the way a user would (a shell command line,
// stdin from a string) and keeps its exit status, stdout and stderr: the tools' tests.
#ifndef CDPR_PRINTER_TEST_PROGRAM_RUN_H
#define CDPR_PRINTER_TEST_PROGRAM_RUN_H

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace cdpr_printer
{
namespace test
{
struct ProgramRun
{
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `command_line` through the shell with `input` on stdin; files named after `tag` and the pid.
inline ProgramRun runCommand(const std::string& command_line, const std::string& input = "",
                             const std::string& tag = "cdpr_program")
{
  const std::string base = "/tmp/" + tag + "_" + std::to_string(::getpid());
  {
    std::ofstream in(base + ".in", std::ios::binary);
    in << input;
  }
  const std::string command =
      command_line + " < " + base + ".in > " + base + ".out 2> " + base + ".err";
  ProgramRun r;
  const int raw = std::system(command.c_str());
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  for (const char* ext : {".in", ".out", ".err"})
  {
    std::remove((base + ext).c_str());
  }
  return r;
}
}  // namespace test
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TEST_PROGRAM_RUN_H
