#include "eval/bench_nn_layers.h"

#include <chrono>
#include <cstdio>

#include "eval/bench_timing.h"

namespace sparseface::eval {
namespace {

template <typename Run>
double wall_us(Run&& run) {
  const auto t0 = std::chrono::steady_clock::now();
  run();
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// Built by appending: g++ 12 warns falsely (-Wrestrict) on "literal" + std::string chains.
std::string describe(const nn::Model& m, std::size_t i) {
  const nn::Layer& l = m.layers[i];
  const nn::TensorShape& in = m.tensors[l.inputs[0]];
  const nn::TensorShape& out = m.tensors[l.output];
  std::string s = std::to_string(i);
  s.append(" ").append(nn::to_string(l.kind));
  if (l.kind == nn::LayerKind::kConv2d || l.kind == nn::LayerKind::kMaxPool)
    s.append(" ")
        .append(std::to_string(l.window.kernel_h))
        .append("x")
        .append(std::to_string(l.window.kernel_w))
        .append("/")
        .append(std::to_string(l.window.stride_h));
  if (l.relu) s.append("+relu");
  s.append(" ").append(std::to_string(in.c)).append("->").append(std::to_string(out.c));
  s.append(" ").append(std::to_string(out.h)).append("x").append(std::to_string(out.w));
  return s;
}

double layer_mmac(const nn::Model& m, std::size_t i) {
  const nn::Layer& l = m.layers[i];
  if (l.kind != nn::LayerKind::kConv2d && l.kind != nn::LayerKind::kFullyConnected) return 0.0;
  const nn::TensorShape& out = m.tensors[l.output];
  return static_cast<double>(std::uint64_t{out.h} * out.w * l.weight_count) / 1e6;
}

}  // namespace

std::vector<LayerTime> time_layers(const nn::Model& model, nn::Int8Network& ours, std::span<const float> input,
                                   const StepExecutor& other, int repeats) {
  const std::size_t layers = model.layers.size(), steps = other.step_layers.size();
  std::vector<std::vector<double>> ours_us(layers), other_us(steps);
  std::vector<double> io_us;  // per round: a whole run minus its layers run alone
  // The first round warms up and is not kept.
  for (int r = 0; r <= repeats; ++r) {
    const double whole = wall_us([&] { (void)ours.run(input); });
    std::vector<double> mine(layers), theirs(steps);
    for (std::size_t i = 0; i < layers; ++i) mine[i] = wall_us([&] { ours.run_layer(i); });
    other.run();  // loads the input for the steps
    for (std::size_t s = 0; s < steps; ++s) theirs[s] = wall_us([&] { other.run_step(s); });
    if (r == 0) continue;
    double layers_us = 0.0;
    for (std::size_t i = 0; i < layers; ++i) {
      ours_us[i].push_back(mine[i]);
      layers_us += mine[i];
    }
    io_us.push_back(whole - layers_us);
    for (std::size_t s = 0; s < steps; ++s) other_us[s].push_back(theirs[s]);
  }
  std::vector<LayerTime> rows;
  for (std::size_t i = 0; i < layers; ++i)
    rows.push_back({describe(model, i), layer_mmac(model, i), median(ours_us[i]), 0.0, ""});
  // Our input quantisation and output dequantisation happen inside run()
  // only: the median over rounds of the whole run minus that round's layers.
  LayerTime io{"input+output", 0.0, median(io_us), 0.0, ""};
  for (std::size_t s = 0; s < steps; ++s) {
    const std::vector<std::size_t>& covers = other.step_layers[s];
    LayerTime& row = covers.empty() ? io : rows[covers[0]];
    row.other_us += median(other_us[s]);
    if (!row.other.empty()) row.other.append(" + ");
    row.other.append(other.step_names[s]);
    for (std::size_t k = 1; k < covers.size(); ++k)
      rows[covers[k]].other = std::string("fused into layer ").append(std::to_string(covers[0]));
  }
  rows.push_back(io);
  return rows;
}

std::string format_layer_times(const std::string& network, const std::vector<LayerTime>& rows) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "\n%s, per layer (median wall us; the other: oneDNN)\n", network.c_str());
  out += line;
  std::snprintf(line, sizeof line, "%-38s %8s %9s %7s %9s %7s %6s  %s\n", "layer", "MMAC", "ours us", "GMAC/s",
                "other us", "GMAC/s", "ratio", "other's primitives");
  out += line;
  double ours = 0, other = 0, mmac = 0;
  for (const LayerTime& r : rows) {
    const auto rate = [&](double us) { return r.mmac > 0 && us > 0 ? r.mmac / us * 1e3 : 0.0; };
    // Our input+output is a difference of whole runs and layers: below the
    // run-to-run noise (slow paths) it comes out negative, shown as "-".
    char ours_us[32] = "-";
    if (r.ours_us >= 0) std::snprintf(ours_us, sizeof ours_us, "%.1f", r.ours_us);
    std::snprintf(line, sizeof line, "%-38s %8.2f %9s %7.1f %9.1f %7.1f %6.2f  %s\n", r.what.c_str(), r.mmac, ours_us,
                  rate(r.ours_us), r.other_us, rate(r.other_us),
                  r.other_us > 0 && r.ours_us >= 0 ? r.ours_us / r.other_us : 0.0, r.other.c_str());
    out += line;
    ours += r.ours_us;
    other += r.other_us;
    mmac += r.mmac;
  }
  std::snprintf(line, sizeof line, "%-38s %8.2f %9.1f %7.1f %9.1f %7.1f %6.2f\n", "total", mmac, ours,
                mmac / ours * 1e3, other, mmac / other * 1e3, ours / other);
  out += line;
  return out;
}

nlohmann::json layer_times_json(const std::string& network, const std::string& ours_isa,
                                const std::vector<LayerTime>& rows) {
  nlohmann::json layers = nlohmann::json::array();
  double ours = 0, other = 0, mmac = 0;
  for (const LayerTime& r : rows) {
    layers.push_back({{"layer", r.what},
                      {"mmac", r.mmac},
                      {"ours_us", r.ours_us >= 0 ? nlohmann::json(r.ours_us) : nlohmann::json(nullptr)},
                      {"other_us", r.other_us},
                      {"other", r.other}});
    ours += r.ours_us;
    other += r.other_us;
    mmac += r.mmac;
  }
  return {{"network", network}, {"ours_isa", ours_isa},
          {"other", "onednn"},  {"statistic", "median wall us per layer, timed alone in the order of a whole run"},
          {"layers", layers},   {"total", {{"mmac", mmac}, {"ours_us", ours}, {"other_us", other}}}};
}

}  // namespace sparseface::eval
