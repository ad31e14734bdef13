#include "synth/recognition_sets.h"

#include <array>

#include "common/random.h"

// How the probes vary (the protocol leaves the recognition sets' expression
// draws to the implementation; this file is where they are written down).
//
// B (Bosphorus-like), 105 subjects, 2,795 probes. Every subject has 26:
//   6 expressions (happy, surprise, anger, sadness, disgust, fear) at
//   intensity 0.5 and 1.0 (12); neutral at yaw -30, -15, 15, 30 and pitch
//   -20, -10, 10, 20 (8); hand over mouth, hand over eye, glasses, hair over
//   the forehead (4); two more neutral frontal scans (2). Subjects 0..64 have
//   a 27th: expression (subject mod 6) at intensity 0.75.
// C (CASIA-like), 123 subjects, 3,432 probes: subjects 0..110 have 28 probes,
//   the rest 27; probe m shows category m mod 6 of (neutral, smile, happy,
//   anger, surprise, eyes closed) at intensity U[0.5, 1.0], each angle U[-5, 5].
// U (UMBDB-like), 143 subjects of which 0..121 have a gallery scan, 627
//   probes: subjects 0..54 have 5, the rest 4; probe m of subject i is
//   category (4 i + m) mod 11 of (neutral, smile, bored, hungry, scarf, hand,
//   glasses, hat brim, hair, phone, book edge); "hand" is over the mouth for
//   even subjects and over an eye for odd ones; occluded probes are neutral;
//   each angle U[-5, 5].
// Every intensity and angle jitter comes from the generator of purpose 3 of
// the probe's scan (intensity first, where the set draws one, then roll,
// pitch, yaw); the occluder's placement jitter comes from the same generator
// after its first 16 outputs, so the two never share a draw.

