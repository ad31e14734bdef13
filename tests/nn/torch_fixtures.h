// Networks exported from PyTorch by train/export_nn.py (random weights,
// randomised batch-norm statistics), each with a seeded input and PyTorch's
// output for it. Made once per build, not once per test process: the
// custom command `torch_fixtures` of tests/CMakeLists.txt runs the exporter
// (Debian's /usr/bin/python3, which has torch) into SPARSEFACE_TORCH_FIXTURES
// whenever train/export_nn.py or train/nets.py changes, and nn_tests depends
// on it. The tests only read these files, so every test process (CTest runs
// each case as its own) shares them.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace sparseface::nn::test {

struct TorchFixture {
  std::filesystem::path model, input, expected;
};

inline std::vector<float> read_floats(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  const auto bytes = static_cast<std::size_t>(file.tellg());
  std::vector<float> v(bytes / sizeof(float));
  file.seekg(0);
  file.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
  return v;
}

// name: "drnet" (ResNet-18 half width, 6 x 64 x 64, input in +-100 mm with
// input scale 0.01, fc 512 -> 7, seed 11) or "frnet" (1 x 64 x 64, half
// width, 512-d L2-normalised embedding, seed 12); the exporter's arguments
// are in tests/CMakeLists.txt.
inline TorchFixture torch_fixture(const std::string& name) {
  const std::filesystem::path dir(SPARSEFACE_TORCH_FIXTURES);
  TorchFixture f{dir / (name + ".sfnn"), dir / (name + ".in"), dir / (name + ".out")};
  for (const std::filesystem::path& p : {f.model, f.input, f.expected}) {
    EXPECT_TRUE(std::filesystem::exists(p))
        << p
        << " is missing: the build's torch_fixtures target makes it (train/export_nn.py, needs /usr/bin/python3 "
           "with torch)";
  }
  return f;
}

}  // namespace sparseface::nn::test
