// The geoflow program's subcommands. Each *_command.cpp adds one subcommand to the CLI11 app;
// its callback throws geoflow::Error on bad input, which main() reports with exit code 1.
#pragma once

#include <CLI/CLI.hpp>

namespace geoflow::app {

void add_eval_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_vocab_command(CLI::App& app);
// `geoflow vocab recall` (vocab_recall_command.cpp), added by add_vocab_command.
void add_vocab_recall_command(CLI::App* vocab);
void add_run_command(CLI::App& app);
void add_localize_command(CLI::App& app);

// A whole non-negative integer that fits in a long long (CLI11 alone accepts
// "99999999999999999999"): what --max-frames takes.
CLI::Validator frame_count_validator();

}  // namespace geoflow::app
