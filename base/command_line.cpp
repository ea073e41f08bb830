#include "base/command_line.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "base/parse.hpp"
#include "base/text_file.hpp"

namespace hips::base {
namespace {

/// "[lo, hi] unit" or "(lo, hi] unit": the interval a number option accepts, for the help.
std::string interval(const Range& r) {
  std::string s = (r.lo_open ? "(" : "[") + CLI::detail::to_string(r.lo) + ", " +
                  CLI::detail::to_string(r.hi) + "]";
  if (*r.unit) s += std::string(" ") + r.unit;
  return s;
}

/// Checks a number against its range with the project's messages (base/ranges.hpp).
CLI::Validator range_check(const Range& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        double v = 0.0;
        if (!parse_double(text, v)) return quote(text) + " is not a number";
        return range_error(range, v);
      },
      interval(range));
}

/// The first argument no option or positional took (empty when all were), as a reason.
std::string unexpected(const CLI::App& app) {
  const std::vector<std::string> rest = app.remaining();
  if (rest.empty()) return {};
  const std::string& a = rest.front();
  return (a.size() > 1 && a[0] == '-' ? "unknown option '" : "unexpected argument '") + a + "'";
}

}  // namespace

std::string input_path(const std::string& arg) { return arg == "-" ? "/dev/stdin" : arg; }

CommandLine::CommandLine(const std::string& command, const std::string& description)
    : prefix_("hips " + command), app_(description, prefix_) {
  app_.set_help_flag("-h,--help", "print this help and exit");
  app_.allow_extras();  // reported by parse(), before a missing option
  app_.get_formatter()->column_width(34);
}

CLI::Option* CommandLine::input(const std::string& name, std::string& path, const std::string& help,
                                bool stdin_ok) {
  return app_.add_option(name, path, help + (stdin_ok ? " (- for stdin)" : ""))
      ->required()
      ->type_name("FILE");
}

CLI::Option* CommandLine::output(const std::string& names, std::string& path,
                                 const std::string& help) {
  return app_.add_option(names, path, help + " (- or none: stdout)")->type_name("FILE");
}

CLI::Option* CommandLine::number(const std::string& names, double& value, const Range& range,
                                 const std::string& help) {
  return app_.add_option(names, value, help)->type_name("NUMBER")->check(range_check(range));
}

CLI::Option* CommandLine::number(const std::string& names, std::optional<double>& value,
                                 const Range& range, const std::string& help) {
  return app_.add_option(names, value, help)->type_name("NUMBER")->check(range_check(range));
}

std::optional<int> CommandLine::parse(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app_.help().c_str(), stdout);
    return finish_stdout(prefix_);
  } catch (const CLI::ParseError& e) {
    const std::string why = unexpected(app_);  // a mistyped option first, then what is missing
    return usage_error(why.empty() ? e.what() : why);
  }
  if (const std::string why = unexpected(app_); !why.empty()) return usage_error(why);
  return std::nullopt;
}

int CommandLine::usage_error(const std::string& why) const {
  std::fprintf(stderr, "%s: %s\nRun '%s --help' for the options.\n", prefix_.c_str(), why.c_str(),
               prefix_.c_str());
  return kExitUsage;
}

int CommandLine::input_error(const std::string& why) const {
  std::fprintf(stderr, "%s: %s\n", prefix_.c_str(), why.c_str());
  return kExitInput;
}

int finish_stdout(const std::string& prefix) {
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fprintf(stderr, "%s: writing to stdout failed\n", prefix.c_str());
    return kExitInput;
  }
  return kExitOk;
}

OutputFile::~OutputFile() {
  if (!f_ || f_ == stdout) return;
  std::fclose(f_);
  if (!kept_) remove_partial_output(path_);
}

bool OutputFile::open(const std::string& path, std::string* err) {
  if (path.empty() || path == "-") {
    f_ = stdout;
    return true;
  }
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) {
    *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  path_ = path;
  return true;
}

StdinCopy::~StdinCopy() {
  if (!path_.empty()) std::remove(path_.c_str());
}

std::string StdinCopy::path_for(const std::string& arg, std::string* err) {
  if (arg != "-") return arg;
  const char* dir = std::getenv("TMPDIR");
  std::string name = std::string(dir && *dir ? dir : "/tmp") + "/hips-stdin-XXXXXX";
  const int fd = mkstemp(name.data());
  if (fd < 0) {
    *err = name + ": cannot create a copy of stdin: " + std::strerror(errno);
    return {};
  }
  path_ = name;
  std::FILE* out = fdopen(fd, "wb");
  if (!out) {
    ::close(fd);
    *err = name + ": cannot write a copy of stdin: " + std::strerror(errno);
    return {};
  }
  char buf[1 << 16];
  bool ok = true;
  for (std::size_t n; ok && (n = std::fread(buf, 1, sizeof buf, stdin)) > 0;)
    ok = std::fwrite(buf, 1, n, out) == n;
  ok = ok && !std::ferror(stdin);
  if (std::fclose(out) != 0 || !ok) {
    *err = "copying stdin to " + name + " failed: " + std::strerror(errno);
    return {};
  }
  return path_;
}

}  // namespace hips::base
