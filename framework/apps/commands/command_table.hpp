// command_table.hpp — the table of `teflow`'s subcommands, in the order `teflow --help` lists
// them (with the one-line description each gives CLI11 in its AddTo). Each entry X(Name) is the
// file commands/<name>_command.cpp, which defines `std::unique_ptr<Command> Make<Name>Command()`.
// Adding a subcommand is that file and one line here: command.hpp declares every factory from
// this table, teflow_main.cpp makes them from it, and CMake compiles every *_command.cpp.
#pragma once

#define TEFLOW_COMMANDS(X) \
  X(Plugins)               \
  X(Config)                \
  X(Version)               \
  X(Synth)                 \
  X(Stats)                 \
  X(Viz)                   \
  X(Eval)                  \
  X(Label)                 \
  X(Supervise)             \
  X(Predict)               \
  X(Targets)               \
  X(Seeds)                 \
  X(View)
