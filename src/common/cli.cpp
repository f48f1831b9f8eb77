#include "planetary_perception/common/cli.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace planetary_perception {

namespace {

std::vector<std::string> splitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

bool parseDouble(const std::string& s, double& v) {
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used == s.size() && std::isfinite(v);
  } catch (const std::exception&) {
    return false;
  }
}

template <typename T>
std::string joined(const std::vector<T>& v) {
  std::ostringstream s;
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
  return s.str();
}

}  // namespace

CommandLine::CommandLine(std::string program, std::string description, std::string positional_usage)
    : program_(std::move(program)),
      description_(std::move(description)),
      positional_usage_(std::move(positional_usage)) {}

void CommandLine::option(const std::string& name, std::string& value, const std::string& help, bool required) {
  add({name, help, value, required, false, [&value](const std::string& s) {
         value = s;
         return true;
       }});
}

void CommandLine::option(const std::string& name, double& value, const std::string& help, bool required) {
  std::ostringstream d;
  d << value;
  add({name, help, d.str(), required, false, [&value](const std::string& s) { return parseDouble(s, value); }});
}

void CommandLine::option(const std::string& name, int& value, const std::string& help, bool required) {
  add({name, help, std::to_string(value), required, false, [&value](const std::string& s) {
         try {
           std::size_t used = 0;
           value = std::stoi(s, &used);
           return used == s.size();
         } catch (const std::exception&) {
           return false;
         }
       }});
}

void CommandLine::option(const std::string& name, std::vector<std::string>& value, const std::string& help) {
  add({name, help, joined(value), false, false, [&value](const std::string& s) {
         value = splitComma(s);
         return !value.empty();
       }});
}

void CommandLine::option(const std::string& name, std::vector<double>& value, const std::string& help) {
  add({name, help, joined(value), false, false, [&value](const std::string& s) {
         value.clear();
         for (const auto& item : splitComma(s)) {
           double v;
           if (!parseDouble(item, v)) return false;
           value.push_back(v);
         }
         return !value.empty();
       }});
}

void CommandLine::flag(const std::string& name, bool& value, const std::string& help) {
  add({name, help, "", false, true, [&value](const std::string&) {
         value = true;
         return true;
       }});
}

std::string CommandLine::usage() const {
  std::ostringstream s;
  s << "usage: " << program_ << " [options]" << (positional_usage_.empty() ? "" : " " + positional_usage_) << "\n\n"
    << description_ << "\n\noptions:\n";
  for (const Option& o : options_) {
    std::string left = "  --" + o.name + (o.is_flag ? "" : " VALUE");
    left.resize(std::max<std::size_t>(left.size() + 2, 28), ' ');
    s << left << o.help;
    if (o.required)
      s << " (required)";
    else if (!o.is_flag && !o.default_text.empty())
      s << " (default " << o.default_text << ")";
    s << "\n";
  }
  s << "  --help                    this text\n";
  return s.str();
}

bool CommandLine::given(const std::string& name) const {
  for (const Option& o : options_)
    if (o.name == name) return o.seen;
  return false;
}

int CommandLine::fail(const std::string& what, int code) const {
  std::fprintf(stderr, "%s: %s\n", program_.c_str(), what.c_str());
  return code;
}

int CommandLine::parse(int argc, char** argv) {
  auto error = [this](const std::string& what) {
    std::fprintf(stderr, "%s: %s\n\n%s", program_.c_str(), what.c_str(), usage().c_str());
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::printf("%s", usage().c_str());
      return 0;
    }
    if (arg.rfind("--", 0) != 0) {
      // A tool that takes none would drop it silently, e.g. a second file after a list option.
      if (positional_usage_.empty()) return error("unexpected argument '" + arg + "' (lists are comma-separated)");
      positional_.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    const auto eq = name.find('=');
    const bool inline_value = eq != std::string::npos;
    if (inline_value) value = name.substr(eq + 1), name = name.substr(0, eq);
    Option* o = nullptr;
    for (auto& candidate : options_)
      if (candidate.name == name) o = &candidate;
    if (!o) return error("unknown option --" + name);
    if (!o->is_flag && !inline_value) {
      if (i + 1 >= argc) return error("--" + name + " needs a value");
      value = argv[++i];
    }
    if (!o->set(value)) return error("--" + name + ": '" + value + "' is not a valid value");
    o->seen = true;
  }
  for (const auto& o : options_)
    if (o.required && !o.seen) return error("--" + o.name + " is required");
  return -1;
}

}  // namespace planetary_perception
