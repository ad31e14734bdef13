// PROTOCOLS.md "Recognition" (the paper's Tables 4 and 5): FRNet in the five
// settings F, H, Hf, L and S on set B, C or U, in int8 and fp32, beside a
// baseline that needs no training, each with rank-1, the CMC to rank 10,
// TAR at FAR 0.001, the ROC and the EER.
//
// Every scan's inputs come from eval/recognition_inputs.h (the product's
// registration, fusion, alignment and rendering); each setting's network is
// `<model_dir>/frnet_<setting>.sfnn` (Hf runs frnet_H on the fused input).
// The baseline, "depth-rms", scores a probe against a gallery scan by the
// RMS difference (mm) of their canonical fused depth maps over the pixels
// both cover: the ICP residual after both were aligned to the canonical
// face, which is what shape alone gives without learning.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "common/result.h"
#include "eval/recognition_inputs.h"
#include "eval/recognition_metrics.h"

namespace sparseface::eval {

enum class RecognitionSetting : std::uint8_t { kF, kH, kHf, kL, kS };
const char* to_string(RecognitionSetting setting);
std::optional<RecognitionSetting> parse_recognition_setting(std::string_view name);
inline constexpr RecognitionSetting kAllRecognitionSettings[] = {RecognitionSetting::kF, RecognitionSetting::kH,
                                                                 RecognitionSetting::kHf, RecognitionSetting::kL,
                                                                 RecognitionSetting::kS};

// models/frnet in this source tree, or SPARSEFACE_FRNET_DIR.
std::filesystem::path default_frnet_dir();

struct RecognitionEvalOptions {
  std::string set = "B";                     // B, C or U
  std::vector<RecognitionSetting> settings;  // empty: all five
  std::filesystem::path model_dir;           // empty: default_frnet_dir()
  bool int8 = true, fp32 = true;             // which precisions of each network
  bool baseline = true;                      // depth-rms
  std::size_t max_probes = 0;                // 0: every probe (fewer: tests, quick looks)
  unsigned threads = 0;                      // 0: the machine's cores
  RecognitionInputOptions inputs;            // map size, DRNet, canonical face
  RecognitionOptions metrics;                // max rank, FAR
  bool quiet = false;
};

struct MethodRecognition {
  std::string name;  // "F int8", "Hf fp32", "depth-rms"
  RecognitionResult result;
};

// int8 against fp32 on the same scans: the cosine of the two embeddings.
struct PrecisionAgreement {
  std::string setting;
  double mean_cosine = 0.0, min_cosine = 0.0;
  std::size_t scans = 0;
};

struct RecognitionEvalReport {
  std::string set;
  std::size_t identities = 0, gallery = 0, probes = 0;
  std::size_t rejected_bursts = 0;  // scans whose burst registration refused to fuse
  std::size_t poor_fits = 0;        // fused scans that did not fit the canonical face
  double seconds = 0.0;
  std::vector<MethodRecognition> methods;
  std::vector<PrecisionAgreement> int8_vs_fp32;  // settings run at both precisions
};

Result<RecognitionEvalReport> evaluate_recognition(const FaceSynthesizer& synth, const RecognitionEvalOptions& options);
std::string format_table(const RecognitionEvalReport& report);
std::string format_json(const RecognitionEvalReport& report);
// recognition_<set>_cmc.png and recognition_<set>_roc.png in `dir`.
Status write_recognition_pngs(const std::filesystem::path& dir, const RecognitionEvalReport& report);

}  // namespace sparseface::eval
