// A lab's own program on its target PC, without Python: seed 003's sliding-mode controller, as
// a scenario resolves it, in exoctl's real-time runner against a device speaking the protocol
// (docs/device-protocol.md), e.g. `exoctl device sim lexos-force-position`.
//
//   exoctl controller export lexos-force-position -o controller.toml
//   device_runner controller.toml udp://IP:PORT [--lockstep] [--priority P] [--cpu C]
//
// The file's [setup] is read field by field into exoctl::SlidingModeSetup by the C++ names
// (Boost.PFR, as the Python bindings bind them): an unknown or mistyped key is one line, exit 2.
// The controller comes from the same factory the Python side uses (controller_factories.hpp).
// It runs without the safety supervisor (exoctl run --device runs it): a demonstration, not a
// program to put beside a patient as it is. Prints one line of what it measured.
#include <toml++/toml.h>

#include <boost/pfr.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <exoctl/controller_factories.hpp>
#include <exoctl/device/runner.hpp>
#include <exoctl/device/udp.hpp>
#include <exoctl/models/robot_model.hpp>
#include <memory>
#include <regex>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace {

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <typename T>
struct is_std_vector : std::false_type {};
template <typename T>
struct is_std_vector<std::vector<T>> : std::true_type {};

double number(const toml::node& node, const std::string& where) {
  if (auto v = node.value<double>()) return *v;
  throw BadInput(where + ": expected a number");
}

template <typename T>
void read(const toml::node& node, T& out, const std::string& where);

// Every key of `table` into the field of `out` with its name.
template <typename Aggregate>
void read_fields(const toml::node& node, Aggregate& out, const std::string& where) {
  const toml::table* table = node.as_table();
  if (table == nullptr) throw BadInput(where + ": expected a table");
  for (const auto& [key, value] : *table) {
    bool found = false;
    boost::pfr::for_each_field_with_name(out, [&](std::string_view name, auto& field) {
      if (name == key.str()) {
        read(value, field, where + "." + std::string(key.str()));
        found = true;
      }
    });
    if (!found) throw BadInput(where + "." + std::string(key.str()) + ": no such field");
  }
}

template <typename T>
void read(const toml::node& node, T& out, const std::string& where) {
  if constexpr (std::is_same_v<T, bool>) {
    if (auto v = node.value_exact<bool>())
      out = *v;
    else
      throw BadInput(where + ": expected true or false");
  } else if constexpr (std::is_integral_v<T>) {
    if (auto v = node.value_exact<std::int64_t>())
      out = static_cast<T>(*v);
    else
      throw BadInput(where + ": expected an integer");
  } else if constexpr (std::is_floating_point_v<T>) {
    out = number(node, where);
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (auto v = node.value_exact<std::string>())
      out = *v;
    else
      throw BadInput(where + ": expected a string");
  } else if constexpr (is_std_vector<T>::value) {
    const toml::array* array = node.as_array();
    if (array == nullptr) throw BadInput(where + ": expected an array");
    out.resize(array->size());
    for (std::size_t i = 0; i < array->size(); ++i) {
      read((*array)[i], out[i], where + "[" + std::to_string(i) + "]");
    }
  } else if constexpr (std::is_base_of_v<Eigen::MatrixBase<T>, T>) {
    const toml::array* array = node.as_array();
    if (array == nullptr) throw BadInput(where + ": expected an array");
    if constexpr (T::ColsAtCompileTime == 1) {
      if constexpr (T::RowsAtCompileTime == Eigen::Dynamic) out.resize(array->size());
      if (static_cast<Eigen::Index>(array->size()) != out.size()) {
        throw BadInput(where + ": expected " + std::to_string(out.size()) + " numbers");
      }
      for (std::size_t i = 0; i < array->size(); ++i) {
        out[static_cast<Eigen::Index>(i)] = number((*array)[i], where);
      }
    } else {  // rows of numbers
      const auto rows = static_cast<Eigen::Index>(array->size());
      const toml::array* first = rows > 0 ? (*array)[0].as_array() : nullptr;
      const Eigen::Index cols = first ? static_cast<Eigen::Index>(first->size()) : 0;
      out.resize(rows, cols);
      for (Eigen::Index r = 0; r < rows; ++r) {
        const toml::array* row = (*array)[static_cast<std::size_t>(r)].as_array();
        if (row == nullptr || static_cast<Eigen::Index>(row->size()) != cols) {
          throw BadInput(where + ": expected rows of " + std::to_string(cols) + " numbers");
        }
        for (Eigen::Index c = 0; c < cols; ++c) {
          out(r, c) = number((*row)[static_cast<std::size_t>(c)], where);
        }
      }
    }
  } else {
    read_fields(node, out, where);
  }
}

