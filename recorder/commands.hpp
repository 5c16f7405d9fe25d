// The recorder's three commands, as functions the `firl` command dispatches to (argv shifted so
// that argv[0] names the subcommand, e.g. "firl record"). Each parses its own options (CLI11),
// prints errors to stderr and returns the process exit code: 0 success, 1 failure (or, for
// rederive, divergence), 2 bad command line or configuration.
#pragma once

namespace firl::recorder {

// firl record --out FILE.mcap [--topics T ...] [--domain D] [--duration S] [--config F]
//             [--compression zstd|lz4|none] [--chunk-bytes B] [--chunk-seconds S]
// Subscribes to the swarm's topics (perceptions in every agent partition) and writes MCAP until
// SIGINT/SIGTERM or the duration; prints per-topic counts of recorded and lost samples, which it
// also stores in the file's `firl` metadata record.
int record_main(int argc, char** argv);

// firl replay FILE.mcap [--rate R] [--loop] [--topics T ...] [--start S] [--domain D] [--config F]
//             [--wait-readers N] [--wait-timeout S]
// Republishes the recorded messages with their original timing scaled by the rate (perceptions
// in their agent's partition), with progress on the terminal.
int replay_main(int argc, char** argv);

// firl rederive FILE.mcap --agent N [--config F] [--agent-policy P]
// Feeds the recorded perceptions and exports of agent N into the agent library and compares its
// exports and decisions with the recorded ones, round by round. Exit code 1 on any divergence.
int rederive_main(int argc, char** argv);

}  // namespace firl::recorder
