#include "nn/arena_plan.h"

#include <algorithm>
#include <numeric>

namespace sparseface::nn {
namespace {

std::size_t aligned(std::size_t n) { return (n + kArenaAlignment - 1) / kArenaAlignment * kArenaAlignment; }

}  // namespace

ArenaPlan plan_arena(const Model& model, std::span<const std::size_t> tensor_bytes, bool share,
                     std::span<const std::size_t> written_at) {
  const std::size_t n = model.tensors.size();
  // Lifetimes in layer steps: the input is written before layer 0 ("step 0"
  // as well, since layer 0 reads it while writing its own output).
  std::vector<std::size_t> first(n, 0), last(n, 0);
  for (std::size_t i = 0; i < model.layers.size(); ++i) {
    const Layer& layer = model.layers[i];
    first[layer.output] = i;
    last[layer.output] = std::max(last[layer.output], i);
    for (std::uint32_t t : layer.inputs) last[t] = std::max(last[t], i);
  }
  for (std::uint32_t t : model.outputs) last[t] = model.layers.size();
  for (std::size_t t = 0; t < written_at.size() && t < n; ++t) first[t] = std::min(first[t], written_at[t]);

  ArenaPlan plan;
  plan.offsets.assign(n, 0);
  if (!share) {
    for (std::size_t t = 0; t < n; ++t) {
      plan.offsets[t] = plan.bytes;
      plan.bytes += aligned(tensor_bytes[t]);
    }
    return plan;
  }
  // Greedy by size, largest first: each tensor takes the lowest offset that
  // clears every already placed tensor whose life overlaps its own.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return tensor_bytes[a] > tensor_bytes[b]; });
  std::vector<std::size_t> placed;
  for (std::size_t t : order) {
    std::vector<std::pair<std::size_t, std::size_t>> busy;  // [begin, end) of overlapping placed tensors
    for (std::size_t p : placed)
      if (first[p] <= last[t] && first[t] <= last[p])
        busy.emplace_back(plan.offsets[p], plan.offsets[p] + aligned(tensor_bytes[p]));
    std::sort(busy.begin(), busy.end());
    std::size_t at = 0;
    const std::size_t need = aligned(tensor_bytes[t]);
    for (const auto& [begin, end] : busy) {
      if (at + need <= begin) break;
      at = std::max(at, end);
    }
    plan.offsets[t] = at;
    plan.bytes = std::max(plan.bytes, at + need);
    placed.push_back(t);
  }
  return plan;
}

}  // namespace sparseface::nn