template <typename T>
T required(const toml::table& table, const char* section, const char* key) {
  const toml::node* node = table[section][key].node();
  if (node == nullptr) throw BadInput(std::string(section) + "." + key + ": missing");
  T value{};
  read(*node, value, std::string(section) + "." + key);
  return value;
}

// Column `name` of the runner's log.
Eigen::VectorXd column(const exoctl::device::DeviceRunner& runner,
                       const exoctl::Controller& controller, const std::string& name) {
  for (const auto& channel : runner.channels(controller)) {
    if (channel.name == name) return runner.log().col(channel.offset);
  }
  throw std::runtime_error("no log channel " + name);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace exoctl::device;
  try {
    if (argc < 3) {
      throw BadInput("usage: " + std::string(argv[0]) +
                     " CONTROLLER.toml udp://IP:PORT [--lockstep] [--priority P] [--cpu C]");
    }
    RunnerParams params;
    for (int i = 3; i < argc; ++i) {
      const std::string option = argv[i];
      if (option == "--lockstep") {
        params.lockstep = true;
      } else if ((option == "--priority" || option == "--cpu") && i + 1 < argc) {
        (option == "--cpu" ? params.realtime.cpu : params.realtime.priority) = std::stoi(argv[++i]);
      } else {
        throw BadInput("unknown option " + option);
      }
    }
    std::smatch address;
    const std::string url = argv[2];
    if (!std::regex_match(url, address, std::regex(R"(udp://(\d+\.\d+\.\d+\.\d+):(\d+))"))) {
      throw BadInput("'" + url + "': expected udp://IPv4:PORT");
    }
    toml::table file;
    try {
      file = toml::parse_file(argv[1]);
    } catch (const toml::parse_error& e) {
      throw BadInput(std::string(argv[1]) + ": " + std::string(e.description()));
    }
    exoctl::SlidingModeSetup setup;
    if (!file["setup"]) throw BadInput("setup: missing");
    read_fields(*file["setup"].node(), setup, "setup");
    params.period = required<double>(file, "device", "period_s");
    params.realtime.lock_memory = false;
    Description expected = describe(
        required<std::string>(file, "device", "robot"), required<int>(file, "device", "joints"),
        required<int>(file, "device", "actuators"), required<int>(file, "device", "sensors"),
        static_cast<std::uint32_t>(std::llround(params.period * 1e9)));
    const auto settings = required<std::vector<std::int64_t>>(file, "device", "settings");
    if (settings.size() != expected.settings.size()) throw BadInput("device.settings: 3 hashes");
    for (std::size_t i = 0; i < settings.size(); ++i) {
      expected.settings[i] = static_cast<std::uint32_t>(settings[i]);
    }
    const auto cycles = required<std::size_t>(file, "device", "cycles");
    const auto settle_from = required<std::size_t>(file, "metrics", "settle_from_cycle");

    exoctl::SlidingModeController controller = exoctl::make_sliding_mode_controller(
        exoctl::models::load_robot_model(required<std::string>(file, "device", "mjcf")), setup);
    UdpLinkParams link;
    link.ip = address[1];
    link.port = static_cast<std::uint16_t>(std::stoi(address[2]));
    link.tolerance_cycles = link_tolerance_cycles(params);
    std::vector<std::unique_ptr<Link>> links;
    links.push_back(std::make_unique<UdpLink>(
        link, Shape{expected.joints, expected.actuators, expected.sensors}));
    DeviceRunner runner(std::move(links), expected, setup.actuated,
                        required<std::vector<std::string>>(file, "device", "sensor_names"), params);
    std::atomic<bool> stop{false};
    const RunnerResult result = runner.run(controller, cycles, stop);
    if (!result.realtime.warning.empty()) {
      std::fprintf(stderr, "warning: %s\n", result.realtime.warning.c_str());
    }
    // The scenario's force_rmse_n: lambda - lambda_d over the cycles after settling.
    const Eigen::VectorXd error = column(runner, controller, "controller/lambda") -
                                  column(runner, controller, "controller/lambda_desired");
    const auto settled =
        static_cast<Eigen::Index>(result.cycles) - static_cast<Eigen::Index>(settle_from);
    const double force_rms =
        settled > 0 ? std::sqrt(error.tail(settled).squaredNorm() / static_cast<double>(settled))
                    : NAN;
    std::printf(
        "cycles %zu force_rmse_n %.17g deadline_misses %.0f received %llu lost %llu "
        "link_lost %s lockstep %s\n",
        result.cycles, force_rms, column(runner, controller, "loop/deadline_miss").sum(),
        static_cast<unsigned long long>(runner.link().received),
        static_cast<unsigned long long>(runner.link().lost), result.link_lost ? "yes" : "no",
        params.lockstep ? "yes" : "no");
    return 0;
  } catch (const std::exception& e) {  // a bad file or option, a refusal, no device: one line
    std::fprintf(stderr, "device_runner: error: %s\n", e.what());
    return 2;
  }
}
