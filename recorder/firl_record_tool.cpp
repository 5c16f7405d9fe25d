// firl-record-tool: the recorder's commands as one executable, until `firl` dispatches to them:
//   firl-record-tool record|replay|rederive ARGS...
#include <cstdio>
#include <cstring>
#include <string>

#include "recorder/commands.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s record|replay|rederive [options]  (--help after the command for more)\n", argv[0]);
    return 2;
  }
  const std::string cmd = argv[1];
  std::string name = "firl " + cmd;
  argv[1] = name.data();  // argv shifted: argv[0] names the subcommand
  if (cmd == "record") return firl::recorder::record_main(argc - 1, argv + 1);
  if (cmd == "replay") return firl::recorder::replay_main(argc - 1, argv + 1);
  if (cmd == "rederive") return firl::recorder::rederive_main(argc - 1, argv + 1);
  std::fprintf(stderr, "%s: unknown command '%s' (record, replay or rederive)\n", argv[0], cmd.c_str());
  return 2;
}
