// The recognition stage (DESIGN.md): a fused burst in, its 512-d embedding
// and an accept/reject decision against the enrolled templates out.
//
//   cloud -> canonical alignment -> depth map (canonical_map.h)
//         -> FRNet (int8 on the project's runtime) -> unit embedding
//         -> cosine against every template -> best score >= threshold?
//
// Realtime: every buffer is sized at create(); embed() and decide()
// allocate nothing. Templates are compared in constant time: every template
// is scored with the same fixed loop and the best is picked without a
// data-dependent branch, so the time of a decision says nothing about which
// template (or whether any) matched.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "common/result.h"
#include "pipeline/canonical_map.h"
#include "pipeline/inference_network.h"

namespace sparseface {

inline constexpr std::size_t kEmbeddingSize = 512;

struct Embedding {
  std::array<float, kEmbeddingSize> values{};  // unit length
};

struct FaceRecognizerOptions {
  FaceAlignmentOptions alignment{};
  RecognitionMapOptions map{};
  // Accept when the best cosine reaches this (chosen on validation seeds by
  // `sparseface eval unlock`; the model card gives the shipped value).
  float threshold = 0.5f;
};

enum class EmbedVerdict : std::uint8_t {
  kEmbedded,  // `embedding` holds the face's embedding
  kPoorFit,   // the cloud did not fit the canonical face (not a face, or mostly hidden)
};
const char* to_string(EmbedVerdict verdict);

struct EmbedResult {
  EmbedVerdict verdict = EmbedVerdict::kPoorFit;
  CanonicalMap map;
};

struct Decision {
  bool accept = false;
  float best_score = -1.0f;  // the best cosine over the templates (-1 with none)
  std::uint32_t best_template = 0;
};

class FaceRecognizer {
 public:
  // `frnet`: one plane of options.map.size^2 floats in, kEmbeddingSize out.
  static Result<FaceRecognizer> create(std::unique_ptr<InferenceNetwork> frnet,
                                       std::span<const Eigen::Vector3f> canonical_face,
                                       FaceRecognizerOptions options = {});

  // Errors: an empty cloud, a network failure. A poor fit is a verdict.
  Result<EmbedResult> embed(std::span<const Eigen::Vector3f> cloud, Embedding& out);
  // The network alone, on a prepared input plane (tests and evaluation).
  Status embed_map(std::span<const float> map, Embedding& out);

  // The network's output scaled to unit length: the network ends in an L2
  // normalisation, but int8 rounding leaves the norm a little off 1.
  static void to_unit(std::span<const float> output, Embedding& out);
  // Cosine of two unit embeddings.
  static float similarity(const Embedding& a, const Embedding& b);
  // Scores every template (constant time in their values).
  Decision decide(const Embedding& probe, std::span<const Embedding> templates) const;

  std::span<const float> last_map() const { return map_; }
  const FaceRecognizerOptions& options() const { return options_; }

 private:
  FaceRecognizer(std::unique_ptr<InferenceNetwork> frnet, FaceAligner aligner, RecognitionMapper mapper,
                 FaceRecognizerOptions options);

  std::unique_ptr<InferenceNetwork> frnet_;
  FaceAligner aligner_;
  RecognitionMapper mapper_;
  FaceRecognizerOptions options_;
  std::vector<float> map_;
};

}  // namespace sparseface
