// The viewer's commands, as functions the `firl` command dispatches to (argv shifted so that
// argv[0] names the subcommand, e.g. "firl view"). Each parses its own options (CLI11), prints
// errors to stderr and returns the process exit code: 0 success, 1 failure, 2 bad command line
// or configuration.
#pragma once

namespace firl::viewer {

// firl view [--domain D] [--port P] [--bind ADDR] [--config F] [--scenario F ...] [--seed S]
//           [--port-file F]
// Serves one self-contained page on http://ADDR:P/ (ADDR 127.0.0.1 by default) that draws the
// swarm live from its DDS topics (server-sent events on /events, one JSON frame on /state.json).
// --port 0 picks a free port; the chosen address is printed ("view: http://127.0.0.1:P/") and,
// with --port-file, written to that file. Runs until SIGINT/SIGTERM.
int view_main(int argc, char** argv);

// firl pictures RUN_DIR [--episode E] [--rounds 0,50,199] [--gif] [--png] [--out DIR]
//               [--config F] [--every K]
// Reads RUN_DIR/positions.csv (episode,round,id,x,y,zeta) and RUN_DIR/config.yaml (or --config)
// and writes RUN_DIR/pictures/episode_E_round_R.svg per chosen round (and .png with --png, via
// rsvg-convert), and with --gif an animation of the episode (gnuplot's gif terminal).
int pictures_main(int argc, char** argv);

}  // namespace firl::viewer
