// The command line of every Vagus program (vagusd, vagus-render, vagus-send), on CLI11: one
// way to write options, one --help layout, one --version, one error style.
//
//   CLI::App app{"what the program does", "vagusd"};
//   vagus::cli::configure(app);
//   app.add_option("--tick-rate", hz, "steps per second")
//       ->check(vagus::cli::finite_range(0, 1000));
//   std::string message;
//   switch (vagus::cli::parse(app, argc, argv, message)) { ... }
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace vagus::cli {

enum class Parsed { Run, Help, Version, Error };

// --help and -h, --version, defaults shown in the help, and "--name value" or "--name=value".
inline void configure(CLI::App& app, const std::string& version = VAGUS_VERSION) {
  app.set_help_flag("-h,--help", "print this help and exit");
  app.set_version_flag("--version", app.get_name() + " " + version, "print the version and exit");
  app.option_defaults()->always_capture_default();
  // A flag takes no value: --virtual-time=1 is an error, not a silent setting.
  app.option_defaults()->disable_flag_override();
  app.get_formatter()->column_width(32);
}

// A number as the help and the errors write it.
inline std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A number in [lo, hi]; NaN and infinities are refused (CLI::Range lets NaN through).
inline CLI::Validator finite_range(double lo, double hi) {
  const std::string range = "[" + number_text(lo) + ", " + number_text(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi)
          return "expected a number in " + range + ", got '" + s + "'";
        return {};
      },
      "in " + range);
}

// A value that must not be empty ("--character ''" is a mistake, not a setting).
inline const CLI::Validator kNonEmpty(
    [](std::string& s) -> std::string { return s.empty() ? "needs a non-empty value" : ""; }, "");

// An option given again and again, one value each time ("--clips a --clips b"), collecting
// them all; a value after it that is not its own stays a positional argument.
//   vagus::cli::repeatable(app.add_option("--clips", dirs, "..."))->type_name("DIR");
inline CLI::Option* repeatable(CLI::Option* option) {
  return option->expected(1)->allow_extra_args(false)->take_all()->default_str("");
}

// Parses; `message` gets the help, the version line or the error (with a pointer to --help).
inline Parsed parse(CLI::App& app, int argc, const char* const* argv, std::string& message) {
  try {
    app.parse(argc, argv);
    return Parsed::Run;
  } catch (const CLI::CallForHelp&) {
    message = app.help();
    return Parsed::Help;
  } catch (const CLI::CallForAllHelp&) {
    message = app.help("", CLI::AppFormatMode::All);
    return Parsed::Help;
  } catch (const CLI::CallForVersion& e) {
    message = std::string(e.what()) + "\n";
    return Parsed::Version;
  } catch (const CLI::ParseError& e) {
    message = std::string(e.what()) + " (see --help)";
    return Parsed::Error;
  }
}

}  // namespace vagus::cli
