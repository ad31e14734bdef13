#include "pipeline/nn_inference_network.h"

#include "nn/int8_network.h"
#include "nn/network.h"

namespace sparseface {
namespace {

template <typename Executor>
class ExecutorInferenceNetwork final : public InferenceNetwork {
 public:
  explicit ExecutorInferenceNetwork(Executor executor) : executor_(std::move(executor)) {}
  Result<std::span<const float>> run(std::span<const float> input) override { return executor_.run(input); }
  std::size_t input_size() const override { return executor_.input_shape().elements(); }
  std::size_t output_size() const override {
    return executor_.output_count() == 0 ? 0 : executor_.output_shape(0).elements();
  }

 private:
  Executor executor_;
};

template <typename Executor>
Result<std::unique_ptr<InferenceNetwork>> wrap(Result<Executor> executor) {
  if (!executor) return executor.error();
  return std::unique_ptr<InferenceNetwork>(new ExecutorInferenceNetwork<Executor>(std::move(executor).value()));
}

}  // namespace

Result<std::unique_ptr<InferenceNetwork>> open_inference_network(const std::filesystem::path& model,
                                                                 NetworkPrecision precision) {
  if (precision == NetworkPrecision::kInt8) return wrap(nn::Int8Network::open(model));
  if (precision == NetworkPrecision::kInt8SevenBit)
    return wrap(nn::Int8Network::open(model, nn::NetworkOptions{.weight_bits = 7}));
  if (precision == NetworkPrecision::kInt8SevenBitActivations)
    return wrap(nn::Int8Network::open(model, nn::NetworkOptions{.weight_bits = 7, .activation_bits = 7}));
  return wrap(nn::Network::open(model));
}

}  // namespace sparseface
