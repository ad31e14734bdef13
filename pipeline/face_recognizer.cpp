#include "pipeline/face_recognizer.h"

#include <cmath>
#include <string>

namespace sparseface {

const char* to_string(EmbedVerdict verdict) {
  switch (verdict) {
    case EmbedVerdict::kEmbedded: return "embedded";
    case EmbedVerdict::kPoorFit: return "poor fit to the canonical face";
  }
  return "?";
}

FaceRecognizer::FaceRecognizer(std::unique_ptr<InferenceNetwork> frnet, FaceAligner aligner, RecognitionMapper mapper,
                               FaceRecognizerOptions options)
    : frnet_(std::move(frnet)),
      aligner_(std::move(aligner)),
      mapper_(std::move(mapper)),
      options_(std::move(options)),
      map_(mapper_.plane_size(), 0.0f) {}

Result<FaceRecognizer> FaceRecognizer::create(std::unique_ptr<InferenceNetwork> frnet,
                                              std::span<const Eigen::Vector3f> canonical_face,
                                              FaceRecognizerOptions options) {
  if (!frnet) return Error{ErrorCode::kInvalidArgument, "recognizer: no network"};
  auto mapper = RecognitionMapper::create(options.map);
  if (!mapper) return mapper.error();
  if (frnet->input_size() != mapper->plane_size()) {
    return Error{ErrorCode::kInvalidArgument, "recognizer: the network reads " + std::to_string(frnet->input_size()) +
                                                  " values, the map has " + std::to_string(mapper->plane_size())};
  }
  if (frnet->output_size() != kEmbeddingSize) {
    return Error{ErrorCode::kInvalidArgument, "recognizer: the network writes " + std::to_string(frnet->output_size()) +
                                                  " values, not " + std::to_string(kEmbeddingSize)};
  }
  auto aligner = FaceAligner::create(canonical_face, options.alignment);
  if (!aligner) return aligner.error();
  return FaceRecognizer(std::move(frnet), std::move(aligner).value(), std::move(mapper).value(), std::move(options));
}

Status FaceRecognizer::embed_map(std::span<const float> map, Embedding& out) {
  auto y = frnet_->run(map);
  if (!y) return Error{y.error().code, "recognizer: FRNet: " + y.error().message};
  to_unit(*y, out);
  return ok_status();
}

void FaceRecognizer::to_unit(std::span<const float> output, Embedding& out) {
  double norm = 0.0;
  for (std::size_t i = 0; i < kEmbeddingSize; ++i) norm += double(output[i]) * double(output[i]);
  const float inv = norm > 0.0 ? static_cast<float>(1.0 / std::sqrt(norm)) : 0.0f;
  for (std::size_t i = 0; i < kEmbeddingSize; ++i) out.values[i] = output[i] * inv;
}

Result<EmbedResult> FaceRecognizer::embed(std::span<const Eigen::Vector3f> cloud, Embedding& out) {
  auto map = render_canonical_map(aligner_, mapper_, cloud, map_);
  if (!map) return map.error();
  EmbedResult result;
  result.map = *map;
  if (!map->alignment.accepted) return result;
  if (Status s = embed_map(map_, out); !s) return s.error();
  result.verdict = EmbedVerdict::kEmbedded;
  return result;
}

float FaceRecognizer::similarity(const Embedding& a, const Embedding& b) {
  float s = 0.0f;
  for (std::size_t i = 0; i < kEmbeddingSize; ++i) s += a.values[i] * b.values[i];
  return s;
}

Decision FaceRecognizer::decide(const Embedding& probe, std::span<const Embedding> templates) const {
  Decision d;
  for (std::size_t k = 0; k < templates.size(); ++k) {
    const float s = similarity(probe, templates[k]);
    // Branch-free selection: the comparison becomes a mask, not a jump.
    const std::uint32_t better = static_cast<std::uint32_t>(s > d.best_score);
    d.best_score = better ? s : d.best_score;
    d.best_template = better * static_cast<std::uint32_t>(k) + (1u - better) * d.best_template;
  }
  d.accept = !templates.empty() && d.best_score >= options_.threshold;
  return d;
}

}  // namespace sparseface
