// firl-view: `firl-view view ...` and `firl-view pictures ...`, the viewer's commands as one
// executable (the tests run it; `firl view` and `firl pictures` dispatch to the same functions).
#include <cstdio>
#include <string>
#include <vector>

#include "viewer/commands.hpp"

int main(int argc, char** argv) {
  const std::string sub = argc >= 2 ? argv[1] : "";
  if (sub != "view" && sub != "pictures") {
    std::fprintf(stderr, "usage: firl-view view|pictures [options] (--help for each)\n");
    return 2;
  }
  std::string name = "firl " + sub;
  std::vector<char*> args = {name.data()};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  const int n = static_cast<int>(args.size());
  return sub == "view" ? firl::viewer::view_main(n, args.data()) : firl::viewer::pictures_main(n, args.data());
}