namespace sparseface {
namespace {

using NE = NamedExpression;
using OK = OccluderKind;

struct Draws {
  ProtocolRng rng;
  Draws(std::uint64_t identity, std::uint32_t scan)
      : rng(scan_seed(identity, scan, static_cast<std::uint32_t>(Purpose::kVariation))) {}
};

RecognitionEntry gallery_entry(std::uint32_t subject, std::uint64_t seed) {
  RecognitionEntry e;
  e.subject = subject;
  e.identity_seed = seed;
  return e;
}

void jitter_pose(ProtocolRng& rng, EulerDegrees& pose, double range) {
  pose.roll += rng.uniform(-range, range);
  pose.pitch += rng.uniform(-range, range);
  pose.yaw += rng.uniform(-range, range);
}

RecognitionSet make_b() {
  RecognitionSet set{"B", {}, {}, 105};
  constexpr std::array kExpressions{NE::kHappy, NE::kSurprise, NE::kAnger, NE::kSadness, NE::kDisgust, NE::kFear};
  for (std::uint32_t i = 0; i < set.identities; ++i) {
    const std::uint64_t seed = 2'000'000 + i;
    set.gallery.push_back(gallery_entry(i, seed));
    std::vector<RecognitionEntry> probes;
    const auto add = [&](NE expression, float intensity, EulerDegrees pose, OK occluder) {
      RecognitionEntry e = gallery_entry(i, seed);
      e.expression = expression;
      e.intensity = intensity;
      e.base_pose = pose;
      e.occluder = occluder;
      probes.push_back(e);
    };
    for (NE e : kExpressions) {
      for (float intensity : {0.5f, 1.0f}) add(e, intensity, {}, OK::kNone);
    }
    for (double yaw : {-30.0, -15.0, 15.0, 30.0}) add(NE::kNeutral, 0.0f, {0.0, 0.0, yaw}, OK::kNone);
    for (double pitch : {-20.0, -10.0, 10.0, 20.0}) add(NE::kNeutral, 0.0f, {0.0, pitch, 0.0}, OK::kNone);
    for (OK o : {OK::kHandOverMouth, OK::kHandOverEye, OK::kGlasses, OK::kHairOverForehead}) {
      add(NE::kNeutral, 0.0f, {}, o);
    }
    add(NE::kNeutral, 0.0f, {}, OK::kNone);
    add(NE::kNeutral, 0.0f, {}, OK::kNone);
    if (i < 65) add(kExpressions[i % 6], 0.75f, {}, OK::kNone);
    for (std::uint32_t m = 0; m < probes.size(); ++m) {
      probes[m].scan = m + 1;
      Draws d(seed, m + 1);
      if (probes[m].intensity > 0) probes[m].intensity += static_cast<float>(d.rng.uniform(-0.1, 0.1));
      jitter_pose(d.rng, probes[m].base_pose, 2.0);
    }
    set.probes.insert(set.probes.end(), probes.begin(), probes.end());
  }
  return set;
}

RecognitionSet make_c() {
  RecognitionSet set{"C", {}, {}, 123};
  constexpr std::array kCategories{NE::kNeutral, NE::kSmile, NE::kHappy, NE::kAnger, NE::kSurprise, NE::kEyesClosed};
  for (std::uint32_t i = 0; i < set.identities; ++i) {
    const std::uint64_t seed = 2'100'000 + i;
    set.gallery.push_back(gallery_entry(i, seed));
    const std::uint32_t count = i < 111 ? 28 : 27;
    for (std::uint32_t m = 0; m < count; ++m) {
      RecognitionEntry e = gallery_entry(i, seed);
      e.scan = m + 1;
      Draws d(seed, e.scan);
      e.expression = kCategories[m % kCategories.size()];
      const double intensity = d.rng.uniform(0.5, 1.0);
      e.intensity = e.expression == NE::kNeutral ? 0.0f : static_cast<float>(intensity);
      jitter_pose(d.rng, e.base_pose, 5.0);
      set.probes.push_back(e);
    }
  }
  return set;
}

RecognitionSet make_u() {
  RecognitionSet set{"U", {}, {}, 143};
  constexpr std::size_t kCategories = 11;
  for (std::uint32_t i = 0; i < set.identities; ++i) {
    const std::uint64_t seed = 2'200'000 + i;
    if (i < 122) set.gallery.push_back(gallery_entry(i, seed));
    const std::uint32_t count = i < 55 ? 5 : 4;
    for (std::uint32_t m = 0; m < count; ++m) {
      RecognitionEntry e = gallery_entry(i, seed);
      e.scan = m + 1;
      Draws d(seed, e.scan);
      const std::size_t category = (4 * i + m) % kCategories;
      constexpr std::array kExpressions{NE::kNeutral, NE::kSmile, NE::kBored, NE::kHungry};
      const std::array kOccluders{OK::kScarf,
                                  i % 2 == 0 ? OK::kHandOverMouth : OK::kHandOverEye,
                                  OK::kGlasses,
                                  OK::kHatBrim,
                                  OK::kHairOverForehead,
                                  OK::kPhone,
                                  OK::kBookEdge};
      const double intensity = d.rng.uniform(0.6, 1.0);
      if (category < kExpressions.size()) {
        e.expression = kExpressions[category];
        e.intensity = e.expression == NE::kNeutral ? 0.0f : static_cast<float>(intensity);
      } else {
        e.occluder = kOccluders[category - kExpressions.size()];
      }
      jitter_pose(d.rng, e.base_pose, 5.0);
      set.probes.push_back(e);
    }
  }
  return set;
}

}  // namespace

std::optional<RecognitionSet> make_recognition_set(std::string_view name) {
  if (name == "B") return make_b();
  if (name == "C") return make_c();
  if (name == "U") return make_u();
  return std::nullopt;
}

RecognitionSet make_recognition_training_set(std::uint64_t first_identity, std::uint32_t identities,
                                             std::uint32_t scans, std::string name) {
  RecognitionSet set{std::move(name), {}, {}, identities};
  constexpr auto kExpressions = static_cast<std::uint64_t>(NamedExpression::kCount);
  // Occluder kinds 1 .. kCount-1 (kNone excluded).
  constexpr auto kOccluders = static_cast<std::uint64_t>(OccluderKind::kCount) - 1;
  for (std::uint32_t i = 0; i < identities; ++i) {
    const std::uint64_t seed = first_identity + i;
    set.gallery.push_back(gallery_entry(i, seed));
    for (std::uint32_t j = 1; j < scans; ++j) {
      RecognitionEntry e = gallery_entry(i, seed);
      e.scan = j;
      Draws d(seed, j);
      e.expression = static_cast<NamedExpression>(d.rng.index(kExpressions));
      e.intensity = e.expression == NE::kNeutral ? 0.0f : static_cast<float>(d.rng.uniform(0.3, 1.0));
      e.base_pose.roll = d.rng.uniform(-10.0, 10.0);
      e.base_pose.pitch = d.rng.uniform(-20.0, 20.0);
      e.base_pose.yaw = d.rng.uniform(-30.0, 30.0);
      if (d.rng.uniform() < 0.2) e.occluder = static_cast<OccluderKind>(1 + d.rng.index(kOccluders));
      set.probes.push_back(e);
    }
  }
  return set;
}

ScanSpec recognition_scan_spec(const FaceSynthesizer& synth, const RecognitionEntry& entry) {
  ScanSpec spec;
  spec.identity_seed = entry.identity_seed;
  spec.scan = entry.scan;
  spec.expression = named_expression(synth.model(), entry.expression, entry.intensity);
  spec.occluder = entry.occluder;
  if (entry.occluder != OccluderKind::kNone) {
    // After the entry's own variation draws, so both come from one stream
    // without overlapping: a fresh generator offset by a fixed 16 draws.
    ProtocolRng rng(scan_seed(entry.identity_seed, entry.scan, static_cast<std::uint32_t>(Purpose::kVariation)));
    for (int skip = 0; skip < 16; ++skip) rng.next();
    spec.occluder_jitter = draw_occluder_jitter(rng);
  }
  return spec;
}

HeadPose base_head_pose(const RecognitionEntry& entry) {
  HeadPose pose;
  pose.euler = entry.base_pose;
  return pose;
}

Result<SequenceRecord> make_recognition_sequence(const FaceSynthesizer& synth, const RecognitionEntry& entry,
                                                 const RegistrationProtocol& protocol) {
  const PreparedScan prepared = synth.prepare(recognition_scan_spec(synth, entry));
  const HeadPose base = base_head_pose(entry);
  ProtocolRng rng(scan_seed(entry.identity_seed, entry.scan, static_cast<std::uint32_t>(Purpose::kPoses)));
  std::vector<HeadPose> poses(protocol.frames, base);
  for (std::uint32_t k = 1; k < protocol.frames; ++k) poses[k] = compose(draw_pose(rng, protocol.poses), base);
  return synth.sequence(prepared, poses);
}

DenseScan make_recognition_dense_scan(const FaceSynthesizer& synth, const RecognitionEntry& entry) {
  return synth.dense_scan(synth.prepare(recognition_scan_spec(synth, entry)), base_head_pose(entry));
}

}  // namespace sparseface
