#include "config_fuzz.hpp"

#include <cxxabi.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <typeinfo>
#include <vector>

#include "app/config.hpp"
#include "study/evaluation.hpp"
#include "core/error.hpp"

namespace liftopt::fuzz {
namespace {

std::string type_name(const std::type_info& t) {
  int status = 0;
  std::unique_ptr<char, void (*)(void*)> name(abi::__cxa_demangle(t.name(), nullptr, nullptr, &status), std::free);
  return status == 0 && name ? name.get() : t.name();
}

}  // namespace

Outcome fuzz_config(std::string_view text, const std::string& scratch_dir) {
  const std::string path = (std::filesystem::path(scratch_dir) / ("input_" + std::to_string(::getpid()) + ".toml")).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
  }
  std::vector<std::string> overrides;
  std::istringstream lines{std::string(text)};
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("#set ", 0) == 0) overrides.push_back(line.substr(5));
  Outcome o;
  try {
    const study::MillSpec c = app::load_config(path, overrides);
    (void)study::layout_problems(c);
  } catch (const core::InputError& e) {
    o.kind = Outcome::Kind::input_error;
    o.message = e.problems().empty() ? e.what() : e.problems().front();
  } catch (const std::exception& e) {
    o.kind = Outcome::Kind::finding;
    o.message = type_name(typeid(e)) + ": " + e.what();
  } catch (...) {
    o.kind = Outcome::Kind::finding;
    o.message = "an exception that is not a std::exception";
  }
  std::filesystem::remove(path);
  return o;
}

}  // namespace liftopt::fuzz
